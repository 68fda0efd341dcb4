"""SWEEP.toml → a checked list of trials, before anything starts.

    spec = "specs/two_wheeled_robot.stl"     # relative to this file
    env = "plants:Rover-v0"                  # optional: as --env takes it (default: the robot)
    seeds = [0, 1, 2, 3, 4]                  # or "0-4"
    steps = 600000                           # optional: the config's steps
    preset = "authors"                       # optional: the base of every variant
    order = "seeds"                          # optional: seed 0 of every variant first (default "variants")
    [base]                                   # TrainConfig fields for every variant
    eval_every = 10000
    [variants.proposed]                      # one table per variant: what it changes
    [variants.tau_mdp]
    past_actions = false
    seeds = [0, 1]                           # optional: this variant's own seeds
    spec = "specs/other.stl"                 # optional: its own spec / env

A variant's name may hold ``/`` (``"authors/proposed"``): its trials then live in nested
folders, ``DIR/authors/proposed/seed0``.  Precedence, lowest first: stlc's defaults, the
preset (top level, or the variant's own), ``[base]``, the top-level ``steps``, the variant's
table (``env_options`` and ``reset_options`` tables merge key by key).
Trials run in file order: every seed of the first variant, then the next (``order = "variants"``),
or, with ``order = "seeds"``, the first seed of every variant, then the second, … — so that a sweep
stopped half-way has a few seeds of every variant to compare, not all seeds of some.
Every mistake names the file and the key; nothing is started until the whole file is good.
"""
from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from itertools import zip_longest
from pathlib import Path
from typing import Any

from stlc.config import TABLE_FIELDS, TrainConfig, from_mapping, read_toml
from stlc.errors import UsageError

TOP_KEYS = ("spec", "env", "seeds", "steps", "preset", "base", "variants", "max_retries", "order")
ORDERS = ("variants", "seeds")
VARIANT_KEYS = ("seeds", "spec", "env")
"""Keys of a variant table that are not TrainConfig fields."""
_NAME = re.compile(r"^[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)*$")


