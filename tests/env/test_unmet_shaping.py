"""The ``unmet`` shaping potential against a plain transcription of its definition.

Φ_k = scale · C(v_1, …, v_M), v_i = 0 where φ_i holds on the window x^τ ending at x_k, else
clip(ρ(x_k, ϕ_i)/rho_scale, −1, 0); C combines as φ does (∧ → min, ∨ → max).  The references
below write out, for two small specs, "φ_i holds on the window" from the window itself (any / all
of the window positions [ts, te]) and ρ of each state formula by hand, independent of
stlc.compile's flag tracker.  The plant is an integrator, x' = x + u, so random inputs walk the
state in and out of the regions and both branches of every v_i are taken.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import stlc
from stlc.env.shaping import RobustnessShaping
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv
from tests.short_spec import robot_spec

from plants import Integrator, window

REGIONS = robot_spec(30, 4)
MIXED = """\
signal x
spec G[0,30] ((G[0,2] x <= 3 or F[1,3] x >= 5) and F[0,3] x >= 1)
"""
START = np.array([4.4, 3.1, 0.0])        # between the two regions


def rho_region(x: np.ndarray, y_lo: float, y_hi: float, margin: float = 0.0) -> np.ndarray:
    """ρ of 3.75 <= x <= 5 and y_lo <= y <= y_hi, tightened by ``margin`` (every bound moved in)."""
    return np.minimum.reduce([x[..., 0] - 3.75, 5 - x[..., 0], x[..., 1] - y_lo, y_hi - x[..., 1]]) - margin


def v(held: bool, rho: float, rho_scale: float) -> float:
    return 0.0 if held else float(np.clip(rho / rho_scale, -1, 0))


def both(a: float, b: float, conj: str) -> float:
    """∧ of the potential: the smaller of the two, or their sum."""
    return min(a, b) if conj == "min" else a + b


def regions_potential(states: np.ndarray, k: int, scale: float, rho_scale: float, conj: str = "min",
                      margin: float = 0.0) -> float:
    w, x = window(states, k, 5), states[k]

    def visit(y_lo: float, y_hi: float, m: float) -> float:             # F[0,4] region, tightened by m
        return v(bool((rho_region(w, y_lo, y_hi, m) >= 0).any()), float(rho_region(x, y_lo, y_hi, m)), rho_scale)

    value = both(visit(3.75, 5, 0.0), visit(1.25, 2.5, 0.0), conj)
    if margin:  # the bonus: the agent's spec is φ ∧ φ', φ' the regions shrunk by the margin
        value = both(value, both(visit(3.75, 5, margin), visit(1.25, 2.5, margin), conj), conj)
    return scale * value


def mixed_potential(states: np.ndarray, k: int, scale: float, rho_scale: float, conj: str = "min") -> float:
    w, x = window(states, k, 4)[:, 0], float(states[k][0])       # τ = hrz(φ) + 1 = 4
    v_g = v(bool((w[0:3] <= 3).all()), 3 - x, rho_scale)          # G[0,2] x <= 3
    v_f = v(bool((w[1:4] >= 5).any()), x - 5, rho_scale)          # F[1,3] x >= 5
    v_1 = v(bool((w[0:4] >= 1).any()), x - 1, rho_scale)          # F[0,3] x >= 1
    return scale * both(max(v_g, v_f), v_1, conj)


def run(env: TauDMDP, policy, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shaped rewards and R_z of one episode from ``start``; ``policy(k, x_k)`` sees the plant."""
    env.reset(seed=0, options={"state": start})
    shaped, spec = [], []
    for k in range(env.engine.T):
        _, r, term, trunc, info = env.step(policy(k, env.engine.trajectory[0, k]))
        shaped.append(r)
        spec.append(info["spec_reward"])
        assert not term
    assert trunc
    return np.array(shaped), np.array(spec)


