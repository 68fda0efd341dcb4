"""The spec's horizon: a termination (stlc) or a time limit (the paper), and the time left in ẑ.

Pardo et al. (ICML 2018, "Time limits in reinforcement learning"): where the time limit is part
of the task — the spec is decided at T — the end is a termination and the agent needs the time
left to be Markov.  Both wrappers (one env, and N in lock-step) must say the same.
"""
from __future__ import annotations

import numpy as np
import pytest

from stlc.env.robot import TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv
from tests.env.plants import Integrator

SPEC = "signal x\nspec F[0,0] (F[0,5] x >= 3 and G[0,5] x <= 10)"
ROBOT = "signal x, y, theta\nspec G[0,6] (F[0,3] x >= 1 and F[0,3] y >= 1)"


def episode(env, steps=None):
    obs, _ = env.reset(seed=0)
    out = [(obs, 0.0, False, False)]
    while True:
        obs, r, term, trunc, info = env.step(np.ones(env.action_space.shape))
        out.append((obs, r, term, trunc))
        if term or trunc:
            return out, info


@pytest.mark.parametrize("end", ["truncate", "terminal"])
def test_the_last_step_is_a_termination_only_when_asked(end):
    env = TauDMDP(Integrator(bound=1.0), SPEC, 1, 1, 1, 1, horizon_end=end)
    steps, info = episode(env)
    assert len(steps) == 6                                  # T = 5 decisions, then the end
    assert [s[2] for s in steps[1:]] == [False] * 4 + [end == "terminal"]
    assert [s[3] for s in steps[1:]] == [False] * 4 + [end == "truncate"]
    assert info["is_success"] and np.isfinite(info["robustness"])


def test_time_left_is_the_last_entry_and_counts_down():
    env = TauDMDP(Integrator(bound=1.0), SPEC, 1, 1, 1, 1, time_left=True)
    plain = TauDMDP(Integrator(bound=1.0), SPEC, 1, 1, 1, 1)
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + 1
    assert (env.observation_space.low[-1], env.observation_space.high[-1]) == (0.0, 1.0)
    steps, _ = episode(env)
    np.testing.assert_allclose([s[0][-1] for s in steps], [1.0, 0.8, 0.6, 0.4, 0.2, 0.0], atol=1e-7)
    base, _ = episode(plain)
    for (a, *_), (b, *_) in zip(steps, base):
        np.testing.assert_array_equal(a[:-1], b)            # the rest of ẑ is the paper's


def test_the_vector_env_ends_and_counts_as_the_single_one():
    kwargs = dict(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=2, horizon_end="terminal", time_left=True,
                  privileged=True)
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(2), ROBOT, autoreset_mode="Disabled", **kwargs)
    obs, info = vec.reset(seed=3)
    assert np.all(obs[:, -1] == 1.0) and np.all(info["privileged"][:, -3] == 1.0)
    for k in range(1, 10):             # T = 6 + 3
        obs, _, term, trunc, info = vec.step(np.zeros((2, 2)))
        assert np.all(term == (k == 9)) and not trunc.any()
        np.testing.assert_allclose(obs[:, -1], (9 - k) / 9, atol=1e-7)
        np.testing.assert_allclose(info["privileged"][:, -3], (9 - k) / 9, atol=1e-7)   # before d_sc, d_ca


def test_a_bad_horizon_end_is_named():
    with pytest.raises(ValueError, match="horizon_end must be one of truncate, terminal"):
        TauDMDP(Integrator(bound=1.0), SPEC, 1, 1, 1, 1, horizon_end="stop")


def test_shaping_counts_the_end_as_absorbing():
    """Φ(z_T) = 0 at a terminal horizon: the shaped returns telescope to −Φ(z_0) (policy invariance),
    plus the first window's credit of 1 for its F met (x reaches 3 at k = 3; stlc.env.first_window)."""
    from stlc.env.shaping import RobustnessShaping

    shaping = RobustnessShaping(1.0, 1.0, 1.0, "unmet", "sum")
    env = TauDMDP(Integrator(bound=1.0), SPEC, 1, 1, 1, 1, horizon_end="terminal", shaping=shaping)
    env.reset(seed=0)
    phi0 = env._potential.phi.copy()
    total = spec_total = 0.0
    while True:
        _, r, term, trunc, info = env.step(np.ones(1))
        total, spec_total = total + r, spec_total + info["spec_reward"]
        if term or trunc:
            break
    assert env._potential.first is not None
    assert total == pytest.approx(spec_total - phi0[0] + 1.0)


def test_auto_ends_within_the_discount_horizon_as_a_termination():
    from stlc.config import TrainConfig, preset

    cfg = TrainConfig()
    assert cfg.horizon_end == "auto"
    assert [cfg.horizon_end_for(t) for t in (15, 100, 101, 999)] == ["terminal", "terminal", "truncate", "truncate"]
    assert TrainConfig(gamma=0.9).horizon_end_for(11) == "truncate"
    assert TrainConfig(horizon_end="terminal").horizon_end_for(999) == "terminal"
    assert preset("paper").horizon_end_for(15) == preset("authors").horizon_end_for(15) == "truncate"


@pytest.mark.parametrize("text,decides", [
    (SPEC, True),                                                        # F[0,0]: τ = 6, T = 5
    ("signal x\nspec F[0,0] (F[20,40] x >= 1 and F[45,65] x <= 0)", True),  # a timed sequence
    (ROBOT, False),                                                      # τ = 4, T = 9: Te = 6 ≥ τ − 1
    ("signal x\nspec G[0,2] F[0,9] x >= 1", True),                       # Te = 2 < τ − 1 = 9
    ("signal x\nspec G[0,900] F[0,99] x >= 1", False),                   # the paper's shape
])
def test_time_left_auto_is_on_where_one_window_decides_the_episode(text, decides):
    """Where Te = T − τ + 1 < τ − 1, most steps are in the first window, whose deadlines are
    absolute steps the flags cannot tell apart; ``auto`` gives the agent the time there only."""
    import stlc
    from stlc.config import TrainConfig, from_mapping
    from stlc.env.first_window import decides_the_episode

    spec = stlc.loads(text)
    assert decides_the_episode(spec.tau, spec.horizon) == decides
    assert TrainConfig().time_left == "auto" and TrainConfig().time_left_for(spec) == decides
    for given in (True, False):
        assert from_mapping({"time_left": given}).time_left_for(spec) is given
    assert from_mapping({"preset": "paper"}).time_left_for(spec) is False      # presets keep the paper's


def test_time_left_auto_reaches_the_env():
    """The state the run's env gives holds the time where ``auto`` resolves on."""
    import stlc
    from stlc.config import TrainConfig
    from stlc.training.envs import wrap

    spec = stlc.loads(SPEC)
    delays = dict(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)
    with_time = wrap(Integrator(bound=1.0), spec, TrainConfig().replace(**delays), None)
    without = wrap(Integrator(bound=1.0), spec, TrainConfig().replace(**delays, time_left=False), None)
    assert with_time.observation_space.shape[0] == without.observation_space.shape[0] + 1
    obs, _ = with_time.reset(seed=0)
    assert obs[-1] == pytest.approx(1.0)                                         # (T − 0)/T


@pytest.mark.parametrize("value", ["yes", 1, "Auto", None])
def test_time_left_takes_true_false_or_auto(value):
    from stlc.config import from_mapping
    from stlc.errors import UsageError

    with pytest.raises(UsageError, match=r'time_left must be true, false or "auto"'):
        from_mapping({"time_left": value})
