"""The run folder: what a training run leaves behind, and how it is (re)opened.

    DIR/
      run.json          what was trained: spec sha256, env id, spaces, seeds, command, threads
      spec.stl          a copy of the spec trained on (the folder is portable)
      config.toml       the resolved TrainConfig
      progress.csv      one row per evaluation and seed (the paper's two indices + losses)
      checkpoints/      ckpt_<step>/ (last K) and best/ (see checkpoint.py)
      eval/             written by ``stlc eval``

Small files are written atomically (temp file, fsync, ``os.replace``) so that a
crash or a Ctrl-C never leaves a half-written ``run.json`` or ``config.toml``.
"""
from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import itertools
import json
import os
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from stlc.config import TrainConfig, dump_toml, from_mapping, preset, read_toml
from stlc.errors import UsageError

PROGRESS_COLUMNS = ("step", "seed", "return_mean", "return_std", "success_rate",
                    "robustness_mean", "alpha", "critic_loss", "actor_loss",
                    "wall_time_s", "steps_per_s")


SPEC_COPY = "spec.stl"
"""The run's own copy of its spec, next to run.json."""


def spec_file(out: Path, info: Mapping[str, Any]) -> Path:
    """Where a run's spec is: its copy, else (runs made before copies) run.json's path."""
    copy = out / SPEC_COPY
    if copy.is_file():
        return copy
    saved = info.get("spec_path")
    if not saved:
        raise UsageError(f"{out}: the run names no spec (no {SPEC_COPY}, no spec_path in run.json); "
                         "pass the spec file")
    path = Path(saved)
    return path if path.is_absolute() else out / path


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def fsync_dir(path: Path) -> None:
    """Make a rename inside ``path`` durable (a no-op where directories can't be opened)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never half."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:  # a full disk, a read-only folder: a message, not a traceback
        tmp.unlink(missing_ok=True)
        raise UsageError(f"could not write {path}: {exc.strerror or exc}; "
                         "the previous version and the checkpoints are intact") from None
    fsync_dir(path.parent)


def check_out(out: Path, *, resume: bool, overwrite: bool) -> bool:
    """Refuse to clobber an existing run by accident; True if ``out`` must be cleared first."""
    if resume:
        if not (out / "run.json").is_file():
            raise UsageError(f"{out}: no run to resume here (run.json not found)")
        return False
    if not out.exists() or (out.is_dir() and not any(out.iterdir())):
        return False
    if not overwrite:
        raise UsageError(f"{out} already exists; pass --resume to continue that run "
                         "or --overwrite to replace it")
    if not (out.is_dir() and (out / "run.json").is_file()):
        raise UsageError(f"{out} exists and is not an stlc run folder (no run.json); "
                         "refusing to delete it with --overwrite; choose another --out")
    return True


def prepare(out_dir: str | Path, *, resume: bool, overwrite: bool) -> Path:
    """Check the output folder (see :func:`check_out`), clear it if asked, create it."""
    out = Path(out_dir)
    try:
        if check_out(out, resume=resume, overwrite=overwrite):
            shutil.rmtree(out)
        (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the run folder {out}: {exc.strerror or exc}") from None
    return out


def write_run_files(out: Path, config: TrainConfig, run_info: Mapping[str, Any],
                    spec_text: str | None = None) -> None:
    if spec_text is not None:
        write_atomic(out / SPEC_COPY, spec_text.encode("utf-8"))
    write_atomic(out / "config.toml", dump_toml(config).encode("utf-8"))
    write_run_json(out, run_info)


def write_run_json(out: Path, run_info: Mapping[str, Any]) -> None:
    """run.json, atomically (a later entry — divergence, peak memory — rewrites the whole file)."""
    write_atomic(out / "run.json", (json.dumps(dict(run_info), indent=2) + "\n").encode("utf-8"))


def read_run_json(out: Path) -> dict[str, Any]:
    try:
        info = json.loads((out / "run.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(f"{out} is not an stlc run folder (run.json not found)") from None
    except NotADirectoryError:
        raise UsageError(f"{out} is a file, not a run folder (the folder `stlc train --out` "
                         "wrote: run.json, config.toml, checkpoints/)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UsageError(f"{out / 'run.json'} is not valid JSON: {exc}") from None
    if not isinstance(info, dict):
        raise UsageError(f"{out / 'run.json'} is not an stlc run record (a JSON object), "
                         f"it holds a {type(info).__name__}")
    return info


def read_config(out: Path) -> TrainConfig:
    """A run's saved config.  It holds every field stlc had when the run was written; a field it
    lacks is newer than the run, and every algorithm switch came in at the paper's value (the
    behaviour before it existed), so a missing one reads as the ``paper`` preset's — not as
    today's default, which may have moved on since — nor as its preset's, which names a newer
    field only to pin it."""
    data = read_toml(out / "config.toml")
    saved = dict(data.get("train", data))
    name = saved.pop("preset", "")            # its values are all saved, resolved: none re-applied
    return from_mapping(saved, base=before_the_field_existed()).replace(preset=name)


RESUMABLE = frozenset({"steps", "device", "threads", "flush_denormal", "eval_every", "checkpoint_every",
                       "keep_checkpoints", "tensorboard"})
"""Config fields a resumed run may change: run length, execution and bookkeeping, not the algorithm
(a run started before ``flush_denormal`` existed resumes flushed unless told otherwise)."""


def config_differences(saved: Mapping[str, Any], now: Mapping[str, Any], name: str,
                       now_name: str = "now") -> list[str]:
    """The algorithm fields (all but :data:`RESUMABLE`) on which a checkpoint's saved config and
    ``now`` differ, one line each.  A field the checkpoint lacks was added to stlc after the run
    started: the run has had the value it came in at (the paper's,
    :func:`before_the_field_existed`) all along."""
    saved = {**before_the_field_existed().to_dict(), **saved}
    return [f"  {k}: {name} has {saved.get(k)!r}, {now_name} {now.get(k)!r}"
            for k in differing_fields(saved, now)]


def differing_fields(saved: Mapping[str, Any], now: Mapping[str, Any]) -> list[str]:
    """The algorithm fields (all but :data:`RESUMABLE`) whose values differ, sorted."""
    return [k for k in sorted((set(saved) | set(now)) - RESUMABLE) if saved.get(k) != now.get(k)]


def check_config_of_checkpoint(meta: Mapping[str, Any], cfg: TrainConfig, run: Path, name: str) -> None:
    """Refuse to load a checkpoint whose algorithm config.toml no longer describes (a file edited
    or cut short: a missing field reads as the paper's value), before it builds the wrong
    networks or the wrong agent's flags."""
    if "config" not in meta:   # checkpoints from before stlc saved their config
        return
    diffs = config_differences(meta["config"], cfg.to_dict(), name, "config.toml")
    if diffs:
        raise UsageError(f"{run / 'config.toml'} does not describe {name} (edited or cut short?):\n"
                         + "\n".join(diffs)
                         + f"\nhint: put back the values {name} was trained with (listed above)")


def before_the_field_existed() -> TrainConfig:
    """The paper preset's algorithm under stlc's run settings, named as no preset."""
    return dataclasses.replace(preset("paper"), preset="")


class ProgressLog:
    """``progress.csv``: appended one evaluation at a time, cut back to a checkpoint on resume."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def append(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Append rows with one write + fsync, so an interrupt leaves whole lines only."""
        buf = io.StringIO()
        writer = csv.DictWriter(buf, PROGRESS_COLUMNS, lineterminator="\n")
        if not self.path.exists() or self.path.stat().st_size == 0:
            writer.writeheader()
        writer.writerows({k: _fmt(row.get(k)) for k in PROGRESS_COLUMNS} for row in rows)
        try:
            with open(self.path, "a", encoding="utf-8") as fh:
                fh.write(buf.getvalue())
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:  # a full disk: stop cleanly; resume cuts a torn last line
            raise UsageError(f"could not append to {self.path}: {exc.strerror or exc}; "
                             "the checkpoints already written are intact") from None

    def truncate_after(self, step: int) -> Path | None:
        """Drop rows written after ``step`` (the resumed run computes them again).  Lines that
        cannot be read (torn by a crash, edited by hand) are dropped too, but the file as it was is
        kept first as ``progress.csv.torn``, whose path is returned (None when nothing was torn)."""
        if not self.path.exists():
            return None
        rows, torn = _read_progress(self.path, unterminated_is_torn=True)
        kept = [r for r in rows if int(r["step"]) <= step]
        kept_copy = None
        if torn:   # a second tear gets a copy of its own: .torn, .torn2, …
            names = (self.path.name + ".torn" + (str(k) if k > 1 else "") for k in itertools.count(1))
            kept_copy = next(self.path.with_name(n) for n in names if not self.path.with_name(n).exists())
            write_atomic(kept_copy, self.path.read_bytes())
        buf = io.StringIO()
        writer = csv.DictWriter(buf, PROGRESS_COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: _fmt(r.get(k)) for k in PROGRESS_COLUMNS} for r in kept)
        write_atomic(self.path, buf.getvalue().encode("utf-8"))
        return kept_copy


