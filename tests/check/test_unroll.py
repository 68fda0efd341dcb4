"""The unrolling into the τd-MDP fragment is exact, held to the independent reference.

On hypothesis-generated full bounded STL (nested G/F, until under ¬ — a release —, ⇒, true/false,
shared sub-trees) and traces full of ties: the unrolled Φ' has hrz(Φ') = hrz(Φ), its robustness is
*equal* to Φ's at every time step (min/max rearranged, never approximated), its verdicts too
(strict predicates and ρ = 0 included), it is in the fragment, and the compiled spec's flags and
R_z of the unrolled form equal the reference's Definition 2 and Eq. (reward) on windows.
"""
from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from stlc.check.checker import check
from stlc.check.fragment import is_fragment_spec
from stlc.check.unroll import MAX_UNROLLED_M, unroll
from stlc.syntax.parser import parse

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from reference import semantics as ref
from reference.strategies import REFERENCE, batches, cases, checked_spec, formulas

SOME = settings(REFERENCE, max_examples=min(REFERENCE.max_examples, 120))


def unrolled(formula):
    """The unrolled fragment of ``formula`` (a generous limit: the reference is the judge)."""
    result = unroll(formula, ref.hrz(formula), limit=4 * MAX_UNROLLED_M)
    assert result.fragment is not None, [c.M for c in result.candidates]
    return result.fragment


@SOME
@given(case=cases())
def test_unrolled_robustness_and_verdicts_equal_the_spec(case):
    frag = unrolled(case.formula)
    phi = frag.formula
    assert is_fragment_spec(phi)
    assert ref.hrz(phi) == case.horizon == frag.outer_end + frag.tau - 1
    for trace in case.traces:
        for t in range(len(trace) - case.horizon):
            assert ref.rho(phi, trace, t) == ref.rho(case.formula, trace, t)
            assert ref.sat(phi, trace, t) == ref.sat(case.formula, trace, t)


@SOME
@given(case=cases())
def test_compiled_unrolled_spec_evaluates_like_the_spec(case):
    from stlc.compile.api import compile_spec

    frag = unrolled(case.formula)
    batch = np.asarray(case.traces)
    spec = compile_spec(checked_spec(case.formula, case.signals))
    again = compile_spec(checked_spec(frag.formula, case.signals, frag))
    np.testing.assert_array_equal(again.robustness(batch, all_times=True),
                                  spec.robustness(batch, all_times=True))
    np.testing.assert_array_equal(again.satisfied(batch, all_times=True),
                                  spec.satisfied(batch, all_times=True))


@st.composite
def unrolled_windows(draw):
    """A full-STL spec outside the fragment, its unrolling and windows x^τ of it."""
    n = draw(st.integers(1, 3))
    formula = draw(formulas(n))
    frag = unrolled(formula)
    return formula, frag, ("x", "y", "z")[:n], draw(batches(n, frag.tau))


@SOME
@given(data=unrolled_windows())
def test_flags_and_reward_of_the_unrolled_form_match_the_reference(data):
    from stlc.compile.api import compile_spec

    formula, frag, signals, batch = data
    checked = replace(checked_spec(formula, signals), unrolled=frag)
    spec = compile_spec(checked)
    assert (spec.kind, spec.tau, spec.M) == (frag.kind, frag.tau, frag.M)
    windows = np.asarray(batch)
    np.testing.assert_array_equal(spec.flags(windows),
                                  np.asarray([ref.flags_hat(frag.subformulas, w) for w in batch]))
    for beta in (100.0, 0.5):
        np.testing.assert_array_equal(spec.reward(windows, beta),
                                      np.asarray([ref.reward(frag.kind, frag.inner, w, beta) for w in batch]))
    tracker = spec.flag_tracker(len(batch))             # the online flags agree on the same windows
    tracker.reset(windows[:, 0])
    for t in range(1, frag.tau):
        tracker.update(windows[:, t])
    np.testing.assert_array_equal(tracker.flags(), spec.flags(windows))
    np.testing.assert_array_equal(tracker.satisfied(), [ref.sat(frag.inner, w, 0) for w in batch])


def test_counted_size_is_the_built_size():
    for text, m in [("F[0,15] (G[0,5] a >= 0 or G[0,5] b >= 0) and G[0,20] a <= 3", 33),
                    ("(not a >= 0) U[0,25] b >= 0", 51),
                    ("G[0,9] F[0,4] G[0,2] a >= 0", 5), ("F[0,3] F[1,2] (a >= 0 or F[0,1] b > 0)", 2)]:
        result = unroll(_formula(text), ref.hrz(_formula(text)))
        best = next(c for c in result.candidates if c.M <= MAX_UNROLLED_M)
        assert best.M == result.fragment.M == m, text


def _formula(text: str):
    return check(parse("signal a, b\nspec " + text)).formula


# --------------------------------------------------------------------------- the issue's specs
def _checked(text: str):
    return check(parse("signal a, b\n" + text))


