"""Potential-based shaping in the τd-MDP: r + γΦ(z') − Φ(z) against a plain per-step computation.

The reference robustness is written out by hand for the small robot spec (max over the window
of each region's distance-to-boundary, then the min of the two), independent of stlc.compile.
"""
from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import stlc
from stlc.env.robot import TwoWheeledRobotBatch
from stlc.env.shaping import RobustnessShaping
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv
from tests.short_spec import SMALL_ROBOT_SPEC

from plants import Integrator

SMALL = SMALL_ROBOT_SPEC
TAU, T = 5, 24


def rho_region(x: np.ndarray, y_lo: float, y_hi: float) -> np.ndarray:
    return np.minimum.reduce([x[..., 0] - 3.75, 5 - x[..., 0], x[..., 1] - y_lo, y_hi - x[..., 1]])


def reference_potentials(traj: np.ndarray, scale: float, rho_scale: float) -> np.ndarray:
    """Φ_k for k = 0..K of one recorded trajectory (K+1, 3), window padded with x_0."""
    out = []
    for k in range(len(traj)):
        window = np.stack([traj[max(j, 0)] for j in range(k - TAU + 1, k + 1)])
        rho = min(rho_region(window, 3.75, 5).max(), rho_region(window, 1.25, 2.5).max())
        out.append(scale * np.clip(rho / rho_scale, -1, 1))
    return np.array(out)


def robot(shaping: RobustnessShaping | None) -> TauDMDP:
    return TauDMDP(gymnasium.make("stlc/TwoWheeledRobot-v0", disable_env_checker=True), stlc.loads(SMALL),
                   d_sc=1, d_ca=2, d_sc_max=2, d_ca_max=2, obs_scale=([2.5, 2.5, 0.0], 1.0), shaping=shaping)


def episode(env: TauDMDP, seed: int) -> tuple[list, list, list]:
    """Rewards, spec rewards (None when unshaped) and observations of one episode, fixed actions."""
    obs, _ = env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(env.action_space.low, env.action_space.high, (T, 2))
    rewards, spec, observations = [], [], [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        rewards.append(r)
        spec.append(info.get("spec_reward"))
        observations.append(obs)
        if term or trunc:
            break
    return rewards, spec, observations


@pytest.mark.parametrize("scale, rho_scale, gamma", [(1.0, 1.0, 0.99), (0.5, 5.0, 0.9)])
def test_shaped_rewards_are_potential_differences(scale: float, rho_scale: float, gamma: float) -> None:
    shaped, plain = robot(RobustnessShaping(gamma, scale, rho_scale)), robot(None)
    for seed in (0, 1, 2):
        r, spec, obs = episode(shaped, seed)
        r0, spec0, obs0 = episode(plain, seed)
        assert len(r) == T and all(s is None for s in spec0)
        np.testing.assert_array_equal(np.array(spec), np.array(r0))            # R_z itself, unchanged
        np.testing.assert_array_equal(np.array(obs), np.array(obs0))           # the same episode
        phi = reference_potentials(shaped.trajectory, scale, rho_scale)
        np.testing.assert_allclose(np.array(r) - np.array(spec), gamma * phi[1:] - phi[:-1],
                                   rtol=1e-10, atol=1e-12)
        if rho_scale > 1:       # ρ ≈ −1.3 … −3.75 m here: only a wider scale keeps Φ off its floor
            assert np.ptp(phi) > 0 and phi.min() > -scale


def test_the_discounted_shaping_telescopes() -> None:
    """Σ γ^k F_k = γ^T Φ(z_T) − Φ(z_0): the return changes by the end points only."""
    gamma = 0.95
    env = robot(RobustnessShaping(gamma, 2.0, 2.0))
    r, spec, _ = episode(env, 7)
    phi = reference_potentials(env.trajectory, 2.0, 2.0)
    F = np.array(r) - np.array(spec)
    assert np.sum(gamma ** np.arange(T) * F) == pytest.approx(gamma**T * phi[-1] - phi[0], abs=1e-10)


def test_a_termination_has_zero_potential_after_it() -> None:
    """The plant ends the episode (terminated): Φ(z') = 0, so F = −Φ(z) on the last step."""
    spec = stlc.loads("signal x\nspec G[0,12] F[0,2] x >= 5\n")
    env = TauDMDP(Integrator(end_after=4), spec, 0, 0, 0, 0, shaping=RobustnessShaping(0.9))
    env.reset(seed=0)
    xs, rewards = [0.0], []
    for _ in range(4):
        _, r, term, _, info = env.step(np.array([1.5]))
        xs.append(xs[-1] + 1.5)
        rewards.append((r, info["spec_reward"], term))
    phi = [np.clip(max(xs[max(j, 0)] for j in range(k - 2, k + 1)) - 5, -1, 1) for k in range(5)]
    *body, (r_last, spec_last, term) = rewards
    assert term
    for k, (r, s, _) in enumerate(body):
        assert r - s == pytest.approx(0.9 * phi[k + 1] - phi[k])
    assert r_last - spec_last == pytest.approx(-phi[3])


def test_vector_env_shapes_like_the_single_env() -> None:
    """Each lane of the lock-step env equals the reference on its own recorded trajectory."""
    shaping = RobustnessShaping(0.99, 1.0, 2.0)
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(4), stlc.loads(SMALL), 1, 2, 2, 2, shaping=shaping,
                           autoreset_mode="Disabled")
    bare = TauDMDPVectorEnv(TwoWheeledRobotBatch(4), stlc.loads(SMALL), 1, 2, 2, 2,
                            autoreset_mode="Disabled")
    vec.reset(seed=3)
    bare.reset(seed=3)
    actions = np.random.default_rng(0).uniform(-1, 1, (T, 4, 2))
    rewards, spec, bare_rewards = [], [], []
    for a in actions:
        _, r, _, trunc, info = vec.step(a)
        _, r0, _, _, info0 = bare.step(a)
        rewards.append(r)
        spec.append(info["spec_reward"])
        bare_rewards.append(r0)
        assert "spec_reward" not in info0
    assert trunc.all()
    np.testing.assert_array_equal(np.array(spec), np.array(bare_rewards))
    for i in range(4):
        phi = reference_potentials(vec.trajectory[i], 1.0, 2.0)
        np.testing.assert_allclose(np.array(rewards)[:, i] - np.array(spec)[:, i],
                                   0.99 * phi[1:] - phi[:-1], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("field, value", [("gamma", 1.5), ("scale", 0.0), ("rho_scale", float("inf"))])
def test_bad_shaping_arguments_are_refused(field: str, value: float) -> None:
    args = {"gamma": 0.99, "scale": 1.0, "rho_scale": 1.0, field: value}
    with pytest.raises(ValueError, match=f"shaping {field} must"):
        RobustnessShaping(**args)
