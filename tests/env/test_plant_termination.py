"""A plant's own termination as a lasting failure (``failure_discount``, stlc's default)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import stlc
from stlc.config import TrainConfig, preset
from stlc.env.taud_mdp import TauDMDP, failure_value
from tests.env.plants import Integrator

G_SPEC = "signal x\nspec G[0,20] (G[0,2] x <= 0.5)"
F_SPEC = "signal x\nspec F[0,20] (F[0,2] x >= 5)"


def _rewards(text: str, discount: float | None, end_after: int = 4) -> tuple[list[float], list[bool]]:
    env = TauDMDP(Integrator(1, end_after=end_after), stlc.loads(text), 0, 0, 0, 0, failure_discount=discount)
    env.reset(seed=0)
    rewards, ends = [], []
    done = False
    while not done:
        _, r, term, trunc, _ = env.step(np.array([1.0]))
        rewards.append(r)
        ends.append(term)
        done = term or trunc
    return rewards, ends


@pytest.mark.parametrize("gamma", [0.9, 0.99])
def test_a_terminating_plant_pays_an_unmet_window_forever_on_a_g_spec(gamma):
    plain, ends = _rewards(G_SPEC, None)
    failed, ends_too = _rewards(G_SPEC, gamma)
    assert ends == ends_too and ends[-1] and len(plain) == 4
    assert failed[:-1] == plain[:-1]                          # only the termination's reward changes
    assert failed[-1] == pytest.approx(plain[-1] - gamma / (1 - gamma))   # R_z(unmet) = −1 per step
    assert failure_value("G", 100.0, gamma) == pytest.approx(-gamma / (1 - gamma))


def test_an_f_spec_and_a_time_limit_are_left_as_they_were():
    assert _rewards(F_SPEC, 0.99)[0] == pytest.approx(_rewards(F_SPEC, None)[0], abs=1e-40)
    long, _ = _rewards(G_SPEC, 0.99, end_after=1000)           # the spec's horizon ends it: no failure
    assert long == _rewards(G_SPEC, None, end_after=1000)[0]
    assert failure_value("F", 100.0, 0.99) == pytest.approx(0.99 / 0.01 * math.exp(-100.0))


def test_the_default_counts_a_termination_as_failure_and_the_paper_does_not():
    assert TrainConfig().failure_discount() == TrainConfig().gamma
    assert preset("paper").failure_discount() is None and preset("authors").failure_discount() is None


@pytest.mark.parametrize("bad", [1.0, -0.1, 2.0])
def test_an_impossible_discount_is_refused(bad):
    with pytest.raises(ValueError, match="failure_discount must be in"):
        TauDMDP(Integrator(1), stlc.loads(G_SPEC), 0, 0, 0, 0, failure_discount=bad)


@pytest.mark.parametrize("discount_of_shaping", ["gamma", "none"])
def test_under_the_undiscounted_shaping_a_plant_failure_keeps_its_cost(discount_of_shaping):
    """``shaping_discount = "none"`` costs (1 − γ)·Φ each step: a plant that falls keeps Φ(z′) at its
    termination (the discounted rest of that cost), so ending early saves nothing; with γ the
    absorbing state's Φ is 0 (Ng et al.'s invariance), as before."""
    from stlc.env.shaping import RobustnessShaping

    gamma = 0.99
    shaping = RobustnessShaping(gamma if discount_of_shaping == "gamma" else 1.0, 1.0, 1.0, "unmet", "sum")
    env = TauDMDP(Integrator(1, end_after=4), stlc.loads(F_SPEC), 0, 0, 0, 0, failure_discount=gamma,
                  shaping=shaping)
    env.reset(seed=0)
    phi_before, done = 0.0, False
    while not done:
        phi_before = float(env._potential.phi[0])
        _, r, term, trunc, info = env.step(np.array([1.0]))
        done = term or trunc
    assert term and not trunc
    phi_end = float(env._potential.potential()[0])          # Φ of the state the plant fell in
    assert phi_end < 0                                        # the F is still missing there
    kept = phi_end if discount_of_shaping == "none" else 0.0
    assert r == pytest.approx(info["spec_reward"] + shaping.gamma * kept - phi_before + env.failure_value)
