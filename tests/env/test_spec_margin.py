"""``spec_margin``: the agent's reward and flags ask for room m, success is still the spec's own.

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
from conftest import REACHABLE_ROBOT
from plants import RecordStates, window

import stlc
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`
from reference import semantics as ref  # noqa: E402

MARGIN = 0.3


def toward(k: int) -> np.ndarray:
    return np.array([1.0, np.sin(k / 7.0)], dtype=np.float32)


def reference_flag(sub, window_states, margin: float) -> float:
    """f̂ of Definition 2 with "x^τ[l] ⊨ ϕ" read as ρ(ϕ, x^τ[l]) > margin (no ties on these paths)."""
    ts, te = (int(b.value) for b in (sub.interval.lo, sub.interval.hi))
    holds = [ref.rho(sub.operand, window_states, l) > margin for l in range(len(window_states))]
    if type(sub).__name__ == "Eventually":
        values = [(l - ts + 1) / (te - ts + 1) for l in range(ts, te + 1) if holds[l]]
    else:
        values = [(te - l + 1) / (te - ts + 1) for l in range(ts, te + 1) if all(holds[l:te + 1])]
    return max(values) - 0.5 if values else -0.5


def test_reward_flags_and_success_against_the_reference():
    spec = stlc.loads(REACHABLE_ROBOT)
    frag = spec.checked.fragment
    rec = RecordStates(TwoWheeledRobot())
    env = TauDMDP(rec, spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, beta=2.0, spec_margin=MARGIN)
    seen = {"reward": set(), "loose": 0, "success": set()}
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for k in range(spec.horizon):
            a = toward(k) if seed % 2 else rng.uniform(-1, 1, 2)
            obs, r, term, trunc, info = env.step(a)
            w = window(rec.states, k + 1, spec.tau).tolist()
            rho = ref.rho(frag.inner, w, 0)
            assert r == -math.exp(-2.0 * (rho > MARGIN))
            flags = [reference_flag(s, w, MARGIN) for s in frag.subformulas]
            np.testing.assert_allclose(obs[3:3 + frag.M], flags, atol=1e-7)
            seen["reward"].add(r)
            seen["loose"] += 0 <= rho <= MARGIN        # satisfied as written, not with the room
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