def shuttle(seed: int):
    """Toward region 1 and region 2 in turn (4 steps each), with noise: the windows hold
    one region, both or none."""
    noise = np.random.default_rng(seed).uniform(-0.4, 0.4, (200, 3))
    centres = np.array([[4.375, 4.375, 0.0], [4.375, 1.875, 0.0]])
    return lambda k, x: np.clip(0.6 * (centres[(k // 4) % 2] - x) + noise[k], -1, 1)


def wander(seed: int):
    """A noisy walk kept around x = 2.5, across 1, 3 and 5."""
    noise = np.random.default_rng(seed).uniform(-2.5, 2.5, (200, 1))
    return lambda k, x: np.clip(0.5 * (2.5 - x) + noise[k], -3, 3)


shaping_args = st.tuples(st.floats(0.1, 4.0), st.floats(0.1, 4.0), st.floats(0.5, 1.0))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), args=shaping_args, conj=st.sampled_from(["min", "sum"]))
def test_regions_potential_is_the_distance_to_the_region_the_window_lacks(seed: int, args, conj: str) -> None:
    scale, rho_scale, gamma = args
    env = TauDMDP(Integrator(n=3, bound=1.0), stlc.loads(REGIONS), 1, 1, 2, 2,
                  shaping=RobustnessShaping(gamma, scale, rho_scale, "unmet", conj))
    shaped, spec = run(env, shuttle(seed), START)
    states = env.trajectory
    phi = np.array([regions_potential(states, k, scale, rho_scale, conj) for k in range(len(states))])
    np.testing.assert_allclose(shaped - spec, gamma * phi[1:] - phi[:-1], rtol=1e-10, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), args=shaping_args, conj=st.sampled_from(["min", "sum"]),
       margin=st.floats(0.05, 0.4))
def test_with_the_bonus_the_tightened_regions_pull_too(seed: int, args, conj: str, margin: float) -> None:
    """``spec_margin_mode = "bonus"``: Φ reads the agent's flags, those of φ ∧ φ', so a region
    held by the window still pulls until the state is ``margin`` inside it."""
    scale, rho_scale, gamma = args
    env = TauDMDP(Integrator(n=3, bound=1.0), stlc.loads(REGIONS), 1, 1, 2, 2,
                  shaping=RobustnessShaping(gamma, scale, rho_scale, "unmet", conj),
                  spec_margin=margin, spec_margin_mode="bonus")
    shaped, spec = run(env, shuttle(seed), START)
    states = env.trajectory
    phi = np.array([regions_potential(states, k, scale, rho_scale, conj, margin) for k in range(len(states))])
    np.testing.assert_allclose(shaped - spec, gamma * phi[1:] - phi[:-1], rtol=1e-10, atol=1e-12)
    plain = np.array([regions_potential(states, k, scale, rho_scale, conj) for k in range(len(states))])
    assert (phi <= plain + 1e-12).all()                                  # φ' only adds pulls


def test_with_the_bonus_a_held_region_pulls_until_the_margin() -> None:
    """Both regions in the window, the state 0.05 m inside region 1: Φ = 0 on φ alone; with the
    bonus (m = 0.2) region 1' still lacks 0.15 m, so Φ = −0.15/ρ_scale until the state is 0.2 in."""
    for conj in ("min", "sum"):
        values = []
        for margin, mode in ((0.0, "replace"), (0.2, "bonus")):
            env = TauDMDP(Integrator(n=3, bound=3.0), stlc.loads(REGIONS), 0, 0, 0, 0,
                          shaping=RobustnessShaping(0.99, 1.0, 2.0, "unmet", conj),
                          spec_margin=margin, spec_margin_mode=mode)
            env.reset(seed=0, options={"state": np.array([4.4, 1.875, 0.0])})   # region 2's centre
            env.step(np.array([0.0, 1.875 + 0.05, 0.0]))                          # y = 3.8: 0.05 m in
            values.append(float(env._potential.potential()[0]))
            env.step(np.array([0.0, 0.5, 0.0]))                                   # y = 4.3: 0.55 m in
            values.append(float(env._potential.potential()[0]))
        assert values == pytest.approx([0.0, 0.0, -0.15 / 2.0, 0.0]), conj


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), args=shaping_args, conj=st.sampled_from(["min", "sum"]))
def test_mixed_potential_combines_like_phi(seed: int, args, conj: str) -> None:
    scale, rho_scale, gamma = args
    env = TauDMDP(Integrator(bound=3.0), stlc.loads(MIXED), 0, 1, 1, 1,
                  shaping=RobustnessShaping(gamma, scale, rho_scale, "unmet", conj))
    shaped, spec = run(env, wander(seed), np.array([2.0]))
    states = env.trajectory
    phi = np.array([mixed_potential(states, k, scale, rho_scale, conj) for k in range(len(states))])
    np.testing.assert_allclose(shaped - spec, gamma * phi[1:] - phi[:-1], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_both_branches_are_taken(seed: int) -> None:
    """The walks above hold the window at some steps and lack a sub-formula at others."""
    for spec, policy, start, reference in ((REGIONS, shuttle(seed), START, regions_potential),
                                           (MIXED, wander(seed), np.array([2.0]), mixed_potential)):
        n = len(start)
        env = TauDMDP(Integrator(n=n, bound=3.0), stlc.loads(spec), 0, 1, 1, 1,
                      shaping=RobustnessShaping(0.99, 1.0, 1.0, "unmet"))
        run(env, policy, start)
        phi = [reference(env.trajectory, k, 1.0, 1.0) for k in range(env.engine.T + 1)]
        assert max(phi) == 0.0 and any(-1 < p < 0 for p in phi), phi


def test_a_held_window_stops_pulling() -> None:
    """Once both regions are in the window, Φ = 0 until one of them leaves it."""
    env = TauDMDP(Integrator(n=3, bound=3.0), stlc.loads(REGIONS), 0, 0, 0, 0,
                  shaping=RobustnessShaping(0.99, 1.0, 1.0, "unmet"))
    env.reset(seed=0, options={"state": np.array([4.4, 2.0, 0.0])})        # in region 2
    pot = env._potential
    assert pot.potential()[0] == -1.0                                       # region 1 is 1.75 m off
    env.step(np.array([0.0, 2.0, 0.0]))                                      # y = 4.0: region 1
    assert pot.potential()[0] == 0.0
    for _ in range(4):                                                       # region 2 leaves x^τ
        env.step(np.zeros(3))
    assert pot.potential()[0] == pytest.approx(max(-1.0, 2.5 - 4.0))


def test_vector_env_lanes_equal_the_reference() -> None:
    from stlc.env.robot import TwoWheeledRobotBatch

    shaping = RobustnessShaping(0.99, 2.0, 3.0, "unmet")
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(3), stlc.loads(REGIONS), 1, 2, 2, 2, shaping=shaping,
                           autoreset_mode="Disabled")
    vec.reset(seed=4)
    rewards, spec = [], []
    for a in np.random.default_rng(0).uniform(-1, 1, (vec.engine.T, 3, 2)):
        _, r, _, _, info = vec.step(a)
        rewards.append(r)
        spec.append(info["spec_reward"])
    F = np.array(rewards) - np.array(spec)
    for i in range(3):
        states = vec.trajectory[i]
        phi = np.array([regions_potential(states, k, 2.0, 3.0) for k in range(len(states))])
        assert np.ptp(phi) > 0
        np.testing.assert_allclose(F[:, i], 0.99 * phi[1:] - phi[:-1], rtol=1e-10, atol=1e-12)


