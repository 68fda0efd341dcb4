"""``stlc.train(...) -> Run``: the ``stlc train`` command as a function, and the run it leaves.

Same checks and the same run folder as the CLI (it goes through
:func:`stlc.training.run_setup.plan_run` and :func:`stlc.training.loop.train`), so a run made
from Python can be resumed, evaluated or exported from the command line and vice versa.

    >>> # run = stlc.train("specs/two_wheeled_robot.stl", steps=20_000, out="runs/robot",
    >>> #                  seeds=range(2), eval_every=5_000, threads=1)
    >>> # run.progress()[-1]["success_rate"]; ctrl = run.policy().controller()
"""
from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stlc.errors import UsageError


@dataclass(frozen=True)
class Run:
    """A run folder (``stlc train``'s output): its progress rows, policies and how it ended."""

    folder: Path
    step: int | None = None
    """Steps trained when this handle was made by :func:`train` (None for an opened folder)."""
    status: str | None = None
    """"done" or "interrupted" (Ctrl-C, checkpoint saved) after :func:`train`."""

    def progress(self) -> list[dict[str, Any]]:
        """progress.csv as dicts, one per evaluation and seed (step, seed, success_rate, ...)."""
        from stlc.training.run_dir import read_progress

        path = Path(self.folder) / "progress.csv"
        return read_progress(path) if path.is_file() else []

    def policy(self, checkpoint: str | int = "best", seed: int | None = None) -> Any:
        """:func:`stlc.load_policy` on this folder."""
        from stlc.policy.policy import load_policy

        return load_policy(self.folder, checkpoint, seed)

    def info(self) -> dict[str, Any]:
        """run.json: what was trained (spec sha256, env id, spaces, seeds, command)."""
        from stlc.training.run_dir import read_run_json

        return read_run_json(Path(self.folder))


def _spec_path(spec: Any) -> str:
    if isinstance(spec, os.PathLike) or (isinstance(spec, str) and "\n" not in spec):
        return os.fspath(spec)
    raise UsageError("stlc.train: spec must be the path of a .stl file (the run keeps a copy "
                     f"of it), got {type(spec).__name__}" + (" of spec text; save it to a file "
                                                             "first" if isinstance(spec, str) else ""))


def _command(spec: str, env: Any, seeds: list[int] | None, steps: int | None,
             out: Path, config: dict[str, Any]) -> str:
    """The call, written as Python, for run.json's ``command``."""
    parts = [repr(spec)] + [f"{k}={v!r}" for k, v in (("env", env), ("seeds", seeds),
                                                     ("steps", steps), ("out", str(out)))
                            if v is not None]
    parts += [f"{k}={v!r}" for k, v in config.items()]
    return f"stlc.train({', '.join(parts)})"


def train(spec: str | os.PathLike[str] | None, *, out: str | os.PathLike[str], env: Any = None,
          seeds: Iterable[int] | None = None, steps: int | None = None,
          config_file: str | os.PathLike[str] | None = None, resume: bool = False,
          overwrite: bool = False, progress: str = "none", **config: Any) -> Run:
    """Train SAC on the τd-MDP of the spec at ``spec`` into the run folder ``out``.

    ``spec`` may be None with ``resume=True`` (the run's own copy is used).
    ``config`` are :class:`~stlc.config.TrainConfig` fields (``eval_every=5_000``,
    ``preset="authors"``, ``threads=1``, ...), checked as ``--set`` is.  ``env`` is the plant
    (default: the paper's robot): an id as ``--env`` takes it (``"Pendulum-v1"``,
    ``"plants:Rover-v0"``, ``"plants:Rover"``), a ``gymnasium.Env`` subclass (the same as
    ``"module:ClassName"``), a ``gymnasium.Env`` instance (deep-copied for each env the run
    needs) or a zero-argument callable returning one (called for each).  A run on an instance or
    a callable cannot rebuild its plant from its folder: ``stlc eval`` refuses it, and
    ``run.policy().make_env(plant)`` takes the plant again.  An existing ``out`` is refused unless
    ``resume`` or ``overwrite``.  Errors are :class:`~stlc.errors.UsageError` / ``SpecError`` s.
    """
    from stlc.training.envs import EnvFactory, env_factory
    from stlc.training.loop import train as train_loop
    from stlc.training.run_dir import check_out
    from stlc.training.run_setup import plan_run

    path = _spec_path(spec) if spec is not None else None
    folder = Path(out)
    if resume and overwrite:
        raise UsageError("stlc.train: resume and overwrite contradict each other; choose one")
    check_out(folder, resume=resume, overwrite=overwrite)          # before the slow work
    seed_list = None if seeds is None else [int(s) for s in seeds]
    overrides = dict(config)
    if steps is not None:
        overrides["steps"] = steps
    if env is not None and not isinstance(env, str):
        env = env_factory(env)              # an instance is copied once, here
    label = env.env_id if isinstance(env, EnvFactory) else env
    plan = plan_run(spec_path=path, env_id=env, seeds=seed_list, overrides=overrides,
                    config_file=None if config_file is None else os.fspath(config_file),
                    out=folder, resume=resume,
                    command=_command(path or "", label, seed_list, steps, folder, config))
    result = train_loop(plan.env_factory, plan.spec, plan.config, folder, seeds=plan.seeds,
                        resume=resume, progress=progress, overwrite=overwrite,
                        run_info=plan.run_info, spec_text=plan.spec_text)
    return Run(folder, result.step, result.status)


def open_run(folder: str | os.PathLike[str]) -> Run:
    """A :class:`Run` for an existing run folder (one with run.json)."""
    path = Path(folder)
    if not (path / "run.json").is_file():
        raise UsageError(f"{path} is not an stlc run folder (run.json not found)")
    return Run(path)
