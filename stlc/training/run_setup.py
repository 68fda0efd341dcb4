"""From command-line choices to a checked plan: spec, env, config, seeds, run.json fields.

Everything a user can get wrong is found here, before any folder is touched: a
missing or invalid spec, a spec outside the τd-MDP fragment, an unknown env or one
whose spaces do not fit the spec, a bad config key, CUDA asked for but absent.
"""
from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.config import TrainConfig, from_mapping, load_toml, toml_text
from stlc.errors import UsageError
from stlc.training.envs import EnvFactory, check_box_spaces, env_factory, wrap
from stlc.training.obs_scaling import as_json
from stlc.training.plant_source import plant_record
from stlc.training.run_dir import SPEC_COPY, read_config, read_run_json, sha256_text, spec_file


@dataclass
class RunPlan:
    spec: Any
    env_factory: EnvFactory
    config: TrainConfig
    seeds: list[int]
    run_info: dict[str, Any]
    spec_text: str


def load_spec(path: str | Path) -> tuple[Any, str]:
    """Compile the spec at ``path`` and require the τd-MDP fragment; also return its text."""
    import stlc
    from stlc.syntax.source import MAX_SOURCE_BYTES

    path = Path(path)
    try:
        # bounded like the parser's own read: a 100 MB file or /dev/zero is refused by the
        # size cap in stlc.load below, never read whole into memory here
        with path.open("rb") as handle:
            data = handle.read(MAX_SOURCE_BYTES + 1)
    except FileNotFoundError:
        raise UsageError(f"spec file {path} not found") from None
    except IsADirectoryError:
        raise UsageError(f"spec file {path} is a directory") from None
    except OSError as exc:
        raise UsageError(f"cannot read spec file {str(path)!r}: {exc.strerror or exc}") from None
    spec = stlc.load(path)  # size cap, byte offsets of bad UTF-8, every spec error
    spec.checked.require_fragment()
    # the text that is hashed into run.json, exactly as read_text() gave it (universal newlines)
    text = data.decode("utf-8", "replace").replace("\r\n", "\n").replace("\r", "\n")
    return spec, text


def note_unrolled(spec_path: Any, spec: Any, what: str) -> None:
    """Say on stderr what the agent's flags and reward are of, where the spec was unrolled."""
    if spec.checked.unrolled is not None:
        from stlc.check.unroll import summary_line

        print(f"stlc: {spec_path}: {summary_line(spec.checked)}; {what}", file=sys.stderr, flush=True)


def check_env(factory: EnvFactory, spec: Any, config: TrainConfig) -> tuple[Any, str]:
    """Build one wrapped env now, so a mismatch is a message, not a crash mid-run; return the
    observation scaling the run uses and where it came from."""
    try:   # the margins against this spec first: their message names the config key
        config.agent_spec(spec)
    except ValueError as exc:
        raise UsageError(f"config: spec_time_margin = {config.spec_time_margin}: {exc}") from None
    plant = factory.make_plant(factory.env_options(config))
    try:
        check_box_spaces(plant, factory.env_id)
        scale = factory.resolved_obs_scale(spec, config, plant)
        env = wrap(plant, spec, config, scale[0])
    except ValueError as exc:
        plant.close()
        raise UsageError(f"--env {factory.env_id} does not fit the spec: {exc}") from None
    try:
        if config.reset_options:
            _check_reset_options(env, factory.env_id, config.reset_options)
    finally:
        env.close()
    return scale


