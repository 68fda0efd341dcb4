"""``reward_shaping`` reaches the training envs only: evaluation and reported returns stay R_z."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.errors import UsageError
from stlc.training import checkpoint
from stlc.training.envs import EnvFactory, batch_factory, for_evaluation
from stlc.training.loop import train
from stlc.training.session import Session
from tests.paper_config import paper_config
from tests.short_spec import SHORT_ROBOT_SPEC

from test_loop_fakes import BandEnv

SPEC = SHORT_ROBOT_SPEC
SHAPED = paper_config(reward_shaping="robustness", shaping_scale=2.0, shaping_rho_scale=5.0, d_sc=1, d_ca=1,
                     d_sc_max=2, d_ca_max=2)


def test_the_robot_trains_shaped_and_evaluates_unshaped(tmp_path: Path) -> None:
    s = Session(EnvFactory(), stlc.loads(SPEC), SHAPED, tmp_path, [0, 1], {}, None, None)
    shaped, plain = s.make_batch(2), s.make_eval_batch(2)
    assert shaped.vec.shaping.scale == 2.0 and shaped.vec.shaping.gamma == SHAPED.gamma
    assert plain.vec.shaping is None and shaped.vec.shaping.potential == "window"
    for batch in (shaped, plain):
        batch.reset([5, 6])
    a = np.zeros((2, 2))
    r1, r2 = shaped.step(a), plain.step(a)
    assert r1.spec_reward is not None and r2.spec_reward is None
    np.testing.assert_array_equal(r1.spec_reward, r2.reward)
    assert not np.array_equal(r1.reward, r2.reward)


def test_the_serial_path_shapes_too() -> None:
    spec = stlc.loads("signal c, s, w\nspec F[0,5] G[0,2] c >= 0.9\n")
    batch = batch_factory(EnvFactory("Pendulum-v1", obs_scale=None), spec, SHAPED)(2)
    assert all(env.shaping is not None for env in batch.envs)
    batch.reset([0, 1])
    res = batch.step(np.zeros((2, 1)))
    assert res.spec_reward is not None and res.spec_reward.shape == (2,)
    assert for_evaluation(SHAPED).reward_shaping == "none" and for_evaluation(paper_config()) == paper_config()


def test_shaping_without_a_spec_is_refused(tmp_path: Path) -> None:
    cfg = paper_config(steps=10, hidden=8, batch_size=4, threads=1, reward_shaping="robustness")
    with pytest.raises(UsageError, match="reward_shaping = 'robustness' needs a plant and a spec"):
        train(BandEnv, None, cfg, tmp_path / "run", progress="none")  # type: ignore[arg-type]


def test_reported_training_returns_are_the_spec_s(tmp_path: Path) -> None:
    """No episode of this tiny run satisfies φ, so each unshaped return is −Σ_{k<T} γ^k exactly."""
    cfg = SHAPED.replace(steps=48, hidden=8, buffer_size=100, batch_size=8, eval_every=24, eval_episodes=2,
                         checkpoint_every=24, threads=1)
    train(EnvFactory(), stlc.loads(SPEC), cfg, tmp_path / "run", seeds=[0, 1], progress="none")
    ck = checkpoint.load(checkpoint.list_steps(tmp_path / "run")[-1])
    returns = ck.meta["loop"]["recent_returns"]
    T, g = 12, cfg.gamma
    assert len(returns) == 8 and returns == pytest.approx([-(1 - g**T) / (1 - g)] * 8)


def test_unmet_shaping_binds_the_state_potential(tmp_path: Path) -> None:
    cfg = SHAPED.replace(reward_shaping="unmet", shaping_and="sum")
    s = Session(EnvFactory(), stlc.loads(SPEC), cfg, tmp_path, [0, 1], {}, None, None)
    shaped, plain = s.make_batch(2), s.make_eval_batch(2)
    assert shaped.vec.shaping.potential == "unmet" and plain.vec.shaping is None
    assert shaped.vec.shaping.conjunction == "sum"
    assert type(shaped.vec._potential).__name__ == "UnmetPotential"


def test_shaping_discount_none_adds_the_cost_of_what_the_window_lacks(tmp_path: Path) -> None:
    """``shaping_discount = "none"``: r + Φ(z′) − Φ(z), i.e. the γ-form plus (1 − γ)·Φ(z′), step by step."""
    rewards, potentials = {}, {}
    for form in ("gamma", "none"):
        cfg = SHAPED.replace(reward_shaping="unmet", shaping_and="sum", shaping_discount=form)
        s = Session(EnvFactory(), stlc.loads(SPEC), cfg, tmp_path / form, [0, 1], {}, None, None)
        batch = s.make_batch(2)
        assert batch.vec.shaping.gamma == (cfg.gamma if form == "gamma" else 1.0)
        batch.reset([5, 6])
        steps = []
        for k in range(6):
            steps.append((batch.step(np.full((2, 2), 0.3 * (-1) ** k)).reward.copy(),
                          batch.vec._potential.phi.copy()))
        rewards[form], potentials[form] = zip(*steps)
    np.testing.assert_array_equal(np.array(potentials["gamma"]), np.array(potentials["none"]))
    assert np.any(np.array(potentials["none"]) < 0)            # the cost is not vacuous here
    cost = (1 - SHAPED.gamma) * np.array(potentials["none"])
    np.testing.assert_allclose(np.array(rewards["none"]), np.array(rewards["gamma"]) + cost, rtol=0, atol=1e-12)
