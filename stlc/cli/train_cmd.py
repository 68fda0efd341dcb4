"""``stlc train SPEC --out DIR``: SAC on the τd-MDP of a spec, into a run folder.

Defaults are the paper's robot and delays; ``--env`` takes any gymnasium env with Box spaces
whose state components are the spec's signals: a registered id, ``module:EnvId`` or
``module:ClassName`` (:mod:`stlc.training.plant_source`).  ``--resume DIR``
continues an interrupted run from its newest good checkpoint (the saved config,
spec and env are reused; only the run length and bookkeeping may change).
"""
from __future__ import annotations

import argparse
import shlex
import signal
import sys
from pathlib import Path
from typing import Any

from stlc import DEFAULT_ENV
from stlc.errors import UsageError

# CLI option → TrainConfig field; None defaults mean "not given", so a resume keeps the saved value
_OPTIONS = {"d_sc": int, "d_ca": int, "d_sc_max": int, "d_ca_max": int, "steps": int,
            "eval_every": int, "device": str, "obs_scale": str}


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "train", help="train a delay-aware SAC controller for a spec",
        description="Train SAC on the τd-MDP of SPEC (paper, Algorithm 2) and write a run "
                    "folder: config.toml, run.json, progress.csv, checkpoints/.")
    p.add_argument("spec", nargs="?", metavar="SPEC", help="the .stl spec (optional with --resume)")
    p.add_argument("--env", metavar="ENV",
                   help="the plant: a registered gymnasium id (Pendulum-v1); module:EnvId, whose "
                        "module registers EnvId when imported (gymnasium's form: plants:Rover-v0); "
                        "or module:ClassName, a gymnasium.Env subclass built with the env options "
                        "(plants:Rover). The module is looked for in the current folder first, "
                        "then on PYTHONPATH and in the installed packages "
                        f"(default: {DEFAULT_ENV}, the paper's robot)")
    p.add_argument("--obs-scale", dest="obs_scale", metavar="auto|plant|none|SHIFT;SCALE",
                   help="what the agent sees of the state, (x - shift)/scale: auto (default: the "
                        "plant's declared scaling, else its finite observation bounds onto [-1, 1], "
                        "else the spec's constants), plant (the declared one, else none), none, or "
                        "given, each a number or one per signal: --obs-scale '2.5,2.5,0;1'")
    for name in ("d_sc", "d_ca", "d_sc_max", "d_ca_max"):
        p.add_argument("--" + name.replace("_", "-"), dest=name, type=int, metavar="N")
    p.add_argument("--no-preprocess", action="store_true", help="raw window z instead of flags ẑ")
    p.add_argument("--no-past-actions", action="store_true", help="the τ-MDP ablation")
    p.add_argument("--steps", type=int, metavar="N", help="environment steps per seed")
    seeds = p.add_mutually_exclusive_group()
    seeds.add_argument("--seed", type=int, metavar="S", help="one seed (default 0)")
    seeds.add_argument("--seeds", metavar="LIST", help="several seeds trained together, e.g. 0-7 or 0,3,5")
    p.add_argument("--preset", metavar="NAME",
                   help="start from a named config: paper (the text of the paper), authors "
                        "(the authors' code: warm-up, wrapped heading, sequential SAC update); "
                        "without one, stlc's defaults (the paper's SAC with the changes measured to "
                        "learn faster: examples/beyond_paper)")
    p.add_argument("--config", metavar="FILE", help="TOML file of TrainConfig fields")
    p.add_argument("--env-option", action="append", default=[], metavar="KEY=VALUE",
                   help="a keyword argument of the plant, e.g. --env-option wrap_angle=true")
    p.add_argument("--reset-option", action="append", default=[], metavar="KEY=VALUE",
                   help="an option of every reset of the plant (its initial states), "
                        "e.g. --reset-option x_init=0.3 for Pendulum-v1")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one config field (TOML value), e.g. --set hidden=64")
    p.add_argument("--device", choices=("cpu", "cuda"))
    p.add_argument("--eval-every", dest="eval_every", type=int, metavar="K")
    p.add_argument("--out", metavar="DIR", help="the run folder to create")
    p.add_argument("--resume", nargs="?", const=True, metavar="DIR",
                   help="continue the run in DIR (or in --out)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    p.add_argument("--progress", choices=("auto", "bar", "log", "none"), default="auto")
    p.add_argument("--tensorboard", action="store_true",
                   help="also log evaluations to DIR/tensorboard (pip install 'stlc[tensorboard]')")
    p.set_defaults(func=run)


def parse_seeds(text: str) -> list[int]:
    """``0-7``, ``0,3,5`` or a mix (``0-3,8``) → a list of distinct seeds."""
    out: list[int] = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            out += list(range(int(lo), int(hi) + 1)) if sep else [int(lo)]
    except ValueError:
        raise UsageError(f"--seeds: expected a list like 0-7 or 0,3,5, got {text!r}") from None
    if not out or len(set(out)) != len(out):
        raise UsageError(f"--seeds: expected distinct seeds, got {text!r}")
    return out


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    from stlc.config import toml_value

    flags: dict[str, tuple[str, Any]] = {   # field → (the flag as typed, its value)
        k: (f"--{k.replace('_', '-')} {getattr(args, k)}", getattr(args, k))
        for k in _OPTIONS if getattr(args, k) is not None}
    for field, given, flag in (("preprocess", args.no_preprocess, "--no-preprocess"),
                               ("past_actions", args.no_past_actions, "--no-past-actions"),
                               ("tensorboard", args.tensorboard, "--tensorboard")):
        if given:
            flags[field] = (flag, field == "tensorboard")
    values: dict[str, Any] = {k: v for k, (_, v) in flags.items()}
    if args.preset:
        flags["preset"] = (f"--preset {args.preset}", args.preset)
    for item in args.set:
        key, raw = _key_value(item, "--set")
        values[key] = toml_value(raw)
        field = key.replace("-", "_")                        # the config reads d-sc as d_sc
        if field in flags and flags[field][1] != values[key]:   # neither may silently beat the other
            raise UsageError(f"--set {item.strip()} and {flags[field][0]} disagree; give one of them")
    for field, items, flag in (("env_options", args.env_option, "--env-option"),
                               ("reset_options", args.reset_option, "--reset-option")):
        if not items:   # a table given with --set stays as it is (and is checked as a table)
            continue
        options = dict(values.get(field, {})) if isinstance(values.get(field), dict) else {}
        for item in items:
            key, raw = _key_value(item, flag)
            options[key] = toml_value(raw)
        if options:
            values[field] = options
    return values


def _key_value(item: str, flag: str) -> tuple[str, str]:
    key, sep, raw = item.partition("=")
    if not sep or not key.strip():
        raise UsageError(f"{flag} expects KEY=VALUE, got {item!r}")
    return key.strip(), raw.strip()


def _out_dir(args: argparse.Namespace) -> tuple[Path, bool]:
    resume = args.resume is not None
    if isinstance(args.resume, str):
        if args.out and Path(args.out) != Path(args.resume):
            raise UsageError(f"--resume {args.resume} and --out {args.out} name different folders")
        return Path(args.resume), True
    if not args.out:
        raise UsageError("stlc train: --out DIR is required (the run folder to write)")
    return Path(args.out), resume


def run(args: argparse.Namespace) -> int:
    from stlc.training.loop import train
    from stlc.training.run_dir import check_out
    from stlc.training.run_setup import plan_run

    out, resume = _out_dir(args)
    if resume and args.overwrite:
        raise UsageError("--resume and --overwrite contradict each other; choose one")
    check_out(out, resume=resume, overwrite=args.overwrite)  # before the slow work
    seeds = parse_seeds(args.seeds) if args.seeds else ([args.seed] if args.seed is not None else None)
    overrides = _overrides(args)
    if args.preset:
        overrides = {"preset": args.preset, **overrides}
    plan = plan_run(spec_path=args.spec, env_id=args.env, seeds=seeds, overrides=overrides,
                    config_file=args.config, out=out, resume=resume, command=command_line())
    result = train(plan.env_factory, plan.spec, plan.config, out, seeds=plan.seeds,
                   resume=resume, progress=args.progress, overwrite=args.overwrite,
                   run_info=plan.run_info, spec_text=plan.spec_text)
    if result.status == "interrupted":   # the shell's 128 + signal: 130 for Ctrl-C, 143 for SIGTERM
        return 128 + (result.stopped_by or signal.SIGINT)
    print(f"done: {result.step} steps; checkpoint {result.checkpoint}\n"
          f"evaluate with: stlc eval {shlex.quote(str(out))}", file=sys.stderr)
    return 0


def command_line() -> str:
    """The command as typed (for run.json), argv[0] normalised to ``stlc``."""
    return shlex.join(["stlc", *sys.argv[1:]])