def run_record(factory: EnvFactory, spec: Any, config: TrainConfig) -> tuple[TrainConfig, dict[str, Any]]:
    """The checked config with the env options the plant gets, and run.json's plant fields:
    what rebuilds the plant (``env_id``, kept as it always was, and ``plant``) and the scaling."""
    config = factory.resolved(config)
    if config.spec_units == "auto":   # resolved once, on a plant of its own (stlc.training.spec_units)
        from stlc.training import spec_units

        plant = factory.make_plant(factory.env_options(config))
        try:
            config = spec_units.resolve(config, plant, spec)
        except (ValueError, TypeError, KeyError) as exc:
            raise UsageError(f"--env {factory.env_id}: resetting the plant to measure the signals' ranges "
                             f"(spec_units = \"auto\") failed: {exc}") from None
        finally:
            plant.close()
    time_from = {}
    if config.time_left == "auto":    # resolved once: config.toml keeps what the run's state holds
        config = config.replace(time_left=config.time_left_for(spec))
        time_from = {"time_left_from": "auto"}
    scale, origin = check_env(factory, spec, config)
    return config, {"env_id": factory.env_id, "plant": plant_record(factory.env_id),
                    "obs_scale": as_json(scale), "obs_scale_from": origin, **time_from}


def _check_reset_options(env: Any, env_id: str, options: Mapping[str, Any]) -> None:
    """A value the plant cannot use is an error; options that leave the initial states as they are
    (a plant that reads its options with ``.get`` ignores a misspelt name) get a warning line."""
    table = toml_text(dict(options))
    starts = []
    try:
        for given in (dict(options), None):
            for seed in (0, 1):
                first, _ = env.env.reset(seed=seed, options=given)
                starts.append(np.asarray(first, dtype=np.float64).copy())
    except (ValueError, TypeError, KeyError) as exc:
        raise UsageError(f"--env {env_id}: bad reset_options {table}: {exc}") from None
    if all(np.array_equal(a, b) for a, b in zip(starts[:2], starts[2:])):
        print(f"stlc: warning: reset_options {table} left {env_id}'s initial states as they are "
              "(seeds 0 and 1); is an option's name misspelt?", file=sys.stderr)


def check_device(config: TrainConfig) -> None:
    if config.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise UsageError("--device cuda: no CUDA device is available here; use --device cpu")
    elif config.device != "cpu":
        raise UsageError(f"config: device must be cpu or cuda, got {config.device!r}")


def plan_run(*, spec_path: str | Path | None, env_id: Any, seeds: Sequence[int] | None,
             overrides: Mapping[str, Any], config_file: str | None, out: Path, resume: bool,
             command: str) -> RunPlan:
    """Resolve a new run, or a resumed one (whose saved choices fill what is not given).
    ``env_id`` is what :func:`~stlc.training.envs.env_factory` takes (None: the run's, or the default)."""
    given_spec = spec_path is not None
    if resume:
        saved = read_run_json(out)
        config = read_config(out)
        spec_path = spec_path or spec_file(out, saved)
        env_id = env_id if env_id is not None else saved.get("env_id")
        seeds = seeds if seeds is not None else saved.get("seeds")
    else:
        if spec_path is None:
            raise UsageError("stlc train: a SPEC file is required (or --resume DIR)")
        config = TrainConfig()
    overrides = dict(overrides)
    if overrides.get("preset"):  # a preset is the base: a config file and --set apply on top
        config = from_mapping({"preset": overrides.pop("preset")}, config)
    if config_file:
        config = load_toml(config_file, base=config)
    config = from_mapping(overrides, config)
    check_device(config)
    spec, text = load_spec(str(spec_path))
    note_unrolled(spec_path, spec, "training on Φ'")
    if resume and given_spec and saved.get("spec_sha256") not in (None, sha256_text(text)):
        # (the run's own copy changed: check_compatible names the sha256s at the resume)
        raise UsageError(f"{spec_path} is not the spec {out} was trained on (sha256 differs; the run's "
                         f"copy is {out / SPEC_COPY}): resume with `stlc train --resume {out}` and no "
                         "spec, or train the new spec into a new --out folder")
    factory = env_factory(env_id)
    config, plant = run_record(factory, spec, config)
    # the run keeps its own copy of the spec (spec.stl): the folder is portable, and run.json
    # names no path of this machine
    info = {"spec_path": SPEC_COPY, "spec_sha256": sha256_text(text), **plant, "command": command}
    return RunPlan(spec, factory, config, list(seeds or [0]), info, text)
