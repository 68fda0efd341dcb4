"""``spec_margin``/``spec_time_margin``: the agent's reward and flags ask for room m and k steps of
slack, success is still the spec's own.

Held to the reference semantics (tests/reference) on the recorded windows: the reward is
−exp(−β·1(ρ(x^τ, φ) > m)) and each flag of φ_i that of its state formula holding with room m,
while ``info["is_success"]``/``info["robustness"]`` equal the untightened spec on the trajectory.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv
from tests.short_spec import REACHABLE_ROBOT

from plants import Integrator, RecordStates, window

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`
from reference import semantics as ref

MARGIN = 0.3


def toward(k: int) -> np.ndarray:
    return np.array([1.0, np.sin(k / 7.0)], dtype=np.float32)


def reference_flag(sub, window_states, margin: float) -> float:
    """f̂ of Definition 2 with "x^τ[l] ⊨ ϕ" read as ρ(ϕ, x^τ[l]) > margin (no ties on these paths)."""
    ts, te = (int(b.value) for b in (sub.interval.lo, sub.interval.hi))
    holds = [ref.rho(sub.operand, window_states, j) > margin for j in range(len(window_states))]
    if type(sub).__name__ == "Eventually":
        values = [(j - ts + 1) / (te - ts + 1) for j in range(ts, te + 1) if holds[j]]
    else:
        values = [(te - j + 1) / (te - ts + 1) for j in range(ts, te + 1) if all(holds[j:te + 1])]
    return max(values) - 0.5 if values else -0.5


def steps_with_windows(env, rec, spec, episodes: int = 8):
    """(obs, reward, info, window) after every step of ``episodes`` episodes, half of them driven
    toward the regions and half at random; ``info`` of an episode's last step ends it."""
    for seed in range(episodes):
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for k in range(spec.horizon):
            a = toward(k) if seed % 2 else rng.uniform(-1, 1, 2)
            obs, r, _, _, info = env.step(a)
            yield obs, r, info, window(rec.states, k + 1, spec.tau).tolist()


def test_reward_flags_and_success_against_the_reference():
    spec = stlc.loads(REACHABLE_ROBOT)
    frag = spec.checked.fragment
    rec = RecordStates(TwoWheeledRobot())
    env = TauDMDP(rec, spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, beta=2.0, spec_margin=MARGIN)
    seen = {"reward": set(), "loose": 0, "success": set()}
    for obs, r, info, w in steps_with_windows(env, rec, spec):
        rho = ref.rho(frag.inner, w, 0)
        assert r == -math.exp(-2.0 * (rho > MARGIN))
        flags = [reference_flag(s, w, MARGIN) for s in frag.subformulas]
        np.testing.assert_allclose(obs[3:3 + frag.M], flags, atol=1e-7)
        seen["reward"].add(r)
        seen["loose"] += 0 <= rho <= MARGIN        # satisfied as written, not with the room
        if len(rec.states) == spec.horizon + 1:    # the episode's last step
            traj = np.array(rec.states)
            assert info["is_success"] == bool(spec.satisfied(traj))            # the spec as written
            assert info["robustness"] == pytest.approx(ref.rho(spec.checked.formula, traj.tolist(), 0))
            seen["success"].add(info["is_success"])
    assert len(seen["reward"]) == 2 and seen["loose"] > 0 and seen["success"] == {True, False}


def test_vector_env_gives_the_single_wrappers_rewards():
    spec = stlc.loads(REACHABLE_ROBOT)
    single = TauDMDP(TwoWheeledRobot(), spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, spec_margin=MARGIN)
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(1), spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1,
                           spec_margin=MARGIN, autoreset_mode="Disabled")
    o1, _ = single.reset(seed=3)
    o2, _ = vec.reset(seed=[3])
    np.testing.assert_array_equal(o1, o2[0])
    for k in range(spec.horizon):
        o1, r1, *_ = single.step(toward(k))
        o2, r2, *_ = vec.step(toward(k)[None])
        np.testing.assert_array_equal(o1, o2[0])
        assert r1 == r2[0]


@pytest.mark.parametrize("bad", [math.nan, math.inf, "0.2"])
def test_a_bad_margin_is_refused(bad):
    with pytest.raises(ValueError, match="spec margin must be a finite number"):
        TauDMDP(TwoWheeledRobot(), REACHABLE_ROBOT, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1,
                spec_margin=bad)


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf])
def test_the_config_refuses_a_negative_or_non_finite_margin(bad):
    from stlc.config import TrainConfig
    from stlc.errors import UsageError

    with pytest.raises(UsageError, match="spec_margin must be a finite number >= 0"):
        TrainConfig().replace(spec_margin=bad)
    assert TrainConfig().replace(spec_margin=0.1).spec_margin == 0.1