def test_an_unknown_potential_is_refused() -> None:
    with pytest.raises(ValueError, match="shaping potential must be one of window, unmet"):
        RobustnessShaping(0.99, potential="flags")


def test_min_has_its_maximum_between_the_regions_and_sum_does_not() -> None:
    """The saddle a measured seed sat in: with neither region held, min-Φ is highest at the
    midpoint, so a step from there toward region 2 lowers it; sum-Φ does not fall on that step."""
    spec = stlc.loads(REGIONS)

    def phi(conj: str, y: float) -> float:
        env = TauDMDP(Integrator(n=3, bound=3.0), spec, 0, 0, 0, 0,
                      shaping=RobustnessShaping(0.99, 1.0, 2.0, "unmet", conj))
        env.reset(seed=0, options={"state": np.array([4.4, y, 0.0])})
        return float(env._potential.potential()[0])

    mid, toward_2 = 3.125, 2.9                      # the gap is y ∈ (2.5, 3.75)
    assert phi("min", toward_2) < phi("min", mid)
    assert phi("sum", toward_2) == pytest.approx(phi("sum", mid))


def test_an_unknown_conjunction_is_refused() -> None:
    with pytest.raises(ValueError, match="shaping conjunction must be min or sum"):
        RobustnessShaping(0.99, potential="unmet", conjunction="mean")
