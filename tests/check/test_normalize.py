"""Dividing each predicate by a positive number keeps every verdict and divides its robustness.

Held to the independent reference on hypothesis-generated full bounded STL and traces: the
normalized formula is satisfied exactly where the original is (ρ = 0 edges included, since the
sign of a ρ divided by r > 0 is the sign of ρ), a single predicate's robustness is divided by
its r, and the compiled normalized spec's flags equal the reference's on the original formula.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, strategies as st

from stlc.check.normalize import scale_predicate
from stlc.check.tighten import map_predicates
from stlc.syntax.ast import Comparison, Number, SignalRef

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from reference import semantics as ref
from reference.strategies import REFERENCE, cases, checked_spec, windows

SCALES = st.sampled_from([0.5, 2.0, 5.0, 0.125, 3.0])


def scaled(formula, r):
    return map_predicates(formula, lambda p, positive: scale_predicate(p, r))


@REFERENCE
@given(case=cases() | cases(fragment=True), r=SCALES)
def test_verdicts_are_those_of_the_spec_as_written(case, r):
    new = scaled(case.formula, r)
    assert ref.hrz(new) == ref.hrz(case.formula)
    for trace in case.traces:
        for t in range(len(trace) - case.horizon):
            assert ref.sat(new, trace, t) == ref.sat(case.formula, trace, t)
            rho, rho_new = ref.rho(case.formula, trace, t), ref.rho(new, trace, t)
            if not math.isnan(rho):
                assert np.sign(rho_new) == np.sign(rho)


@REFERENCE
@given(value=st.floats(-4, 4), c=st.floats(-4, 4), r=SCALES, op=st.sampled_from(["<=", "<", ">=", ">"]))
def test_a_predicate_s_robustness_is_divided_by_its_scale(value, c, r, op):
    x = SignalRef("x", 0)
    for predicate in (Comparison(op, x, Number(c)), Comparison(op, Number(c), x)):
        got = ref.rho(scale_predicate(predicate, r), [[value]], 0)
        assert math.isclose(got, ref.rho(predicate, [[value]], 0) / r, rel_tol=1e-9, abs_tol=1e-12)


@REFERENCE
@given(data=windows(), r=SCALES)
def test_compiled_normalized_spec_keeps_the_flags_and_reward(data, r):
    from stlc.check.normalize import normalize
    from stlc.compile.api import compile_spec

    formula, frag, signals, batch = data
    spec = compile_spec(checked_spec(formula, signals, frag))
    new = compile_spec(normalize(spec.checked, lambda p: r))
    subs, inner = frag.subformulas, frag.inner
    np.testing.assert_array_equal(new.flags(np.asarray(batch)),
                                  np.asarray([ref.flags_hat(subs, w) for w in batch]))
    np.testing.assert_array_equal(new.reward(np.asarray(batch)),
                                  np.asarray([ref.reward(frag.kind, inner, w, 100.0) for w in batch]))


def test_the_robot_s_predicates_span_its_arena():
    """On x, y ∈ [0, 5] every region edge of the paper's spec spans 5 m: 2 % of it is 0.1 m."""
    import stlc

    spec = stlc.load(Path(__file__).resolve().parents[2] / "specs" / "two_wheeled_robot.stl")
    units = spec.normalized([(0.0, 5.0), (0.0, 5.0), (-3.2, 3.2)])
    traces = np.random.default_rng(0).uniform(0, 5, size=(64, 1000, 3))
    np.testing.assert_array_equal(units.satisfied(traces), spec.satisfied(traces))
    np.testing.assert_allclose(units.robustness(traces), spec.robustness(traces) / 5.0, atol=1e-12)
    assert spec.normalized(None) is spec
    assert spec.normalized([(0.0, 5.0), (0.0, 5.0), (-3.2, 3.2)]) is units     # compiled once