def test_time_margin_reward_and_flags_against_a_hand_reading_of_the_spec():
    """φ = F[0,4] x >= 1.3 ∧ G[0,2] y <= 0.2 with k = 2: x >= 1.3 within window positions 2..4,
    y <= 0.2 at 0..2 (G starts at 0 already); the flags over those positions (Definition 2)."""
    spec = stlc.loads("signal x, y\nspec G[0,15] (F[0,4] x >= 1.3 and G[0,2] y <= 0.2)")
    rec = RecordStates(Integrator(n=2, x0=1.3))
    env = TauDMDP(rec, spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, beta=2.0, spec_time_margin=2)
    late = 0
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for k in range(spec.horizon):
            obs, r, *_ = env.step(rng.uniform(-0.6, 0.6, 2))
            w = window(rec.states, k + 1, spec.tau)
            right = [w[j, 0] >= 1.3 for j in range(5)]
            low = [w[j, 1] <= 0.2 for j in range(5)]
            sat = any(right[2:5]) and all(low[0:3])
            assert r == -math.exp(-2.0 * sat)
            f_right = max(((j - 2 + 1) / 3 for j in range(2, 5) if right[j]), default=None)
            f_low = max(((2 - j + 1) / 3 for j in range(0, 3) if all(low[j:3])), default=None)
            want = [-0.5 if f is None else f - 0.5 for f in (f_right, f_low)]
            np.testing.assert_allclose(obs[2:4], want, atol=1e-7)
            late += (any(right[0:2]) and not any(right[2:5]))     # on time as written, late for k = 2
    assert late > 0


def test_a_time_margin_the_spec_cannot_take_is_a_config_error_naming_the_key():
    from stlc.config import TrainConfig
    from stlc.errors import UsageError
    from stlc.training.envs import EnvFactory
    from stlc.training.run_setup import check_env

    spec = stlc.loads(REACHABLE_ROBOT)                 # F[0,4] x >= 1.3: at most 4 steps of slack
    cfg = TrainConfig(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, spec_time_margin=5)
    with pytest.raises(UsageError, match=r"config: spec_time_margin = 5: a time margin of 5 steps is "
                                         r"more than `F\[0,4\] x >= 1.3` \(line 2, column \d+\) allows: "
                                         r"its interval \[0,4\] leaves at most 4 steps of slack"):
        check_env(EnvFactory(), spec, cfg)
    check_env(EnvFactory(), spec, cfg.replace(spec_time_margin=4))


def test_bonus_mode_reward_is_half_of_each_and_flags_are_both_against_the_reference():
    """``spec_margin_mode = "bonus"``: R = ½(−exp(−β·1(ρ > 0)) − exp(−β·1(ρ > m))) and ẑ holds the
    flags of every φ_i as written, then those of φ_i with room m (Definition 2 by the reference)."""
    spec = stlc.loads(REACHABLE_ROBOT)
    frag = spec.checked.fragment
    rec = RecordStates(TwoWheeledRobot())
    env = TauDMDP(rec, spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, beta=2.0, spec_margin=MARGIN,
                  spec_margin_mode="bonus")
    M = frag.M
    assert env.engine.agent_spec.M == 2 * M
    seen = set()
    for obs, r, info, w in steps_with_windows(env, rec, spec):
        rho = ref.rho(frag.inner, w, 0)
        assert r == pytest.approx(0.5 * (-math.exp(-2.0 * (rho > 0)) - math.exp(-2.0 * (rho > MARGIN))),
                                  abs=1e-12)
        flags = [reference_flag(s, w, 0.0) for s in frag.subformulas]
        flags += [reference_flag(s, w, MARGIN) for s in frag.subformulas]
        np.testing.assert_allclose(obs[3:3 + 2 * M], flags, atol=1e-7)
        seen.add(round(r, 9))
        if len(rec.states) == spec.horizon + 1:
            assert info["is_success"] == bool(spec.satisfied(np.array(rec.states)))   # as written
    assert len(seen) == 3                         # neither, the spec only, the spec with room


def test_bonus_mode_vector_env_equals_the_single_wrapper_and_zero_margins_are_the_spec():
    spec = stlc.loads(REACHABLE_ROBOT)
    kw = dict(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, spec_margin=MARGIN, spec_time_margin=1,
              spec_margin_mode="bonus")
    single = TauDMDP(TwoWheeledRobot(), spec, **kw)
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(1), spec, autoreset_mode="Disabled", **kw)
    o1, _ = single.reset(seed=3)
    o2, _ = vec.reset(seed=[3])
    for k in range(spec.horizon):
        o1, r1, *_ = single.step(toward(k))
        o2, r2, *_ = vec.step(toward(k)[None])
        np.testing.assert_array_equal(o1, o2[0])
        assert r1 == r2[0]
    plain = TauDMDP(TwoWheeledRobot(), spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, spec_margin_mode="bonus")
    assert plain.engine.agent_spec is spec and plain.observation_space == TauDMDP(
        TwoWheeledRobot(), spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1).observation_space


def test_an_unknown_margin_mode_is_refused():
    from stlc.config import TrainConfig
    from stlc.errors import UsageError

    with pytest.raises(UsageError, match="spec_margin_mode must be one of replace, bonus; got 'both'"):
        TrainConfig().replace(spec_margin_mode="both")
    with pytest.raises(ValueError, match="the margin mode must be 'replace' or 'bonus', got 'both'"):
        stlc.loads(REACHABLE_ROBOT).tightened(0.1, 0, "both")