def test_f_over_g_unrolls_into_the_issues_32_subformulae():
    c = _checked("spec G[0,50] F[0,15] (G[0,5] a >= 0 or G[0,5] b >= 0)")
    frag = c.require_fragment()
    assert not c.in_fragment and c.fragment_problems
    assert (frag.kind, frag.outer_end, frag.tau, frag.M, c.horizon) == ("G", 50, 21, 32, 70)
    assert c.state_dims(n_u=1, d=2) == (21 * 2 + 2, 2 + 32 + 2)


def test_until_unrolls_p_strictly_before_q():
    c = _checked("spec (not a >= 0) U[0,25] b >= 0")
    frag = c.require_fragment()
    assert (frag.kind, frag.outer_end, frag.tau, frag.M) == ("G", 0, 26, 51)
    phi = frag.formula
    # q at t' = 2 with p at 0 and 1 only: holds; p failing at t' itself does not matter
    trace = [[-1.0, -1.0], [-1.0, -1.0], [1.0, 1.0]] + [[1.0, -1.0]] * 23
    assert ref.sat(phi, trace, 0) and ref.rho(phi, trace, 0) == ref.rho(c.formula, trace, 0) == 1.0
    trace[1] = [0.0, -1.0]                                   # p is `not a >= 0`: false at a = 0
    assert not ref.sat(phi, trace, 0) and ref.rho(phi, trace, 0) == ref.rho(c.formula, trace, 0) == 0.0


def test_strict_predicates_at_rho_zero_keep_their_verdicts():
    c = _checked("spec (a < 0) U[0,2] (b > 0) or G[0,1] F[0,1] not (a <= 0)")
    phi = c.require_fragment().formula
    for trace in ([[0.0, 0.0]] * 4, [[-1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]):
        assert ref.rho(phi, trace, 0) == ref.rho(c.formula, trace, 0)
        assert ref.sat(phi, trace, 0) == ref.sat(c.formula, trace, 0)
    assert ref.rho(phi, [[0.0, 0.0]] * 4, 0) == 0.0 and not ref.sat(phi, [[0.0, 0.0]] * 4, 0)


def test_a_top_level_conjunction_is_decided_on_one_window():
    c = _checked("spec F[0,20] a >= 1 and G[0,20] not b >= 1")
    frag = c.require_fragment()
    assert (frag.kind, frag.outer_end, frag.tau, frag.M) == ("G", 0, 21, 2)


def test_equal_outer_intervals_are_factored_and_a_late_start_shifted():
    c = _checked("spec G[0,30] F[0,3] a >= 0 and G[0,30] b >= 0")
    frag = c.require_fragment()
    assert (frag.kind, frag.outer_end, frag.tau, frag.M) == ("G", 30, 4, 2)
    c = _checked("spec F[5,30] G[0,2] F[0,1] a >= 0")
    frag = c.require_fragment()
    assert (frag.kind, frag.outer_end, frag.tau, frag.M, c.horizon) == ("F", 25, 9, 3, 33)


def test_an_until_over_a_longer_p_is_padded_to_the_papers_horizon():
    c = _checked("spec (G[0,3] a >= 0) U[0,2] b >= 0")
    frag = c.require_fragment()
    assert c.horizon == 5 == frag.outer_end + frag.tau - 1
    assert frag.subformulas[-1].operand == parse("spec true").statements[0].body


def test_too_large_is_refused_with_the_numbers():
    c = _checked("spec G[0,900] F[0,99] G[0,50] (a >= 0 or F[0,3] b >= 0)")
    assert c.tau_d is None
    last = c.fragment_problems[-1]
    assert "more than 512 sub-formulae" in last.message and "M = 10,200" in last.message
    assert "F[0,99]" in last.hint and "100 shifted copies" in last.hint
    with pytest.raises(Exception, match="more than 512"):
        c.require_fragment()


def test_a_huge_until_is_refused_without_building_it():
    c = _checked("spec (a >= 0) U[0,900000] b >= 0")
    assert c.tau_d is None and "M = 1,800,001" in c.fragment_problems[-1].message


def test_in_fragment_specs_are_not_unrolled():
    c = _checked("spec G[0,9] (F[0,3] a >= 0 and G[0,1] b >= 0)")
    assert c.in_fragment and c.unrolled is None and c.require_fragment() is c.fragment


def test_the_online_tracker_of_a_large_unrolling_agrees_with_the_windows():
    """M > 16: the tracker combines its flags through cached, flattened gates (no truth table)."""
    from stlc.compile.api import compile_spec

    spec = compile_spec(_checked("spec G[0,50] (F[0,15] (G[0,5] a >= 0 or G[0,5] b >= 0) and G[0,3] a <= 1)"))
    assert spec.M > 16
    rng = np.random.default_rng(0)
    states = rng.choice([-1.0, 0.0, 0.5, 2.0], size=(60, 4, 2), p=[0.2, 0.3, 0.4, 0.1])
    tracker = spec.flag_tracker(4)
    tracker.reset(states[0])
    for k in range(1, len(states)):
        tracker.update(states[k])
        idx = np.clip(np.arange(k - spec.tau + 1, k + 1), 0, None)
        windows = states[idx].transpose(1, 0, 2)
        np.testing.assert_array_equal(tracker.flags(), spec.flags(windows))
        np.testing.assert_array_equal(tracker.reward(100.0), spec.reward(windows, 100.0))
