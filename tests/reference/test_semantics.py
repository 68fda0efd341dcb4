"""The reference itself, checked on hand-computed cases and on identities of the paper.

If one of these fails, the reference (not the compiler) is wrong.
"""
from __future__ import annotations

import math

from hypothesis import given, strategies as st

from stlc.syntax.ast import Always, And, BoolConst, Comparison, Eventually, Implies, Not, Or, SignalRef, Until

from . import semantics as ref
from .strategies import REFERENCE, cases, formulas, interval, number, traces

x, y = SignalRef("x", 0), SignalRef("y", 1)


def col(*values: float) -> list[list[float]]:
    return [[v] for v in values]


def test_predicate_directions_and_strictness():
    trace = col(0.5)
    assert ref.rho(Comparison("<=", x, number(1.0)), trace, 0) == 0.5      # r - l
    assert ref.rho(Comparison(">=", x, number(1.0)), trace, 0) == -0.5     # l - r
    assert ref.rho(Comparison("<", number(1.0), x), trace, 0) == -0.5
    for op, holds in (("<=", True), ("<", False), (">=", True), (">", False)):
        pred = Comparison(op, x, number(0.5))
        assert ref.rho(pred, trace, 0) == 0.0
        assert ref.sat(pred, trace, 0) is holds


def test_always_eventually_windows():
    trace = col(0.0, 0.5, 0.25, 3.0)
    pred = Comparison("<=", x, number(1.0))
    assert ref.rho(Always(interval(0, 2), pred), trace, 0) == 0.5
    assert ref.rho(Always(interval(0, 2), pred), trace, 1) == -2.0         # reaches t=3
    assert ref.rho(Eventually(interval(1, 2), pred), trace, 0) == 0.75
    assert ref.robustness_signal(Always(interval(0, 2), pred), trace) == [0.5, -2.0]


def test_until_is_strict_before_q():
    # p = x <= 0.5 holds at 0, 1 and fails at 2, where q = x >= 1 first holds.
    trace = col(0.0, 0.0, 1.0, 0.0)
    p, q = Comparison("<=", x, number(0.5)), Comparison(">=", x, number(1.0))
    phi = Until(interval(0, 3), p, q)
    assert ref.hrz(phi) == 3
    assert ref.rho(phi, trace, 0) == 0.0        # t'=2: min(q=0, p at 0,1 = 0.5)
    assert ref.sat(phi, trace, 0) is True
    assert ref.rho(Until(interval(0, 1), p, q), trace, 0) == -1.0
    assert ref.rho(Until(interval(3, 3), p, q), trace, 0) == -1.0
    # a = 0: q now satisfies the until whatever p does.
    assert ref.rho(Until(interval(0, 0), Comparison(">=", x, number(9.0)), p), trace, 0) == 0.5


def test_constants_and_implies():
    trace = col(0.0)
    assert ref.rho(BoolConst(True), trace, 0) == math.inf
    assert ref.rho(BoolConst(False), trace, 0) == -math.inf
    pred = Comparison("<", x, number(0.0))
    assert ref.sat(Implies(pred, BoolConst(False)), trace, 0) is True
    assert ref.rho(Implies(pred, BoolConst(False)), trace, 0) == 0.0


def test_horizon():
    r1 = And(Comparison("<=", number(3.75), x), Comparison("<=", x, number(5.0)))
    paper = Always(interval(0, 900), And(Eventually(interval(0, 99), r1),
                                         Eventually(interval(0, 99), Not(r1))))
    assert ref.hrz(paper) == 999
    q = Always(interval(0, 2), r1)
    assert ref.hrz(Until(interval(1, 3), r1, q)) == 5
    assert ref.hrz(Or(Not(q), r1)) == 2


def test_flags_definition_2_by_hand():
    phi = Comparison("<=", x, number(0.5))
    window = col(9.0, 9.0, 0.0, 0.5)              # ϕ holds at l = 2, 3 only
    g13 = Always(interval(1, 3), phi)
    f03 = Eventually(interval(0, 3), phi)
    f01 = Eventually(interval(0, 1), phi)
    assert ref.flags([g13, f03, f01], window) == [2 / 3, 1.0, -math.inf]
    assert ref.flags_hat([g13, f03, f01], window) == [2 / 3 - 0.5, 0.5, -0.5]
    window = col(0.0, 0.0, 9.0, 0.0)               # fails inside, holds at te
    assert ref.flags([g13, Always(interval(0, 2), phi)], window) == [1 / 3, -math.inf]


def test_reward_both_kinds():
    inner = Always(interval(0, 1), Comparison("<", x, number(1.0)))
    good, tie = col(0.0, 0.0), col(0.0, 1.0)       # tie: ρ = 0 but not satisfied
    assert ref.reward("G", inner, good, 100.0) == -math.exp(-100.0)
    assert ref.reward("G", inner, tie, 100.0) == -1.0
    assert ref.reward("F", inner, good, 100.0) == 1.0
    assert ref.reward("F", inner, tie, 100.0) == math.exp(-100.0)


# --------------------------------------------------------------------------- identities
@REFERENCE
@given(cases(), st.integers(0, 3), st.integers(0, 3))
def test_reference_identities(case, a, w):
    p, b = case.formula, a + w
    neg = Not(p)
    for trace in case.traces:
        n = len(trace) - ref.hrz(p) - b
        for t in range(max(n, 0)):
            assert ref.rho(Eventually(interval(a, b), p), trace, t) == \
                -ref.rho(Always(interval(a, b), neg), trace, t)
            assert ref.rho(Until(interval(a, b), BoolConst(True), p), trace, t) == \
                ref.rho(Eventually(interval(a, b), p), trace, t)
        for t in range(len(trace) - ref.hrz(p)):
            assert ref.rho(Not(neg), trace, t) == ref.rho(p, trace, t)
            r, s = ref.rho(p, trace, t), ref.sat(p, trace, t)
            assert (not s) or r >= 0
            assert (not r > 0) or s


@REFERENCE
@given(st.integers(1, 2).flatmap(lambda n: st.tuples(formulas(n), traces(n, 12))))
def test_reference_is_time_invariant(pair):
    phi, trace = pair
    h = ref.hrz(phi)
    if len(trace) <= h:
        return
    signal = ref.robustness_signal(phi, trace)
    assert len(signal) == len(trace) - h
    for t, value in enumerate(signal):
        assert ref.rho(phi, trace[t:], 0) == value
