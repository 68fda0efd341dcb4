"""Definition 1 (extended state and its update), Algorithm 1 (ẑ) and Table I (dimensions)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from stlc.env.extended import ExtendedState, parse_obs_scale
from stlc.env.robot import TwoWheeledRobot
from stlc.env.taud_mdp import TauDMDP

from plants import Integrator


def integrator_env(spec, **kw):
    # spec G[0,12] F[0,2] x >= 5: τ = 3, M = 1; d_sc = 1, d_ca = 0, d = 2
    kw.setdefault("preprocess", False)
    return TauDMDP(Integrator(), spec, d_sc=1, d_ca=0, d_sc_max=1, d_ca_max=1, **kw)


def test_definition_1_updates_by_hand(integrator_spec):
    env = integrator_env(integrator_spec)
    z0, _ = env.reset(seed=0)
    # z = [x^τ[0], x^τ[1], x^τ[2], a^d[0], a^d[1]]; u_k = a_{k-1}, u_0 = 0; x_{k+1} = x_k + u_k
    np.testing.assert_array_equal(z0, [0, 0, 0, 0, 0])
    expected = [
        [0, 0, 0, 0, 1],     # a_0 = 1, u_0 = 0 → x_1 = 0
        [0, 0, 1, 1, 2],     # a_1 = 2, u_1 = a_0 → x_2 = 1
        [0, 1, 3, 2, 3],     # a_2 = 3, u_2 = a_1 → x_3 = 3
        [1, 3, 6, 3, 4],     # a_3 = 4, u_3 = a_2 → x_4 = 6
    ]
    for k, z in enumerate(expected):
        obs, *_ = env.step(np.array([k + 1.0]))
        np.testing.assert_array_equal(obs, z)


def test_preprocessed_state_by_hand(integrator_spec):
    env = integrator_env(integrator_spec, preprocess=True)
    z0, _ = env.reset(seed=0, options={"state": [5.0]})
    # ẑ = [x^τ[τ−1], f̂, a^d]; F[0,2] x >= 5 on [5, 5, 5]: newest l = 2 → f = 3/3, f̂ = 1/2
    np.testing.assert_array_equal(z0, [5, 0.5, 0, 0])
    obs, *_ = env.step(np.array([-1.0]))      # u_0 = 0: x_1 = 5, window [5, 5, 5]
    np.testing.assert_array_equal(obs, [5, 0.5, 0, -1])
    obs, *_ = env.step(np.array([0.0]))       # u_1 = −1: x_2 = 4, window [5, 5, 4]: l = 1 → f̂ = 2/3 − 1/2
    np.testing.assert_allclose(obs, [4, 2 / 3 - 0.5, -1, 0], rtol=0, atol=1e-7)


def test_tau_mdp_drops_past_actions(integrator_spec):
    env = integrator_env(integrator_spec, past_actions=False)
    env.reset(seed=0)
    for k in range(3):
        obs, *_ = env.step(np.array([k + 1.0]))
    np.testing.assert_array_equal(obs, [0, 1, 3])


@pytest.mark.parametrize("preprocess,past_actions,dim", [
    (False, True, 320), (True, True, 25), (False, False, 300), (True, False, 5)])
def test_table_1_dimensions_for_the_papers_spec(robot_spec, preprocess, past_actions, dim):
    env = TauDMDP(TwoWheeledRobot(), robot_spec, d_sc=5, d_ca=5, d_sc_max=5, d_ca_max=5,
                  preprocess=preprocess, past_actions=past_actions)
    assert env.observation_space.shape == (dim,)
    if past_actions:
        assert dim == robot_spec.checked.state_dims(n_u=2, d=10)[1 if preprocess else 0]
    obs, _ = env.reset(seed=0)
    assert obs.shape == (dim,) and obs in env.observation_space


def test_observation_bounds(robot_spec):
    env = TauDMDP(TwoWheeledRobot(), robot_spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)
    space = env.observation_space
    assert space.dtype == np.float32
    assert np.all(space.low[:3] == -np.inf) and np.all(space.high[:3] == np.inf)
    np.testing.assert_array_equal(space.low[3:5], [-0.5, -0.5])
    np.testing.assert_array_equal(space.high[3:5], [0.5, 0.5])
    np.testing.assert_array_equal(space.low[5:], [-1, -1, -1, -1])
    np.testing.assert_array_equal(space.high[5:], [1, 1, 1, 1])


def test_actions_are_clipped_into_the_action_bounds(integrator_spec):
    env = integrator_env(integrator_spec)
    env.reset(seed=0)
    obs, *_ = env.step(np.array([1e6]))
    assert obs[-1] == 100.0 and obs in env.observation_space


def test_obs_scale_normalises_observed_states_only(robot_spec):
    env = TauDMDP(TwoWheeledRobot(), robot_spec, d_sc=0, d_ca=0, d_sc_max=0, d_ca_max=0,
                  obs_scale=([2.5, 2.5, 0.0], 1.0))
    raw = TauDMDP(TwoWheeledRobot(), robot_spec, d_sc=0, d_ca=0, d_sc_max=0, d_ca_max=0)
    z, _ = env.reset(seed=4)
    r, _ = raw.reset(seed=4)
    np.testing.assert_allclose(z[:3], r[:3] - [2.5, 2.5, 0.0], atol=1e-6)
    np.testing.assert_array_equal(z[3:], r[3:])            # flags come from the raw state
    z2, rew, *_ = env.step(np.ones(2))
    r2, rew_raw, *_ = raw.step(np.ones(2))
    np.testing.assert_allclose(z2[:3], r2[:3] - [2.5, 2.5, 0.0], atol=1e-6)
    assert rew == rew_raw


def test_obs_scale_divides():
    shift, inv = parse_obs_scale((1.0, [2.0, 4.0]), 2)
    np.testing.assert_array_equal((np.array([3.0, 5.0]) - shift) * inv, [1.0, 1.0])


def naive_z(xs: list[np.ndarray], acts: list[np.ndarray], tau: int, d: int, x0, idle) -> np.ndarray:
    """Definition 1 by list slicing: last τ states (x_0 before time 0), last d actions (idle before)."""
    states = [x0] * tau + xs
    actions = [idle] * d + acts
    parts = states[-tau:] + (actions[-d:] if d else [])
    return np.concatenate([np.ravel(p) for p in parts])


@settings(max_examples=40, deadline=None)
@given(tau=st.integers(1, 5), d=st.integers(0, 4), steps=st.integers(0, 17), seed=st.integers(0, 2**16))
def test_ring_buffers_match_definition_1_after_wraparound(tau, d, steps, seed):
    rng = np.random.default_rng(seed)
    n, n_x, n_u = 2, 3, 2
    ext = ExtendedState(n, n_x, n_u, tau, d, 0, preprocess=False, past_actions=True,
                        shift=np.zeros(n_x), inv_scale=np.ones(n_x))
    x0, idle = rng.normal(size=(n, n_x)), np.array([0.5, -0.5])
    ext.reset(x0, None, idle)
    xs, acts = [], []
    for _ in range(steps):
        x, a = rng.normal(size=(n, n_x)), rng.normal(size=(n, n_u))
        ext.push(x, a, None)
        xs.append(x)
        acts.append(a)
    out = ext.write(np.empty((n, ext.dim)))
    for i in range(n):
        expect = naive_z([x[i] for x in xs], [a[i] for a in acts], tau, d, x0[i], idle)
        np.testing.assert_array_equal(out[i], expect)
