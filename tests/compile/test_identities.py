"""Laws the compiled evaluator must obey whatever its algorithm, and how it treats inputs.

Identities hold exactly (negation, min and max are exact in IEEE arithmetic), so they
are compared bit for bit: ρ(F p) = −ρ(G ¬p), ρ(¬¬p) = ρ(p), ρ(true U[a,b] q) =
ρ(F[a,b] q), G distributes over ∧, Boolean/quantitative consistency, and
``robustness(all_times=True)[:, t] == robustness(traces[:, t:])``.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from stlc.check.spec import Fragment
from stlc.errors import TraceError
from stlc.syntax.ast import Always, And, BoolConst, Comparison, Eventually, Interval, Not, SignalRef, Until

from reference import semantics as ref
from reference.strategies import REFERENCE, SIGNALS, batches, cases, checked_spec, formulas, interval, number


def compile_formula(formula, signals):
    api = pytest.importorskip("stlc.compile.api")
    return api.compile_spec(checked_spec(formula, tuple(signals)))


@st.composite
def laws(draw: st.DrawFn):
    """p, q over the same signals, an interval [a, b], and traces long enough for both."""
    n = draw(st.integers(1, len(SIGNALS)))
    p, q = draw(formulas(n, depth=2, budget=3)), draw(formulas(n, depth=2, budget=3))
    b = draw(st.integers(0, 3))
    a = draw(st.integers(0, b))
    length = b + max(ref.hrz(p), ref.hrz(q)) + 1 + draw(st.integers(0, 3))
    return p, q, interval(a, b), SIGNALS[:n], np.asarray(draw(batches(n, length)), dtype=np.float64)


def rho_all(formula, signals, x) -> np.ndarray:
    """The robustness signal, cut to the times where every compared formula is defined."""
    return np.asarray(compile_formula(formula, signals).robustness(x, all_times=True))


def same(left: np.ndarray, right: np.ndarray) -> None:
    n = min(left.shape[1], right.shape[1])
    np.testing.assert_array_equal(left[:, :n], right[:, :n])


@REFERENCE
@given(laws())
def test_eventually_is_dual_of_always(args):
    p, _, iv, signals, x = args
    same(rho_all(Eventually(iv, p), signals, x), -rho_all(Always(iv, Not(p)), signals, x))


@REFERENCE
@given(laws())
def test_double_negation(args):
    p, _, _, signals, x = args
    same(rho_all(Not(Not(p)), signals, x), rho_all(p, signals, x))


@REFERENCE
@given(laws())
def test_true_until_is_eventually(args):
    _, q, iv, signals, x = args
    same(rho_all(Until(iv, BoolConst(True), q), signals, x), rho_all(Eventually(iv, q), signals, x))


@REFERENCE
@given(laws())
def test_always_distributes_over_and(args):
    p, q, iv, signals, x = args
    same(rho_all(Always(iv, And(p, q)), signals, x),
         rho_all(And(Always(iv, p), Always(iv, q)), signals, x))


@REFERENCE
@given(cases())
def test_satisfaction_and_robustness_are_consistent(case):
    spec = compile_formula(case.formula, case.signals)
    x = np.asarray(case.traces, dtype=np.float64)
    r, s = np.asarray(spec.robustness(x)), np.asarray(spec.satisfied(x))
    assert np.all(r[s] >= 0), "satisfied but ρ < 0"
    assert np.all(s[r > 0]), "ρ > 0 but not satisfied"


@REFERENCE
@given(cases())
def test_all_times_is_time_shift_of_robustness(case):
    spec = compile_formula(case.formula, case.signals)
    x = np.asarray(case.traces, dtype=np.float64)
    signal = np.asarray(spec.robustness(x, all_times=True))
    assert signal.shape == (x.shape[0], x.shape[1] - case.horizon)
    for t in range(signal.shape[1]):
        np.testing.assert_array_equal(signal[:, t], np.asarray(spec.robustness(x[:, t:])))


@REFERENCE
@given(cases(max_batch=4))
def test_traces_of_a_batch_are_independent(case):
    spec = compile_formula(case.formula, case.signals)
    x = np.asarray(case.traces, dtype=np.float64)
    together, alone = np.asarray(spec.robustness(x, all_times=True)), [
        np.asarray(spec.robustness(trace, all_times=True)) for trace in x]
    np.testing.assert_array_equal(together, np.stack(alone))
    np.testing.assert_array_equal(np.asarray(spec.satisfied(x)),
                                  [bool(spec.satisfied(trace)) for trace in x])


# --------------------------------------------------------------------------- inputs
X, Y = SignalRef("x", 0), SignalRef("y", 1)
# hrz = 3; the robustness is finite and sensitive to both signals
PHI = Always(interval(0, 2), And(Comparison("<=", X, number(1.0)),
                                 Eventually(interval(0, 1), Comparison(">", Y, number(0.0)))))


@pytest.fixture(scope="module")
def spec():
    return compile_formula(PHI, ("x", "y"))


def sample(batch: int = 2, length: int = 6) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.integers(-2, 3, size=(batch, length, 2)).astype(np.float64)


def expected(x: np.ndarray) -> list[float]:
    return [ref.rho(PHI, trace.tolist(), 0) for trace in x]


def test_lists_and_int_arrays_are_converted(spec):
    x = sample()
    np.testing.assert_array_equal(np.asarray(spec.robustness(x.tolist())), expected(x))
    np.testing.assert_array_equal(np.asarray(spec.robustness(x.astype(np.int64))), expected(x))
    np.testing.assert_array_equal(np.asarray(spec.satisfied(x.astype(np.int32))),
                                  [ref.sat(PHI, tr.tolist(), 0) for tr in x])


def test_unbatched_time_signal_trace(spec):
    x = sample()
    one = spec.robustness(x[1])
    assert np.ndim(one) == 0
    assert float(one) == expected(x)[1]
    assert np.asarray(spec.robustness(x[1], all_times=True)).shape == (x.shape[1] - 3,)
    assert bool(spec.satisfied(x[1])) == ref.sat(PHI, x[1].tolist(), 0)


def test_float32_and_torch_keep_their_type(spec):
    torch = pytest.importorskip("torch")
    x = sample()
    got32 = spec.robustness(x.astype(np.float32))
    assert isinstance(got32, np.ndarray) and got32.dtype == np.float32
    tgot = spec.robustness(torch.tensor(x, dtype=torch.float32))
    assert isinstance(tgot, torch.Tensor) and tgot.dtype == torch.float32
    np.testing.assert_allclose(tgot.numpy(), expected(x), rtol=1e-6)


def _raises(spec, x, *patterns: str) -> str:
    with pytest.raises(TraceError) as info:
        spec.robustness(x)
    message = str(info.value)
    for pattern in patterns:
        assert re.search(pattern, message), f"{pattern!r} not in {message!r}"
    return message


@pytest.mark.parametrize("shape", [(6,), (1, 2, 6, 2), ()])
def test_wrong_rank_names_the_expected_shape(spec, shape):
    _raises(spec, np.zeros(shape), r"\(batch, time, 2\)", r"\bx, y\b", re.escape(str(shape)))


def test_wrong_signal_count_names_the_signals(spec):
    _raises(spec, np.zeros((2, 6, 3)), r"\bx, y\b", r"\b2\b", r"\(2, 6, 3\)")


def test_too_short_names_the_required_length(spec):
    _raises(spec, np.zeros((2, 3, 2)), r"\b4\b", r"\b3\b")      # needs hrz + 1 = 4 steps


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_names_batch_signal_and_time(spec, bad):
    x = sample()
    x[1, 4, 1] = bad
    _raises(spec, x, r"\by\b", r"time step 4\b", r"batch( index)? 1\b")
    with pytest.raises(TraceError):
        spec.satisfied(x)
    with pytest.raises(TraceError):
        spec.robustness(x, all_times=True)


def test_non_finite_in_torch_input(spec):
    torch = pytest.importorskip("torch")
    x = sample()
    x[0, 2, 0] = np.nan
    with pytest.raises(TraceError, match=r"\b2\b"):
        spec.robustness(torch.tensor(x))


def test_non_numeric_input(spec):
    with pytest.raises(TraceError):
        spec.robustness(np.array([[["a", "b"]] * 6], dtype=object))
    with pytest.raises(TraceError):
        spec.robustness([[1.0, 2.0], [3.0]])                 # ragged


WINDOWED = Always(interval(0, 5), And(Eventually(interval(0, 2), Comparison("<=", X, number(1.0))),
                                      Always(interval(1, 3), Comparison(">", Y, number(0.0)))))


def test_windows_unbatched_lists_and_wrong_length():
    frag = Fragment("G", 5, WINDOWED.operand, (WINDOWED.operand.left, WINDOWED.operand.right))
    api = pytest.importorskip("stlc.compile.api")
    spec = api.compile_spec(checked_spec(WINDOWED, ("x", "y"), frag))
    assert spec.tau == 4
    for length in (3, 5):
        for method in (spec.flags, spec.reward):
            with pytest.raises(TraceError, match=r"\b4\b"):
                method(np.zeros((2, length, 2)))
    window = sample(3, 4)
    np.testing.assert_array_equal(spec.flags(window[1]), spec.flags(window)[1])
    assert float(spec.reward(window[2])) == spec.reward(window)[2] == spec.reward(window, beta=100.0)[2]
    np.testing.assert_array_equal(spec.flags(window.tolist()), spec.flags(window))
    tracker = spec.flag_tracker(2)
    tracker.reset(np.zeros((2, 2)))
    with pytest.raises(TraceError):
        tracker.update(np.zeros((3, 2)))
    with pytest.raises(TraceError, match=r"\by\b"):
        tracker.update(np.array([[0.0, np.nan], [0.0, 0.0]]))


def test_interval_constructor_is_what_the_checker_emits():
    """Guard for the strategies: checked intervals are integer-valued Numbers."""
    iv = interval(1, 3)
    assert isinstance(iv, Interval) and (iv.lo.value, iv.hi.value) == (1.0, 3.0)
