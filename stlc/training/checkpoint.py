"""Checkpoints that survive Ctrl-C, ``kill -9`` and full disks, and are never unpickled.

    DIR/checkpoints/ckpt_<step>/
      weights.safetensors   agent.state_dict(): networks, targets, optimisers, log α
      buffer.safetensors    replay buffer arrays (absent in ``best/``)
      rng.safetensors       agent.rng_state(): torch generators
      meta.json             step, spec sha256, env id, spaces, stlc version, seeds, config,
                            loop state (numpy RNG states as JSON, episode counters, ...)
      MANIFEST.json         sha256 and size of each file above: written last

A checkpoint is written into ``.tmp-*``, every file fsynced, the manifest last,
then the folder renamed into place: a folder named ``ckpt_*`` with a manifest is
complete, and one whose files do not match their manifest is corrupt.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import safetensors.numpy
import safetensors.torch
import torch

from stlc.errors import UsageError
from stlc.training.run_dir import fsync_dir

FORMAT = 1
MANIFEST = "MANIFEST.json"
_CKPT = re.compile(r"^ckpt_(\d+)$")


@dataclass
class Checkpoint:
    """A loaded checkpoint; ``buffer`` is None for ``best/`` (weights only)."""

    path: Path
    meta: dict[str, Any]
    weights: dict[str, torch.Tensor]
    rng: dict[str, torch.Tensor]
    buffer: dict[str, np.ndarray] | None

    @property
    def step(self) -> int:
        return int(self.meta["step"])


class CorruptCheckpoint(UsageError):
    """A checkpoint whose files do not match its manifest (or cannot be parsed)."""


def checkpoints_dir(run: Path) -> Path:
    return Path(run) / "checkpoints"


def _write(path: Path, data: bytes) -> dict[str, Any]:
    with open(path, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    return {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}


def _tensors(d: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    # clone: safetensors refuses tensors that share storage (views of fused weights)
    return {k: v.detach().to("cpu").contiguous().clone() for k, v in d.items()}


def save(run: Path, name: str, *, meta: Mapping[str, Any], weights: Mapping[str, torch.Tensor],
         rng: Mapping[str, torch.Tensor], buffer: Mapping[str, np.ndarray] | None) -> Path:
    """Write checkpoint ``name`` atomically; an existing one of that name is replaced.

    A failed write (full disk, permissions) removes its temp folder and raises a
    UsageError; the checkpoints already there are untouched.
    """
    root = checkpoints_dir(run)
    root.mkdir(parents=True, exist_ok=True)
    tmp = root / f".tmp-{name}-{os.getpid()}"
    try:
        _write_folder(tmp, meta, weights, rng, buffer)
        _move_into_place(tmp, root / name)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise UsageError(f"could not write checkpoint {name} in {root}: {exc}; "
                         "the earlier checkpoints are intact") from None
    return root / name


def _write_folder(tmp: Path, meta: Mapping[str, Any], weights: Mapping[str, torch.Tensor],
                  rng: Mapping[str, torch.Tensor], buffer: Mapping[str, np.ndarray] | None) -> None:
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    files = {
        "weights.safetensors": _write(tmp / "weights.safetensors",
                                      safetensors.torch.save(_tensors(weights))),
        "rng.safetensors": _write(tmp / "rng.safetensors", safetensors.torch.save(_tensors(rng))),
    }
    if buffer is not None:
        # not np.ascontiguousarray: it turns 0-d arrays (ring position, size) into 1-d
        arrays = {k: np.asarray(v, order="C") for k, v in buffer.items()}
        files["buffer.safetensors"] = _write(tmp / "buffer.safetensors",
                                             safetensors.numpy.save(arrays))
    files["meta.json"] = _write(tmp / "meta.json",
                                json.dumps(dict(meta), indent=1).encode("utf-8"))
    _write(tmp / MANIFEST, json.dumps({"format": FORMAT, "files": files}, indent=1).encode())
    fsync_dir(tmp)


def _move_into_place(tmp: Path, final: Path) -> None:
    if final.exists():  # same step saved twice (e.g. resumed and stopped at once)
        old = final.with_name(f".old-{final.name}-{os.getpid()}")
        os.replace(final, old)
        os.replace(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, final)
    fsync_dir(final.parent)


def step_of(path: Path) -> int | None:
    m = _CKPT.match(path.name)
    return int(m.group(1)) if m else None


def list_steps(run: Path) -> list[Path]:
    """``ckpt_<step>`` folders holding a manifest (complete), oldest first."""
    root = checkpoints_dir(run)
    if not root.is_dir():
        return []
    found = [p for p in root.iterdir() if p.is_dir() and step_of(p) is not None
             and (p / MANIFEST).is_file()]
    return sorted(found, key=lambda p: step_of(p) or 0)


def verify(path: Path) -> dict[str, bytes]:
    """The checkpoint's files as bytes, after checking each against the manifest."""
    try:
        manifest = json.loads((path / MANIFEST).read_text(encoding="utf-8"))
        files = manifest["files"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CorruptCheckpoint(f"{path.name} is corrupt ({MANIFEST}: {exc})") from None
    if manifest.get("format") != FORMAT:
        raise CorruptCheckpoint(f"{path.name} has format {manifest.get('format')}; "
                                f"this stlc reads format {FORMAT}")
    out: dict[str, bytes] = {}
    for fname, entry in files.items():
        try:
            data = (path / fname).read_bytes()
        except OSError:
            raise CorruptCheckpoint(f"{path.name} is corrupt ({fname}: missing)") from None
        if len(data) != entry.get("bytes") or hashlib.sha256(data).hexdigest() != entry.get("sha256"):
            raise CorruptCheckpoint(f"{path.name} is corrupt ({fname}: sha256 mismatch)")
        out[fname] = data
    return out


def load(path: Path) -> Checkpoint:
    """Verify and parse a checkpoint (safetensors and JSON only: nothing is unpickled)."""
    blobs = verify(path)
    try:
        meta = json.loads(blobs["meta.json"].decode("utf-8"))
        weights = safetensors.torch.load(blobs["weights.safetensors"])
        rng = safetensors.torch.load(blobs["rng.safetensors"])
        buf = blobs.get("buffer.safetensors")
        buffer = safetensors.numpy.load(buf) if buf is not None else None
    except Exception as exc:  # a manifest that lies about valid-looking bytes
        raise CorruptCheckpoint(f"{path.name} is corrupt (cannot parse: {exc})") from None
    return Checkpoint(path, meta, weights, rng, buffer)


def load_latest(run: Path) -> Checkpoint | None:
    """The newest checkpoint; a corrupt newest one is refused, naming the last good one."""
    steps = list_steps(run)
    if not steps:
        return None
    try:
        return load(steps[-1])
    except CorruptCheckpoint as err:
        good = next((p.name for p in reversed(steps[:-1]) if _is_good(p)), None)
        tail = (f"; last good is {good} (move {steps[-1]} away to resume from it)"
                if good else "; no earlier good checkpoint")
        raise CorruptCheckpoint(str(err) + tail) from None


def _is_good(path: Path) -> bool:
    try:
        verify(path)
        return True
    except CorruptCheckpoint:
        return False


def resolve(run: Path, which: str) -> Path:
    """``latest``, ``best`` or a step number → the checkpoint folder (for ``stlc eval``)."""
    if which == "best":
        recover_replaced(checkpoints_dir(run))
        path = checkpoints_dir(run) / "best"
        if not (path / MANIFEST).is_file():
            raise UsageError(f"{run}: no best checkpoint yet (one is written at each "
                             "evaluation that improves the success rate)")
        return path
    steps = list_steps(run)
    if which == "latest":
        if not steps:
            raise UsageError(f"{run}: no complete checkpoint in {checkpoints_dir(run)}")
        return steps[-1]
    if not which.isdigit():
        raise UsageError(f"the checkpoint must be 'latest', 'best' or a step number, got {which!r}")
    for p in steps:
        if step_of(p) == int(which):
            return p
    known = ", ".join(str(step_of(p)) for p in steps) or "none"
    raise UsageError(f"{run}: no checkpoint at step {which}; available steps: {known}")


def prune(run: Path, keep: int, keep_also: str | None = None) -> None:
    """Keep the newest ``keep`` checkpoints and ``keep_also`` (a diverging run's last sound one);
    remove older ones and stale temp folders."""
    root = checkpoints_dir(run)
    recover_replaced(root)
    for p in list_steps(run)[:-keep] if keep > 0 else []:
        if p.name != keep_also:
            shutil.rmtree(p, ignore_errors=True)
    for p in [*root.glob(".tmp-*"), *root.glob(".old-*")]:  # left by a kill mid-save
        if not p.name.endswith(f"-{os.getpid()}"):
            shutil.rmtree(p, ignore_errors=True)


def recover_replaced(root: Path) -> None:
    """A kill between the two renames of :func:`_move_into_place` leaves ``<name>`` missing and
    its previous version in ``.old-<name>-<pid>``: put it back (it was complete)."""
    for old in root.glob(".old-*"):
        name = old.name[len(".old-"):].rsplit("-", 1)[0]
        if name and not (root / name).exists() and not old.name.endswith(f"-{os.getpid()}"):
            os.replace(old, root / name)


def check_compatible(meta: Mapping[str, Any], expected: Mapping[str, Any], name: str,
                     doing: str = "resume") -> None:
    """Refuse a checkpoint written for another spec, env, spaces, seeds or stlc version
    (``doing``: what is refused, "resume" or "load"; the hints are for a resume)."""
    differ = [key for key, value in expected.items() if meta.get(key) != value]
    diffs = [f"  {key}: {name} has {_short(meta.get(key))}, this run has {_short(expected[key])}"
             for key in differ]
    hints = [_HINTS[key] for key in differ if key in _HINTS] if doing == "resume" else []
    if diffs:
        raise UsageError(f"{name} was written by a different run; refusing to {doing}:\n"
                         + "\n".join(diffs) + "".join(f"\nhint: {h}" for h in hints))


_HINTS = {
    "spec_sha256": "the spec given is not the one the run was trained on (its copy is the run "
                   "folder's spec.stl): resume with `stlc train --resume DIR` and no spec, or train "
                   "the new spec into a new --out folder",
    "env_id": "resume without --env (the run keeps its env), or train the other env into a new folder",
}
"""What to do when a resume names another spec or env than the run's: the usual slip."""


def _short(value: Any) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 120 else text[:117] + "..."
