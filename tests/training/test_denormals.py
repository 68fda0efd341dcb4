"""flush_denormal: a run flushes subnormals while it trains, records it, and gives the caller's
thread its own mode back."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from stlc.training.denormals import denormals_flushed, flushing
from stlc.training.loop import train
from tests.paper_config import paper_config

from test_loop_fakes import BandEnv


def test_the_block_flushes_and_restores() -> None:
    tiny = np.float32(np.finfo(np.float32).tiny)
    assert not flushing()
    with denormals_flushed(True) as on:
        assert on and flushing()
        assert tiny / np.float32(4) * np.float32(4) == 0          # a subnormal intermediate is lost
        with denormals_flushed(False) as inner:
            assert not inner and not flushing()
        assert flushing()
    assert not flushing()
    assert tiny / np.float32(4) * np.float32(4) == tiny            # gradual underflow keeps it


@pytest.mark.parametrize("flush", [True, False])
def test_a_run_flushes_while_it_trains_and_records_it(tmp_path: Path, flush: bool) -> None:
    seen: list[bool] = []

    def stop_when() -> bool:            # polled inside the training loop
        seen.append(flushing())
        return False

    cfg = paper_config(steps=2000, hidden=8, batch_size=8, buffer_size=100, learning_starts=10, eval_every=1000,
                      eval_episodes=2, checkpoint_every=1000, threads=1, flush_denormal=flush)
    train(BandEnv, None, cfg, tmp_path / "run", progress="none", stop_when=stop_when)  # type: ignore[arg-type]
    assert seen and all(s == flush for s in seen)
    assert json.loads((tmp_path / "run" / "run.json").read_text())["flush_denormal"] is flush
    assert not flushing()
