"""Tightening a spec by m lowers its robustness by exactly m, held to the independent reference;
tightening it in time by k is a strengthening that keeps hrz, τ and M.

ρ(x, tighten(Φ, m)) = ρ(x, Φ) − m on hypothesis-generated full bounded STL (¬, ⇒, U, shared
sub-trees) and traces, the Boolean semantics follows wherever ρ − m ≠ 0, the fragment keeps
its φ_1..φ_M, and the compiled tightened spec's flags and reward equal the reference's on the
tightened formula.  A tightening that ignores polarity is shown to fail these checks.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import Phase, find, given, settings, strategies as st
from hypothesis.errors import NoSuchExample

from stlc.check import tighten as tightening
from stlc.check.tighten import check_margin, check_steps, tighten, tighten_formula, tighten_time
from stlc.syntax.ast import Comparison, Eventually, Not, Number, SignalRef, interval_bounds

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from reference import semantics as ref
from reference.strategies import REFERENCE, cases, checked_spec, windows

MARGINS = st.sampled_from([0.25, 0.5, 1.0, 0.125, 0.1, -0.25])


def close(a: float, b: float) -> bool:
    return a == b or math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)


@REFERENCE
@given(case=cases() | cases(fragment=True), margin=MARGINS)
def test_robustness_drops_by_exactly_the_margin(case, margin):
    tight = tighten_formula(case.formula, margin)
    assert ref.hrz(tight) == ref.hrz(case.formula)
    for trace in case.traces:
        for t in range(len(trace) - case.horizon):
            assert close(ref.rho(tight, trace, t), ref.rho(case.formula, trace, t) - margin)


@REFERENCE
@given(case=cases() | cases(fragment=True), margin=MARGINS)
def test_satisfaction_of_the_tightened_spec_asks_for_the_margin(case, margin):
    """Soundness of the quantitative semantics, through the shift: ρ > m ⇒ ⊨, ρ < m ⇒ ⊭."""
    tight = tighten_formula(case.formula, margin)
    for trace in case.traces:
        room = ref.rho(case.formula, trace, 0) - margin
        if abs(room) > 1e-9 and not math.isnan(room):   # a tie up to rounding ((0.6 − 0.5) − 0.1) decides nothing
            assert ref.sat(tight, trace, 0) == (room > 0)


@REFERENCE
@given(data=windows(), margin=MARGINS)
def test_compiled_tightened_spec_matches_the_reference_on_the_tightened_formula(data, margin):
    from stlc.compile.api import compile_spec

    formula, frag, signals, batch = data
    spec = compile_spec(checked_spec(formula, signals, frag))
    tight = spec.tightened(margin)
    assert (tight.kind, tight.tau, tight.M, tight.horizon) == (spec.kind, spec.tau, spec.M, spec.horizon)
    subs = tight.checked.fragment.subformulas
    inner = tight.checked.fragment.inner
    np.testing.assert_array_equal(tight.flags(np.asarray(batch)),
                                  np.asarray([ref.flags_hat(subs, w) for w in batch]))
    np.testing.assert_array_equal(tight.reward(np.asarray(batch)),
                                  np.asarray([ref.reward(frag.kind, inner, w, 100.0) for w in batch]))


def test_fragment_of_the_tightened_spec_keeps_its_subformulas():
    from stlc.compile import api

    spec = api.load(Path(__file__).resolve().parents[2] / "specs" / "two_wheeled_robot.stl")
    tight = tighten(spec.checked, 0.25)
    before, after = spec.checked.fragment, tight.fragment
    assert (after.kind, after.outer_end, after.tau, after.M) == (
        before.kind, before.outer_end, before.tau, before.M)
    from stlc.syntax.printer import to_text

    assert to_text(after.subformulas[0]) == "F[0,99] (4 <= x <= 4.75 and 4 <= y <= 4.75)"


def test_zero_margin_is_the_spec_itself_and_a_bad_margin_is_refused():
    from stlc.compile import api

    spec = api.loads("signal x\nspec G[0,3] (F[0,1] x >= 1)")
    assert spec.tightened(0) is spec and tighten(spec.checked, 0.0) is spec.checked
    assert spec.tightened(0.5) is spec.tightened(0.5)          # compiled once per margin
    for bad in (math.nan, math.inf, "0.1", True, None):
        with pytest.raises(ValueError, match="spec margin must be a finite number"):
            check_margin(bad)


def test_deep_formulas_do_not_recurse():
    x = SignalRef("x", 0)
    node = Comparison("<=", x, Number(1.0))
    for _ in range(20_000):
        node = Not(node)
    tight = tighten_formula(node, 0.5)
    for _ in range(20_000):
        tight = tight.operand
    assert tight == Comparison("<=", x, Number(0.5))        # an even number of ¬: positive


def test_a_predicate_without_a_literal_side_gets_an_added_term():
    x, y = SignalRef("x", 0), SignalRef("y", 1)
    tight = tighten_formula(Comparison(">=", x, y), 0.5)
    assert ref.rho(tight, [[2.0, 1.0]], 0) == 0.5


def test_a_tightening_that_ignores_polarity_is_caught(monkeypatch):
    """The checks above can fail: shifting every predicate down, negated or not, is caught."""
    monkeypatch.setattr(tightening, "_polarity", lambda node, side, positive: True)

    def caught(example) -> bool:
        case, margin = example
        tight = tighten_formula(case.formula, margin)
        return any(not close(ref.rho(tight, tr, 0), ref.rho(case.formula, tr, 0) - margin)
                   for tr in case.traces)

    search = settings(max_examples=2000, deadline=None, database=None, phases=[Phase.generate])
    try:
        find(st.tuples(cases(), MARGINS), caught, settings=search)
    except NoSuchExample:  # pragma: no cover - this is the failure being tested for
        pytest.fail("the tightening checks never noticed a polarity-blind shift")


# --------------------------------------------------------------------------- in time
def time_slack(fragment) -> int:
    """The largest time margin every F sub-formula allows (3 where there is none)."""
    return min((hi - lo for lo, hi in (interval_bounds(s.interval) for s in fragment.subformulas
                                       if isinstance(s, Eventually))), default=3)


@REFERENCE
@given(case=cases(fragment=True), data=st.data())
def test_time_tightening_is_a_strengthening_that_keeps_the_fragment(case, data):
    spec = checked_spec(case.formula, case.signals, case.fragment)
    k = data.draw(st.integers(0, time_slack(case.fragment)))
    tight = tighten_time(spec, k)
    assert ref.hrz(tight.formula) == ref.hrz(case.formula)
    assert (tight.fragment.tau, tight.fragment.M, tight.fragment.kind) == (
        case.fragment.tau, case.fragment.M, case.fragment.kind)
    looser = tighten_time(spec, max(k - 1, 0))
    for trace in case.traces:
        if ref.sat(tight.formula, trace, 0):
            assert ref.sat(looser.formula, trace, 0) and ref.sat(case.formula, trace, 0)
        assert ref.rho(tight.formula, trace, 0) <= ref.rho(case.formula, trace, 0)


@REFERENCE
@given(case=cases(fragment=True), data=st.data())
def test_time_tightened_intervals_move_as_documented(case, data):
    spec = checked_spec(case.formula, case.signals, case.fragment)
    k = data.draw(st.integers(1, time_slack(case.fragment) + 1))
    if k > time_slack(case.fragment) and any(isinstance(s, Eventually) for s in case.fragment.subformulas):
        with pytest.raises(ValueError, match=f"a time margin of {k} steps is more than"):
            tighten_time(spec, k)
        return
    for old, new in zip(case.fragment.subformulas, tighten_time(spec, k).fragment.subformulas):
        (ts, te), (ts2, te2) = interval_bounds(old.interval), interval_bounds(new.interval)
        assert type(new) is type(old) and new.operand == old.operand and te2 == te
        assert ts2 == (ts + k if isinstance(old, Eventually) else max(ts - k, 0))


def test_time_margin_errors_name_the_sub_formula_and_where_it_is():
    from stlc.compile import api

    spec = api.loads("signal x\nspec G[0,9] (F[2,5] x >= 1 and G[0,3] x <= 4)")
    with pytest.raises(ValueError, match=r"`F\[2,5\] x >= 1` \(line 2, column 14\).*at most 3 steps"):
        spec.tightened(0, 4)
    tight = spec.tightened(0.5, 3)
    from stlc.syntax.printer import to_text

    assert to_text(tight.checked.formula) == "G[0,9] (F[5,5] x >= 1.5 and G[0,3] x <= 3.5)"
    assert spec.tightened(0, 0) is spec and spec.tightened(0.5, 3) is tight
    for bad in (-1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="whole number of steps >= 0"):
            check_steps(bad)
    from stlc.errors import SpecError

    with pytest.raises(SpecError, match="more than 512 sub-formulae"):
        tighten_time(api.loads("signal x\nspec F[0,3] x >= 1 until[0,900] x <= 0").checked, 1)


def test_margins_of_an_unrolled_spec_apply_to_its_unrolling():
    """A spec outside the fragment as written is tightened, retimed and doubled on its unrolling."""
    from stlc.compile import api

    spec = api.loads("signal x\nspec (x <= 2) U[0,3] x >= 1 and F[0,4] G[0,2] x >= 0")
    assert not spec.checked.in_fragment and spec.checked.unrolled is not None
    for tight in (spec.tightened(0.25), spec.tightened(0.25, 1), spec.tightened(0.25, 1, "bonus")):
        assert (tight.kind, tight.tau, tight.horizon) == (spec.kind, spec.tau, spec.horizon)
    assert spec.tightened(0.25).M == spec.tightened(0.25, 1).M == spec.M
    assert spec.tightened(0.25, 1, "bonus").M == 2 * spec.M
    trace = np.array([[2.0], [1.5], [1.25], [1.0], [0.5], [0.5], [0.5], [0.5]])
    assert float(spec.tightened(0.25).robustness(trace)) == float(spec.robustness(trace)) - 0.25
