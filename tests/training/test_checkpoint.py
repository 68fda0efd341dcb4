"""Checkpoints: atomic, verified by manifest, never unpickled, refused when wrong."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from stlc.errors import UsageError
from stlc.training import checkpoint
from stlc.training.checkpoint import CorruptCheckpoint


def _save(run: Path, step: int, **meta_extra: object) -> Path:
    meta = {"step": step, "spec_sha256": "abc", "env_id": "E", **meta_extra}
    return checkpoint.save(
        run, f"ckpt_{step}", meta=meta,
        weights={"w": torch.full((2, 3), float(step)), "n": torch.tensor(step)},
        rng={"g": torch.Generator().manual_seed(step).get_state()},
        buffer={"data": np.arange(6, dtype=np.float32).reshape(1, 2, 3),
                "pos": np.array(2, dtype=np.int64)})


def test_roundtrip_keeps_values_shapes_and_dtypes(tmp_path: Path) -> None:
    path = _save(tmp_path, 100)
    ck = checkpoint.load(path)
    assert ck.step == 100 and ck.meta["env_id"] == "E"
    assert torch.equal(ck.weights["w"], torch.full((2, 3), 100.0))
    assert ck.weights["n"].shape == () and ck.buffer is not None
    assert ck.buffer["pos"].shape == () and ck.buffer["data"].dtype == np.float32
    assert sorted(p.name for p in path.iterdir()) == [
        "MANIFEST.json", "buffer.safetensors", "meta.json", "rng.safetensors", "weights.safetensors"]


def test_no_pickle_anywhere(tmp_path: Path) -> None:
    path = _save(tmp_path, 1)
    for f in path.iterdir():
        assert not f.read_bytes().startswith(b"\x80"), f"{f.name} looks like a pickle"


def test_corrupt_latest_is_refused_naming_the_last_good(tmp_path: Path) -> None:
    _save(tmp_path, 300)
    bad = _save(tmp_path, 400)
    data = bytearray((bad / "weights.safetensors").read_bytes())
    data[-1] ^= 0xFF
    (bad / "weights.safetensors").write_bytes(bytes(data))
    with pytest.raises(CorruptCheckpoint, match=r"ckpt_400 is corrupt \(weights.safetensors: "
                                                r"sha256 mismatch\); last good is ckpt_300"):
        checkpoint.load_latest(tmp_path)
    other = _save(tmp_path / "other", 1)
    (other / "buffer.safetensors").unlink()
    with pytest.raises(CorruptCheckpoint, match=r"buffer\.safetensors: missing"):
        checkpoint.load(other)


def test_incomplete_and_temporary_folders_are_skipped(tmp_path: Path) -> None:
    _save(tmp_path, 300)
    killed = _save(tmp_path, 400)
    (killed / "MANIFEST.json").unlink()                 # as if killed before the manifest
    (tmp_path / "checkpoints" / ".tmp-ckpt_500-1").mkdir()   # killed mid-write
    assert checkpoint.load_latest(tmp_path).step == 300  # type: ignore[union-attr]
    checkpoint.prune(tmp_path, keep=3)
    assert not (tmp_path / "checkpoints" / ".tmp-ckpt_500-1").exists()


def test_saving_the_same_step_twice_replaces_it(tmp_path: Path) -> None:
    _save(tmp_path, 7)
    _save(tmp_path, 7, note="second")
    assert checkpoint.load_latest(tmp_path).meta["note"] == "second"  # type: ignore[union-attr]
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == ["ckpt_7"]


def test_prune_keeps_the_newest(tmp_path: Path) -> None:
    for step in (5, 10, 20, 100):
        _save(tmp_path, step)
    checkpoint.prune(tmp_path, keep=2)
    assert [checkpoint.step_of(p) for p in checkpoint.list_steps(tmp_path)] == [20, 100]


def test_resolve_latest_best_and_step(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="no complete checkpoint"):
        checkpoint.resolve(tmp_path, "latest")
    _save(tmp_path, 10)
    _save(tmp_path, 20)
    assert checkpoint.resolve(tmp_path, "latest").name == "ckpt_20"
    assert checkpoint.resolve(tmp_path, "10").name == "ckpt_10"
    with pytest.raises(UsageError, match="available steps: 10, 20"):
        checkpoint.resolve(tmp_path, "15")
    with pytest.raises(UsageError, match="no best checkpoint"):
        checkpoint.resolve(tmp_path, "best")


def test_mismatch_shows_the_difference(tmp_path: Path) -> None:
    meta = json.loads((_save(tmp_path, 1) / "meta.json").read_text())
    with pytest.raises(UsageError, match=r"(?s)ckpt_1 was written by a different run.*"
                                         r"spec_sha256: ckpt_1 has \"abc\", this run has \"def\""):
        checkpoint.check_compatible(meta, {"spec_sha256": "def", "env_id": "E"}, "ckpt_1")
    checkpoint.check_compatible(meta, {"spec_sha256": "abc", "env_id": "E"}, "ckpt_1")


def test_a_full_disk_leaves_the_previous_checkpoint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _save(tmp_path, 10)

    def full(path: Path, data: bytes) -> dict:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(checkpoint, "_write", full)
    with pytest.raises(UsageError, match=r"could not write checkpoint ckpt_20.*No space left.*intact"):
        _save(tmp_path, 20)
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == ["ckpt_10"]
    assert checkpoint.load_latest(tmp_path).step == 10  # type: ignore[union-attr]


def test_a_kill_between_the_two_renames_keeps_the_previous_best(tmp_path: Path) -> None:
    """``best`` is replaced by renaming it aside, then the new one in: a kill in between leaves
    only ``.old-best-<pid>``, which is complete and must come back, not be pruned."""
    import os
    import shutil

    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    meta = {"step": 5, "format": checkpoint.FORMAT}
    checkpoint.save(run, "best", meta=meta, weights={"w": torch.ones(2)}, rng={}, buffer=None)
    root = run / "checkpoints"
    os.replace(root / "best", root / ".old-best-999999")   # the kill: the new best never arrived
    assert checkpoint.load(checkpoint.resolve(run, "best")).meta["step"] == 5
    os.replace(root / "best", root / ".old-best-999999")
    checkpoint.prune(run, keep=3)
    assert (root / "best").is_dir() and not list(root.glob(".old-*"))
    shutil.rmtree(root / "best")
