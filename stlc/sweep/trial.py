"""Run one trial wherever it lands: a fresh run folder, or the resumption of an existing one.

The same function runs in-process (no Ray) and inside a Ray worker.  It receives the spec
*text*, not a path, so a worker on another node needs nothing but stlc installed and the
shared output folder.  A trial whose folder holds a checkpoint at its last step is finished
and returns at once; any other folder with a run.json resumes from its newest good
checkpoint, so a retried or re-launched trial continues instead of starting over.
"""
from __future__ import annotations

import os
import shutil
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stlc.errors import SpecError, TraceError, UsageError

STOP_FILE = ".stop"
"""Created in the sweep folder to ask every running trial to stop at its next checkpoint."""
NOT_STARTED = "not started: the sweep is stopping"
"""What a trial the stop reached before it began reports (queued on a worker or in Ray's queue)."""


@dataclass(frozen=True)
class TrialResult:
    name: str
    status: str          # "done", "skipped" (already finished), "interrupted" or "failed"
    step: int
    message: str = ""
    wall_s: float = 0.0


def finished_step(folder: Path) -> int | None:
    """Step of the newest complete checkpoint in ``folder`` (None: no run or none yet)."""
    from stlc.training import checkpoint

    if not (folder / "run.json").is_file():
        return None
    steps = [s for p in checkpoint.list_steps(folder) if (s := checkpoint.step_of(p)) is not None]
    return max(steps) if steps else None


def is_finished(folder: Path, steps: int) -> bool:
    """Its newest checkpoint is at ``steps``; or, for a folder of small files only (results
    collected with ``stlc sweep --collect`` and copied back), its progress.csv reaches ``steps``."""
    from stlc.training.run_dir import read_progress

    done = finished_step(folder)
    if done is not None:
        return done >= steps
    progress = folder / "progress.csv"
    if not (folder / "run.json").is_file() or not progress.is_file() or (folder / "checkpoints").exists():
        return False
    rows = read_progress(progress)
    return bool(rows) and rows[-1]["step"] >= steps


_START_FILES = ("spec.stl", "config.toml")
"""What a starting run writes before its run.json (see run_dir.write_run_files)."""


def _clear_stale_start(folder: Path) -> None:
    """A trial killed between creating its folder and writing run.json leaves an empty
    ``checkpoints/``, maybe ``spec.stl``/``config.toml`` and temp files; remove exactly that,
    never a folder with anything else in it (a checkpoint, a progress.csv, a user's file)."""
    if not folder.is_dir() or (folder / "run.json").exists():
        return

    def stale(entry: Path) -> bool:
        if entry.name == "checkpoints":
            return entry.is_dir() and not any(entry.iterdir())
        return entry.is_file() and (entry.name in _START_FILES or
                                    (entry.name.startswith(".") and ".tmp" in entry.name))

    if all(stale(e) for e in folder.iterdir()):
        shutil.rmtree(folder)


def config_mismatches(trials: Any, out: Path) -> list[str]:
    """Trials whose existing folder was trained with another algorithm or spec than the sweep
    file now asks for (the run-length and bookkeeping fields may differ).  A finished trial
    would otherwise be skipped and its old results reported as the new variant's."""
    from stlc.training.run_dir import differing_fields, read_config, read_run_json, sha256_text

    problems = []
    for trial in trials:
        folder = trial.folder(out)
        if not (folder / "run.json").is_file():
            continue
        try:
            saved = read_config(folder).to_dict()   # every field: a missing one reads as it ran
            info = read_run_json(folder)
        except UsageError as exc:
            problems.append(f"  {trial.name}: {exc}")
            continue
        try:
            config = as_saved(trial.config, folder, trial.env_id, _compile(trial.spec_text, folder / "spec.stl"))
        except (UsageError, SpecError) as exc:
            problems.append(f"  {trial.name}: {exc}")
            continue
        now = config.resolve_critic_input(privileged_dim=1).to_dict()   # a trial's τd-MDP is stlc's
        diffs = [f"{k} {saved.get(k)!r} → {now.get(k)!r}" for k in differing_fields(saved, now)]
        if info.get("spec_sha256") not in (None, sha256_text(trial.spec_text)):
            diffs.append("the spec's text changed")
        if diffs:
            problems.append(f"  {trial.name}: " + ", ".join(diffs))
    return problems