def _fmt(value: Any) -> Any:
    if isinstance(value, float):
        return f"{value:.6g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.6e}"
    return "" if value is None else value


def read_progress(path: Path) -> list[dict[str, Any]]:
    """Rows of a progress.csv as dicts of floats (ints for step/seed); torn lines skipped."""
    return _read_progress(path, unterminated_is_torn=False)[0]


def _read_progress(path: Path, unterminated_is_torn: bool) -> tuple[list[dict[str, Any]], int]:
    """The rows, and how many lines were torn: a line with more or fewer fields than the header or
    a value that is not a number.  With ``unterminated_is_torn`` (resume) a last line without its
    newline is torn too: an append cut short ends a number early ("0.170352" read as "0.1"), which
    no field count shows; a reader keeps such a line when it parses (an editor may drop the last
    newline).  The file holds numbers only, so a line splits at its commas: no quoting to go wrong."""
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines(keepends=True)
    torn = 0
    if lines and not lines[-1].endswith("\n") and unterminated_is_torn:
        lines, torn = lines[:-1], 1
    if not lines:
        return [], torn
    header = lines[0].rstrip("\r\n").split(",")
    rows: list[dict[str, Any]] = []
    for line in lines[1:]:
        fields = line.rstrip("\r\n").split(",")
        try:
            if len(fields) != len(header):
                raise ValueError
            row: dict[str, Any] = {k: float(v) if v != "" else float("nan")
                                   for k, v in zip(header, fields) if k in PROGRESS_COLUMNS}
            row["step"] = int(row["step"])
            row["seed"] = int(row.get("seed", 0)) if row.get("seed") == row.get("seed") else 0
        except (TypeError, ValueError, KeyError):
            torn += 1
            continue
        rows.append(row)
    return rows, torn
