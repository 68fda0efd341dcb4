"""The loop with the real SACAgent and ReplayBuffer: resume is exact, seeds independent."""
from __future__ import annotations

from pathlib import Path

import pytest
import torch

from stlc.training import checkpoint
from stlc.training.loop import train
from tests.paper_config import paper_config

from test_loop_fakes import BandEnv

CFG = paper_config(steps=40, hidden=32, buffer_size=100, batch_size=8, learning_starts=10,
                  eval_every=20, eval_episodes=3, checkpoint_every=20, threads=1)
# threads=1: tiny GEMMs on a shared 2-core machine are 100x slower with 2 OpenMP threads


def _weights(out: Path) -> dict[str, torch.Tensor]:
    return checkpoint.load(checkpoint.list_steps(out)[-1]).weights


def _run(out: Path, steps: int, **kw: object) -> None:
    train(BandEnv, None, CFG.replace(steps=steps), out, progress="none", **kw)  # type: ignore[arg-type]


def test_train_n_plus_resume_n_equals_train_2n(tmp_path: Path) -> None:
    _run(tmp_path / "full", 80, seeds=[0, 1])
    _run(tmp_path / "half", 40, seeds=[0, 1])
    _run(tmp_path / "half", 80, seeds=[0, 1], resume=True)
    full, half = _weights(tmp_path / "full"), _weights(tmp_path / "half")
    assert full.keys() == half.keys() and len(full) > 0
    for key in full:
        assert torch.equal(full[key], half[key]), key
    rng_full = checkpoint.load(checkpoint.list_steps(tmp_path / "full")[-1]).rng
    rng_half = checkpoint.load(checkpoint.list_steps(tmp_path / "half")[-1]).rng
    assert all(torch.equal(rng_full[k], rng_half[k]) for k in rng_full)


@pytest.mark.parametrize("seed", [3])
def test_a_seed_alone_matches_it_among_others(tmp_path: Path, seed: int) -> None:
    _run(tmp_path / "one", 40, seeds=[seed])
    _run(tmp_path / "many", 40, seeds=[0, seed])
    alone, many = _weights(tmp_path / "one"), _weights(tmp_path / "many")
    key = next(k for k in alone if alone[k].dim() >= 1 and alone[k].shape[0] == 1 and k in many)
    torch.testing.assert_close(alone[key][0], many[key][1], atol=1e-5, rtol=1e-5)