def as_saved(config: Any, folder: Path, env_id: str | None, spec: Any) -> Any:
    """``config`` with the existing run's ``obs_scale``, ``env_options`` and ``spec_units`` where they
    differ from it in name only (``spec_units = "auto"`` is saved as the ranges it resolved to): a
    run from before ``obs_scale`` existed reads it as ``"plant"`` (the same scaling as ``"auto"``
    for a plant that declares one), and one of another plant from before plants declared their
    options saved the robot's ``wrap_angle``, which it was never built with."""
    from stlc.training.envs import env_factory
    from stlc.training.obs_scaling import as_json
    from stlc.training.plant_source import built_options
    from stlc.training.run_dir import read_config, read_run_json

    saved, info = read_config(folder), read_run_json(folder)
    factory = env_factory(env_id)
    changes: dict[str, Any] = {}
    if saved.obs_scale != config.obs_scale and "obs_scale" in info:
        plant = factory.make_plant(factory.env_options(config))
        try:
            scale = as_json(factory.resolved_obs_scale(spec, config, plant)[0])
        finally:
            plant.close()
        if scale == info["obs_scale"]:
            changes["obs_scale"] = saved.obs_scale
    if (saved.env_options != config.env_options and built_options(factory.env_id, saved.env_options)
            == built_options(factory.env_id, config.env_options)):
        changes["env_options"] = saved.env_options
    if config.spec_units == "auto" and not isinstance(saved.spec_units, str):
        from stlc.training import spec_units

        options = factory.env_options(config.replace(**changes) if changes else config)
        plant = factory.make_plant(options)
        try:   # "auto" resolves to ranges at the start: the same ranges are the same choice
            if spec_units.resolve(config, plant, spec).spec_units == saved.spec_units:
                changes["spec_units"] = saved.spec_units
        finally:
            plant.close()
    if config.time_left == "auto" and config.time_left_for(spec) == saved.time_left:
        changes["time_left"] = saved.time_left   # "auto" is saved as what it resolved to
    return config.replace(**changes) if changes else config


def run_trial(trial: Any, out: str | Path, *, command: str, progress: str = "none",
              threads: int | None = None) -> TrialResult:
    """Train (or resume, or skip) ``trial`` into ``out/<variant>/seed<k>``; never raises for
    a user error: a bad config or a diverged run comes back as status "failed" with its message
    (a retry would fail the same way); other exceptions propagate, so Ray retries them."""
    from stlc.training.envs import env_factory
    from stlc.training.loop import train
    from stlc.training.run_dir import SPEC_COPY, sha256_text
    from stlc.training.run_setup import run_record

    out = Path(out)
    folder = trial.folder(out)
    t0 = time.perf_counter()
    config = trial.config if threads is None else trial.config.replace(threads=threads)
    if is_finished(folder, config.steps):
        return TrialResult(trial.name, "skipped", finished_step(folder) or 0)
    if (out / STOP_FILE).exists():  # queued behind the stop: do not load a buffer to save it again
        return TrialResult(trial.name, "interrupted", finished_step(folder) or 0, NOT_STARTED)
    _clear_stale_start(folder)
    resume = (folder / "run.json").is_file()
    try:
        spec = _compile(trial.spec_text, folder / SPEC_COPY)
        factory = env_factory(trial.env_id)
        if resume:
            config = as_saved(config, folder, trial.env_id, spec)
        config, plant = run_record(factory, spec, config)
        info = {"spec_path": SPEC_COPY, "spec_sha256": sha256_text(trial.spec_text), **plant,
                "command": command, "sweep_trial": trial.name, "host": os.uname().nodename}
        result = train(factory, spec, config, folder, seeds=[trial.seed], resume=resume,
                       progress=progress, run_info=info, spec_text=trial.spec_text,
                       stop_when=lambda: (out / STOP_FILE).exists(),
                       stop_signals=(signal.SIGINT,))   # a terminated worker dies: Ray retries it
    except (UsageError, SpecError, TraceError) as exc:
        return TrialResult(trial.name, "failed", finished_step(folder) or 0, str(exc),
                           time.perf_counter() - t0)
    return TrialResult(trial.name, result.status, result.step, "", time.perf_counter() - t0)


def _compile(text: str, where: Path) -> Any:
    """The spec from its text (the worker may not see the sweep file's folder)."""
    from stlc.compile.api import loads

    spec = loads(text, filename=str(where))
    spec.checked.require_fragment()
    return spec