@dataclass(frozen=True)
class Trial:
    """One (variant, seed): a run folder ``DIR/<variant>/seed<seed>``."""

    variant: str
    seed: int
    config: TrainConfig
    spec_path: Path
    spec_text: str
    env_id: str | None

    @property
    def name(self) -> str:
        return f"{self.variant}/seed{self.seed}"

    def folder(self, out: Path) -> Path:
        return out / self.variant / f"seed{self.seed}"


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file: its trials in run order (``order``: variants, then seeds, or seeds first)."""

    path: Path
    trials: tuple[Trial, ...]
    variants: tuple[str, ...]
    max_retries: int = 3

    @property
    def total_steps(self) -> int:
        return sum(t.config.steps for t in self.trials)


def _fail(path: Path, where: str, message: str) -> UsageError:
    return UsageError(f"{path}: {where}: {message}")


def parse_seeds(value: Any, path: Path, where: str) -> list[int]:
    """``[0, 1, 2]`` or ``"0-4"`` / ``"0,3,5"`` → distinct non-negative seeds."""
    seeds: list[int] = []
    if isinstance(value, str):
        try:
            for part in value.split(","):
                lo, sep, hi = part.strip().partition("-")
                seeds += list(range(int(lo), int(hi) + 1)) if sep else [int(lo)]
        except ValueError:
            raise _fail(path, where, f"expected seeds like [0, 1, 2] or \"0-4\", got {value!r}") from None
    elif isinstance(value, list) and all(isinstance(s, int) and not isinstance(s, bool) for s in value):
        seeds = list(value)
    else:
        raise _fail(path, where, f"expected a list of integers or a range like \"0-4\", got {value!r}")
    if not seeds:
        raise _fail(path, where, "no seeds: give at least one")
    if len(set(seeds)) != len(seeds) or min(seeds) < 0:
        raise _fail(path, where, f"seeds must be distinct non-negative integers, got {seeds}")
    return seeds


def _table(value: Any, path: Path, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise _fail(path, where, f"expected a table, got {value!r}")
    return value


def _config(values: Mapping[str, Any], path: Path, where: str) -> TrainConfig:
    try:
        return from_mapping(values)
    except UsageError as exc:  # "config: unknown key 'x'; known keys: …" → with file and table
        text = str(exc).removeprefix("config: ")
        if where.startswith("[variants") and text.startswith("unknown key"):
            text += "; and in a variant also: " + ", ".join(VARIANT_KEYS)
        raise _fail(path, where, text) from None


def _spec(value: Any, path: Path, where: str) -> tuple[Path, str]:
    if not isinstance(value, str) or not value:
        raise _fail(path, where, f"expected the path of a .stl spec, got {value!r}")
    spec_path = (path.parent / value) if not Path(value).is_absolute() else Path(value)
    try:
        text = spec_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise _fail(path, where, f"spec file {spec_path} not found (paths are relative to the "
                                 "sweep file)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(path, where, f"cannot read spec file {spec_path}: {exc}") from None
    return spec_path, text.replace("\r\n", "\n").replace("\r", "\n")


def load(path: str | Path) -> Sweep:
    """Read and check a sweep file (every spec compiled, every config validated)."""
    path = Path(path)
    data = read_toml(path, "sweep file")
    for key in data:
        if key not in TOP_KEYS:
            raise _fail(path, f"key {key!r}", f"unknown key; known keys: {', '.join(TOP_KEYS)}")
    if "spec" not in data:
        raise _fail(path, "spec", "missing: name the .stl spec to train on")
    if "variants" not in data or not data["variants"]:
        raise _fail(path, "variants", "missing: add at least one [variants.NAME] table")
    seeds = parse_seeds(data.get("seeds", [0]), path, "seeds")
    base = dict(_table(data.get("base", {}), path, "[base]"))
    if "preset" in data:
        base = {"preset": data["preset"], **base}
    if "steps" in data:
        base["steps"] = data["steps"]
    _config(base, path, "[base]")
    retries = data.get("max_retries", 3)
    if not isinstance(retries, int) or isinstance(retries, bool) or retries < 0:
        raise _fail(path, "max_retries", f"expected an integer >= 0, got {retries!r}")
    order = data.get("order", "variants")
    if order not in ORDERS:
        raise _fail(path, "order", f"expected one of {', '.join(repr(o) for o in ORDERS)}, got {order!r}")
    default_spec = _spec(data["spec"], path, "spec")
    trials: list[Trial] = []
    variants = _table(data["variants"], path, "[variants]")
    for name, table in variants.items():
        where = _variant_where(name)
        if not _NAME.match(name):
            raise _fail(path, where, "a variant name is letters, digits, _ . - and / between parts")
        table = _table(table, path, where)
        fields = {k: v for k, v in table.items() if k not in VARIANT_KEYS}
        merged = {**base, **fields}     # the variant's own preset, if any, replaces the base preset
        for table_field in TABLE_FIELDS:
            if isinstance(base.get(table_field), Mapping) and isinstance(fields.get(table_field), Mapping):
                merged[table_field] = {**base[table_field], **fields[table_field]}
        if "steps" in data and "steps" not in fields:
            merged["steps"] = data["steps"]
        config = _config(merged, path, where)
        spec_path, text = _spec(table["spec"], path, f"{where} spec") if "spec" in table else default_spec
        env = table.get("env", data.get("env"))
        if env is not None and not isinstance(env, str):
            raise _fail(path, f"{where} env", f"expected a gymnasium env id, got {env!r}")
        own_seeds = parse_seeds(table["seeds"], path, f"{where} seeds") if "seeds" in table else seeds
        trials += [Trial(name, s, config, spec_path, text, env) for s in own_seeds]
    specs = _check_specs(path, trials)
    trials = _check_envs(path, trials, specs)
    if order == "seeds":   # the k-th seed of every variant before the (k+1)-th of any
        per_variant: dict[str, list[Trial]] = {}
        for t in trials:
            per_variant.setdefault(t.variant, []).append(t)
        trials = [t for kth in zip_longest(*per_variant.values()) for t in kth if t is not None]
    return Sweep(path, tuple(trials), tuple(variants), retries)


def _check_envs(path: Path, trials: list[Trial], specs: dict[Path, Any]) -> list[Trial]:
    """Build each distinct (spec, env, env options) once and check the device, so that a trial
    cannot fail for a reason the file already shows (an unknown env, a plant that does not fit
    the spec, a bad env option, CUDA asked for where there is none); return the trials with the
    env options their plant gets (its own for the preset under the file's), as config.toml keeps."""
    import dataclasses

    from stlc.training.envs import env_factory
    from stlc.training.run_setup import check_device, check_env

    seen: set[tuple[Any, ...]] = set()
    out = []
    for t in trials:
        try:
            factory = env_factory(t.env_id)
            config = factory.resolved(t.config)      # what the plant is built with
            key = (t.spec_path, t.env_id, repr(sorted(config.env_options.items())),   # values may be lists
                   repr(sorted(t.config.reset_options.items())), t.config.device,
                   t.config.preprocess, t.config.past_actions, t.config.obs_scale)
            if key not in seen:
                seen.add(key)
                check_device(config)
                check_env(factory, specs[t.spec_path], config)
        except UsageError as exc:
            raise _fail(path, _variant_where(t.variant), str(exc)) from None
        out.append(dataclasses.replace(t, config=config))
    return out


def _variant_where(name: str) -> str:
    """The variant's table header as the file spells it (quoted where the name holds ``/``)."""
    return f"[variants.{name}]" if "/" not in name else f'[variants."{name}"]'


def _check_specs(path: Path, trials: list[Trial]) -> dict[Path, Any]:
    """Compile each distinct spec once and require the τd-MDP fragment (errors name the spec)."""
    from stlc.errors import SpecError
    from stlc.training.run_setup import load_spec, note_unrolled

    specs = {}
    for spec_path in dict.fromkeys(t.spec_path for t in trials):
        try:
            specs[spec_path] = load_spec(spec_path)[0]  # compiled once, for the env checks too
        except SpecError as exc:  # its message already points at line:col of the spec
            raise UsageError(f"{path}: spec {spec_path}:\n{exc}") from None
        note_unrolled(spec_path, specs[spec_path], "trials train on Φ'")
    return specs
