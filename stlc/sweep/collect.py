"""Copy a sweep's small files (progress.csv, config.toml, run.json, spec.stl) elsewhere.

For committing results: the checkpoints (replay buffers, tens of MB each) stay behind, the
folder layout ``<variant>/seed<k>/`` is kept, so ``stlc sweep --report`` works on the copy.
By default only finished trials are copied (a trial in progress would be stale at once).
"""
from __future__ import annotations

import shutil
from pathlib import Path

from stlc.errors import UsageError

SMALL_FILES = ("progress.csv", "config.toml", "run.json", "spec.stl")


def collect(sweep: Path, dest: Path, *, partial: bool = False) -> list[str]:
    """Copy the small files of every (finished, unless ``partial``) trial; return their names."""
    from stlc.config import TrainConfig
    from stlc.sweep.trial import is_finished
    from stlc.training.run_dir import read_config

    if not sweep.is_dir():
        raise UsageError(f"--collect {sweep}: not a folder")
    copied = []
    for run_json in sorted(sweep.rglob("run.json")):
        trial = run_json.parent
        rel = trial.relative_to(sweep)
        if "checkpoints" in rel.parts:
            continue
        try:
            steps = read_config(trial).steps
        except UsageError:
            steps = TrainConfig().steps
        if not partial and not is_finished(trial, steps):
            continue
        target = dest / rel
        try:
            target.mkdir(parents=True, exist_ok=True)
            for name in SMALL_FILES:
                if (trial / name).is_file():
                    shutil.copyfile(trial / name, target / name)
        except OSError as exc:
            raise UsageError(f"cannot copy {trial} to {target}: {exc.strerror or exc}") from None
        copied.append(rel.as_posix())
    return copied
