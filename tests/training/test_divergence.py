"""A run that diverges without a NaN says so once and keeps its last sound checkpoint (BAD-INPUTS 25)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from stlc.training import checkpoint
from stlc.training.divergence import DivergenceMonitor, SeedStats, eval_note
from stlc.training.loop import train
from stlc.training.run_dir import read_config, read_progress
from tests.paper_config import paper_config

from test_loop_fakes import BandEnv, FakeAgent

REPO = Path(__file__).resolve().parents[2]


def monitor(r_max: float = 1.0) -> DivergenceMonitor:
    return DivergenceMonitor(gamma=0.99, alpha_init=1.0, r_max=r_max)


def fired_at(m: DivergenceMonitor, stream: list[SeedStats]) -> list[int]:
    """The evaluations (10k apart) at which ``m`` reports divergence."""
    return [k for k, s in enumerate(stream) if m.check(10_000 * (k + 1), [s], [0]) is not None]


def test_a_normal_run_does_not_fire() -> None:
    stream = [SeedStats(c, a, q, 1.0) for c, a, q in
              [(13.0, 0.5, -40.0), (80.0, 0.1, -60.0), (300.0, 0.02, -90.0), (20.0, 0.01, -20.0)]]
    assert fired_at(monitor(), stream) == []


def test_a_critic_loss_grown_by_orders_of_magnitude_fires_once() -> None:
    losses = [13.0, 200.0, 5e15, 4e20, 4e20]
    m = monitor()
    assert fired_at(m, [SeedStats(c, 0.5) for c in losses]) == [2]
    assert m.fired


def test_a_critic_loss_inside_the_squared_return_bound_does_not_fire() -> None:
    """A tiny first loss (rewards not seen yet) grown a thousandfold is still learning."""
    assert fired_at(monitor(), [SeedStats(c, 0.5) for c in (1e-4, 1.0, 50.0)]) == []


def test_a_growing_alpha_fires_once() -> None:
    stream = [SeedStats(13.0, a) for a in (1.0, 30.0, 2.4e6, 3e6)]
    m = monitor()
    assert fired_at(m, stream) == [2]
    found = DivergenceMonitor(0.99, 1.0).check(5, [SeedStats(13.0, 2.4e6)], [7])
    assert found is not None and found.reasons == ["alpha"] and found.seed == 7


def test_q_beyond_what_the_reward_allows_fires() -> None:
    m = monitor(r_max=1.0)   # |Q| ≤ 100 with γ = 0.99; fires beyond 10×
    stream = [SeedStats(13.0, 0.2, q, 0.5) for q in (-80.0, -900.0, -3e4, -3e5)]
    assert fired_at(m, stream) == [2]


def test_the_entropy_bonus_widens_the_q_bound() -> None:
    assert monitor().q_bound(SeedStats(1.0, 1.0, 0.0, 4.0)) == pytest.approx(500.0)
    assert monitor(r_max=0.0).q_bound(SeedStats(1.0, 0.1)) == 1.0  # nothing seen yet: at least 1


def test_rewards_seen_widen_the_bound() -> None:
    m = monitor(r_max=0.0)
    m.see_rewards(np.array([0.5, -2.0], dtype=np.float32))
    m.see_rewards(np.array([1.0]))
    assert m.r_max == 2.0


def test_the_committed_runs_do_not_fire() -> None:
    runs = sorted({p.parent for p in REPO.glob("examples/*/results/**/progress.csv")})
    assert len(runs) > 100
    for run in runs:
        cfg = read_config(run)
        rows = read_progress(run / "progress.csv")
        seeds = sorted({r["seed"] for r in rows})
        m = DivergenceMonitor(cfg.gamma, cfg.alpha_init, r_max=1.0)  # R_z ∈ [−1, 1], unshaped
        for step in sorted({r["step"] for r in rows}):
            at = {r["seed"]: r for r in rows if r["step"] == step}
            stats = [SeedStats(float(at[s]["critic_loss"]), float(at[s]["alpha"]))
                     for s in seeds if s in at]
            assert m.check(step, stats, seeds) is None, f"{run} fires at step {step}"


class BlowingUpAgent(FakeAgent):
    """Sound until update ``BLOW_AT``, then a critic loss and α growing tenfold per update."""

    BLOW_AT = 150

    def update(self, batch: Any) -> dict[str, torch.Tensor]:
        out = super().update(batch)
        n = int(self.n_updates)
        grow = torch.full_like(out["critic_loss"], 10.0 ** min(max(n - self.BLOW_AT, 0), 30))
        return {**out, "critic_loss": 0.5 * grow, "q": -10.0 * grow.sqrt(),
                "entropy": torch.ones_like(grow)}


CFG = paper_config(steps=400, hidden=32, buffer_size=500, batch_size=8, learning_starts=20,
                   eval_every=100, eval_episodes=2, checkpoint_every=100, keep_checkpoints=1, threads=1)


def test_a_diverging_run_warns_once_records_it_and_keeps_the_sound_checkpoint(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    result = train(BandEnv, None, CFG, out, make_agent=BlowingUpAgent, progress="none")
    assert result.status == "done"
    err = capsys.readouterr().err
    assert err.count("training is diverging") == 1
    assert "at step 200, seed 0 (critic loss, Q)" in err and "ckpt_100" in err
    assert f"stlc eval {out} --checkpoint 100" in err and "obs_scale" in err and "\n  usual causes" in err
    record = json.loads((out / "run.json").read_text())["diverging"]
    assert record["step"] == 200 and record["sound_checkpoint"] == "ckpt_100"
    assert [checkpoint.step_of(p) for p in checkpoint.list_steps(out)] == [100, 400]
    assert eval_note(json.loads((out / "run.json").read_text()), 400) is not None

    train(BandEnv, None, CFG.replace(steps=600), out, make_agent=BlowingUpAgent, progress="none",
          resume=True)
    assert "training is diverging" not in capsys.readouterr().err   # said once, across a resume
    assert json.loads((out / "run.json").read_text())["diverging"] == record
    assert [checkpoint.step_of(p) for p in checkpoint.list_steps(out)] == [100, 600]


def test_prune_leaves_the_checkpoint_it_is_told_to_keep(tmp_path: Path) -> None:
    for step in (10, 20, 30):
        checkpoint.save(tmp_path, f"ckpt_{step}", meta={"step": step}, weights={}, rng={}, buffer=None)
    checkpoint.prune(tmp_path, 1, keep_also="ckpt_10")
    assert [checkpoint.step_of(p) for p in checkpoint.list_steps(tmp_path)] == [10, 30]


def test_eval_note_only_for_checkpoints_from_the_divergence_on() -> None:
    info = {"diverging": {"step": 200, "reasons": ["alpha"], "sound_checkpoint": "ckpt_100"}}
    assert eval_note(info, 100) is None and eval_note({}, 400) is None
    assert "step 200 (alpha); ckpt_100 is from before it" in (eval_note(info, 400) or "")


def test_q_keeps_the_entropy_bonus_of_an_early_alpha() -> None:
    """Rewards all ≈ 0 (an F spec never met): Q holds α_init's bonus for a while after α falls."""
    m = monitor(r_max=0.0)
    stream = [SeedStats(1.0, 1.0, 20.0, 0.7), SeedStats(1.0, 0.01, 65.0, 0.7),
              SeedStats(1.0, 0.01, 40.0, 0.7)]
    assert fired_at(m, stream) == []
