"""The ``unmet`` potential's fast path equals its plain one (issue 29: O(M) shaping per step).

ρ of the state formulas in one evaluator (:class:`LinearStates`, predicates ``signal ⋈ c`` in one
multiply-add) equals one compiled part per ϕ_i; the level-by-level combination equals the
node-by-node loop, min and sum; on hypothesis-generated state formulas with ties, and on rollouts
of unrolled specs whose sub-formulae get met and unmet.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings, strategies as st

import stlc
from stlc.compile.pull import UnmetProgram
from stlc.compile.states import LinearStates, StateRobustness
from stlc.compile.tracker import combination
from stlc.env.shaping import RobustnessShaping
from stlc.env.taud_mdp import TauDMDP
from tests.env.plants import Integrator

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from reference import semantics as ref
from reference.strategies import POOL, REFERENCE, fragment_formulas, state_formulas


@settings(REFERENCE, max_examples=min(REFERENCE.max_examples, 80))
@given(data=st.data(), n=st.integers(1, 3))
def test_state_robustness_in_one_evaluator_equals_the_reference(data, n):
    formulas = data.draw(st.lists(state_formulas(n, 2, extended=True), min_size=1, max_size=4))
    formulas = formulas + formulas[:1]                       # a repeated object, as unrolling makes
    x = np.array(data.draw(st.lists(st.lists(st.sampled_from(POOL), min_size=n, max_size=n),
                                    min_size=1, max_size=3)))
    want = np.array([[ref.rho(f, [row.tolist()], 0) for f in formulas] for row in x])
    np.testing.assert_array_equal(LinearStates(formulas)(x), want)
    np.testing.assert_array_equal(StateRobustness(formulas)(x), want)


def _unmet_by_definition(inputs, nodes, output, operands, x, met, conjunction, rho_scale):
    """The potential's combination straight from shaping's docstring, with the reference ρ."""
    live = [q for q, (j, _) in enumerate(inputs) if j >= 0]
    values = []
    for q, (j, positive) in enumerate(inputs):
        if j < 0:
            values.append(np.full(len(x), 0.0 if j == -2 else -1.0))
            continue
        rho = np.array([ref.rho(operands[j], [row.tolist()], 0) for row in x]) * (1 if positive else -1)
        pull = np.clip(rho / rho_scale, -1.0, 0.0)
        values.append(np.where(met[:, live.index(q)], 0.0, pull))
    conj = np.minimum if conjunction == "min" else np.add
    for kind, kids in nodes:
        values.append((conj if kind == "and" else np.maximum).reduce([values[c] for c in kids]))
    return values[output]


@settings(REFERENCE, max_examples=min(REFERENCE.max_examples, 80))
@given(data=st.data(), n=st.integers(1, 3), conjunction=st.sampled_from(["min", "sum"]),
       rho_scale=st.sampled_from([1.0, 0.3, 2.5]))
def test_the_unmet_program_equals_its_definition(data, n, conjunction, rho_scale):
    _, fragment = data.draw(fragment_formulas(n))
    inputs, gates = combination(fragment.inner, fragment.subformulas, 1)
    operands = [sub.operand for sub in fragment.subformulas]
    program = UnmetProgram(inputs, gates.nodes, gates.outputs[0], operands, conjunction, rho_scale)
    rows = data.draw(st.integers(1, 3))
    x = np.array(data.draw(st.lists(st.lists(st.sampled_from(POOL), min_size=n, max_size=n),
                                    min_size=rows, max_size=rows)))
    live = sum(j >= 0 for j, _ in inputs)
    met = np.array(data.draw(st.lists(st.lists(st.booleans(), min_size=live, max_size=live),
                                      min_size=rows, max_size=rows)), dtype=bool).reshape(rows, live)
    want = _unmet_by_definition(inputs, gates.nodes, gates.outputs[0], operands, x, met,
                                conjunction, rho_scale)
    np.testing.assert_array_equal(program(x, met), want)
    np.testing.assert_array_equal(program(x, met), want)           # its buffers are reused


SPECS = [
    "signal x, y\nspec G[0,12] F[0,4] (G[0,2] x >= 1 or G[0,2] y <= -1) and G[0,0] F[0,3] not x > 2",
    "signal x, y\nspec (abs(x) <= 2 and not y >= 1.5) U[0,9] (x >= 1 and y >= 1 or x * y > 3)",
    "signal x, y\nspec F[0,8] (x >= 1 and y >= 0.5) and G[0,8] not (x >= 2)",
]


def rollouts_equal_the_plain_potential(env, episodes: int, low: float, high: float, seed: int = 0) -> set[float]:
    """Roll ``env`` out with uniform actions, checking at every step that the fast potential
    equals the node-by-node one; return the leaf values seen (rounded), to show what was covered."""
    potential, rng, seen = env._potential, np.random.default_rng(seed), set()
    for episode in range(episodes):
        env.reset(seed=episode)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(rng.uniform(low, high, env.action_space.shape))
            done = term or trunc
            np.testing.assert_array_equal(potential.potential(), potential.potential_plain())
            seen.update(np.unique(potential.leaves_plain()).round(3).tolist())
    return seen


def test_the_fast_potential_equals_the_plain_one_on_rollouts():
    partial = False
    for text in SPECS:
        for conjunction, rho_scale in (("min", 1.0), ("sum", 0.3)):
            shaping = RobustnessShaping(gamma=0.99, potential="unmet", conjunction=conjunction,
                                        rho_scale=rho_scale)
            env = TauDMDP(Integrator(2, bound=0.5), stlc.loads(text), 0, 1, 0, 1, shaping=shaping)
            seen = rollouts_equal_the_plain_potential(env, 3, -0.5, 0.5)
            assert 0.0 in seen and min(seen) < 0, text          # met and unmet inputs both occur
            partial = partial or any(-1 < v < 0 for v in seen)
    assert partial                                              # and pulls short of saturation


def test_the_single_env_shapes_in_floats_exactly_as_the_arrays_do():
    """TauDMDP.step's scalar ``shape_one`` gives :meth:`Potential.shape`'s reward bit for bit."""
    shaping = RobustnessShaping(gamma=0.99, potential="unmet", conjunction="sum", rho_scale=0.3, scale=1.5)
    env = TauDMDP(Integrator(2, bound=0.5), stlc.loads(SPECS[0]), 0, 1, 0, 1, shaping=shaping)
    potential, rng = env._potential, np.random.default_rng(1)
    for episode in range(2):
        env.reset(seed=episode)
        done = False
        while not done:
            before = potential.phi.copy()
            _, reward, term, trunc, info = env.step(rng.uniform(-0.5, 0.5, 2))
            after, potential.phi = potential.phi.copy(), before
            want = potential.shape(np.array([info["spec_reward"]]), np.array([term]))
            assert reward == want[0] and np.array_equal(after, potential.phi)
            done = term or trunc
