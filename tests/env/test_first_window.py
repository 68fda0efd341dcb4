"""The unmet potential before the first window is complete (stlc.env.first_window)."""
from __future__ import annotations

import numpy as np
import pytest

import stlc
from stlc.compile.tracker import combination
from stlc.env import first_window
from stlc.env.shaping import RobustnessShaping
from stlc.env.taud_mdp import TauDMDP
from tests.env.plants import Integrator
from tests.env.test_unmet_fast import rollouts_equal_the_plain_potential

SEQUENCE = "signal x\nspec F[0,0] (F[2,4] x >= 1 and F[6,8] x >= 3 and G[0,9] x <= 3.5)"


def _masks_by_definition(kinds, bounds, trace, k):
    """met / dead of each sub-formula at step k, from the whole trace so far (module doc)."""
    truth = {"F1": [x >= 1 for x in trace], "F3": [x >= 3 for x in trace], "G": [x <= 3.5 for x in trace]}
    names = ["F1", "F3", "G"]
    met, dead = [], []
    pending = [i for i, kind in enumerate(kinds) if kind == "F"
               and not any(truth[names[i]][t] for t in range(bounds[i][0], min(bounds[i][1], k) + 1))
               and k <= bounds[i][1]]
    first = min((bounds[i][1] for i in pending), default=None)
    for i, (kind, (ts, te)) in enumerate(zip(kinds, bounds)):
        seen = [truth[names[i]][t] for t in range(ts, min(te, k) + 1)]
        if kind == "F":
            met.append(any(seen))
            dead.append(not any(seen) and not (i in pending and te == first))
        else:
            broken = not all(seen)
            met.append(k < ts or (k >= te and not broken))
            dead.append(False)
    return met, dead


def test_the_latches_follow_their_definition_on_a_trace():
    spec = stlc.loads(SEQUENCE)
    view = spec.fragment
    frag = spec.checked.require_fragment()
    latches = first_window.FirstWindow(view.kinds, view.bounds, [s.operand for s in frag.subformulas], view.tau)
    trace = [0.0, 0.5, 1.2, 0.8, 2.0, 2.5, 2.9, 3.2, 3.8, 3.0]
    seen_due = set()
    for k, x in enumerate(trace):
        met, dead = latches.masks(k, np.array([[x]]))
        want_met, want_dead = _masks_by_definition(view.kinds, view.bounds, trace, k)
        assert met[0].tolist() == want_met and dead[0].tolist() == want_dead, k
        again = latches.masks(k, np.array([[x]]))        # a second call at the same step: no new latch
        assert np.array_equal(again[0], met) and np.array_equal(again[1], dead)
        seen_due.add(tuple(~met[0] & ~dead[0]))
    assert (True, False, True) in seen_due and (False, True, True) in seen_due   # one waypoint at a time


def test_it_applies_to_short_outer_conjunctions_only():
    def applies(text):
        spec = stlc.loads(text)
        frag = spec.checked.require_fragment()
        inputs, gates = combination(frag.inner, frag.subformulas, 1)
        return first_window.applies(spec.fragment, inputs, gates.nodes, spec.horizon)

    assert applies(SEQUENCE)
    assert not applies("signal x\nspec G[0,100] (F[0,9] x >= 1 and G[0,9] x <= 3)")      # Te ≥ τ − 1
    assert not applies("signal x\nspec F[0,0] (F[2,4] x >= 1 or F[6,8] x >= 3)")          # a disjunction


@pytest.mark.parametrize("conjunction", ["sum", "min"])
def test_the_fast_potential_equals_the_plain_one_through_the_first_window(conjunction):
    shaping = RobustnessShaping(gamma=0.99, potential="unmet", conjunction=conjunction, rho_scale=0.5)
    env = TauDMDP(Integrator(1, bound=1.0), stlc.loads(SEQUENCE), 0, 1, 0, 1, shaping=shaping)
    assert env._potential.first is not None
    values = rollouts_equal_the_plain_potential(env, 4, -0.2, 0.9, seed=3)
    assert -1.0 in values and 0.0 in values and any(-1 < v < 0 for v in values)


def test_the_first_window_pays_each_f_once_as_it_is_met():
    shaping = RobustnessShaping(gamma=0.99, potential="unmet", conjunction="sum", rho_scale=0.5, scale=2.0)
    env = TauDMDP(Integrator(1, bound=3.0), stlc.loads(SEQUENCE), 0, 0, 0, 0, shaping=shaping)
    potential = env._potential
    env.reset(seed=0)
    # x_k: 1 at k = 2 (F[2,4] x >= 1 met), 3 at k = 6 (F[6,8] x >= 3 met); G[0,9] x <= 3.5 held
    inputs = [0, 1, 0, 0, 0, 2, 0, 0, 0]
    credits = []
    for u in inputs:
        phi_before = potential.phi.copy()
        _, reward, term, _, info = env.step(np.array([float(u)]))
        shaped = reward - info["spec_reward"]
        credits.append(shaped - (0.99 * (0.0 if term else potential.phi[0]) - phi_before[0]))
    assert np.allclose(credits, [0, 2, 0, 0, 0, 2, 0, 0, 0]), credits
    env.reset(seed=1)                       # a G broken at k = 5 (x = 4): the F met after it are not paid
    paid = []
    for u in [0, 1, 0, 0, 3, -1, 0, 0, 0]:     # x_6 = 3: F[6,8] x >= 3 met, after the break
        phi_before = potential.phi.copy()
        _, reward, term, _, info = env.step(np.array([float(u)]))
        paid.append(reward - info["spec_reward"] - (0.99 * (0.0 if term else potential.phi[0]) - phi_before[0]))
    assert np.allclose(paid, [0, 2, 0, 0, 0, 0, 0, 0, 0]), paid
