"""Both learners and both update orders inside the real training loop (config ``learner``)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

from stlc.training import checkpoint
from stlc.training.loop import train
from tests.paper_config import paper_config

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "training"))
from test_loop_fakes import BandEnv

CFG = paper_config(steps=40, hidden=32, buffer_size=100, batch_size=8, learning_starts=10,
                  eval_every=20, eval_episodes=3, checkpoint_every=20, threads=1)


def _weights(out: Path, **changes: object) -> dict[str, torch.Tensor]:
    train(BandEnv, None, CFG.replace(**changes), out, seeds=[0, 1], progress="none")  # type: ignore[arg-type]
    return checkpoint.load(checkpoint.list_steps(out)[-1]).weights


@pytest.mark.parametrize("order", ["joint", "sequential"])
def test_plain_and_fast_learners_train_alike(tmp_path: Path, order: str) -> None:
    """Same seeds: same initial weights, noise and mini-batches, so the runs stay together."""
    fast = _weights(tmp_path / "fast", update_order=order)
    plain = _weights(tmp_path / "plain", update_order=order, learner="plain")
    assert fast.keys() == plain.keys() and "actor.w0" in plain
    assert int(plain["updates"]) == int(fast["updates"]) > 20 and plain["actor.w0"].shape == (2, 32, 2)
    for k in fast:
        torch.testing.assert_close(fast[k], plain[k], rtol=1e-4, atol=1e-4, msg=k)


def test_plain_sequential_log_alpha_runs(tmp_path: Path) -> None:
    w = _weights(tmp_path / "run", learner="plain", update_order="sequential", alpha_loss="log_alpha")
    assert all(torch.isfinite(v.float()).all() for v in w.values())


def test_unknown_learner_is_refused() -> None:
    from stlc.errors import UsageError

    with pytest.raises(UsageError, match="learner must be one of fast, plain; got 'slow'"):
        CFG.replace(learner="slow")
