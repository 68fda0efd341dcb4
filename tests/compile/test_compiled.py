"""CompiledSpec's contract: shapes, dtypes, ρ = 0, the NaN rule, error messages, flags, reward."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.errors import SpecError, TraceError

ROOT = Path(__file__).parents[2]
PAPER = ROOT / "specs" / "two_wheeled_robot.stl"


@pytest.fixture(scope="module")
def paper():
    return stlc.load(PAPER)


def traces(batch=4, steps=1000, seed=0):
    return np.random.default_rng(seed).uniform(0, 6, (batch, steps, 3))


def test_paper_spec_metadata(paper):
    assert paper.signals == ("x", "y", "theta") and paper.horizon == 999
    assert (paper.kind, paper.tau, paper.M) == ("G", 100, 2)
    assert paper.subformulas[0].startswith("F[0,99]") and "1.25 <= y <= 2.5" in paper.subformulas[1]
    assert "CompiledSpec(" in repr(paper)


def test_shapes_unbatched_and_all_times(paper):
    x = traces(3, 1010)
    rho = paper.robustness(x)
    assert rho.shape == (3,) and rho.dtype == np.float64
    assert paper.robustness(x, all_times=True).shape == (3, 11)
    np.testing.assert_array_equal(paper.robustness(x, all_times=True)[:, 0], rho)
    single = paper.robustness(x[1])
    assert np.ndim(single) == 0 and single == rho[1]
    assert paper.satisfied(x).shape == (3,) and paper.satisfied(x, all_times=True).shape == (3, 11)
    assert paper.satisfied(x[0]).dtype == np.bool_


def test_lists_ints_and_float32(paper):
    x = traces(2)
    np.testing.assert_array_equal(paper.robustness(x.tolist()), paper.robustness(x))
    ints = np.round(x).astype(np.int32)
    np.testing.assert_array_equal(paper.robustness(ints), paper.robustness(ints.astype(float)))
    r32 = paper.robustness(x.astype(np.float32))
    assert r32.dtype == np.float32
    np.testing.assert_allclose(r32, paper.robustness(x.astype(np.float32).astype(float)), atol=1e-6)


def test_strict_predicates_at_rho_zero():
    """ρ = 0 with a strict comparison is *not* satisfaction; with <= it is."""
    strict = stlc.loads("signal x\nspec G[0,1] x < 1")
    lax = stlc.loads("signal x\nspec G[0,1] x <= 1")
    negated = stlc.loads("signal x\nspec G[0,1] not (x >= 1)")
    trace = [[1.0], [0.0]]
    assert strict.robustness(trace) == lax.robustness(trace) == negated.robustness(trace) == 0.0
    assert not strict.satisfied(trace) and lax.satisfied(trace) and not negated.satisfied(trace)


def test_error_messages_name_the_expected_shape(paper):
    with pytest.raises(TraceError, match=r"expected \(batch, time, 3\) for signals x, y, theta, "
                                         r"got \(8, 1000, 2\)"):
        paper.robustness(np.zeros((8, 1000, 2)))
    with pytest.raises(TraceError, match=r"needs at least horizon\+1 = 1000 time steps, got 10"):
        paper.robustness(np.zeros((10, 3)))
    with pytest.raises(TraceError, match=r"or \(time, 3\).*got shape \(5,\)"):
        paper.satisfied(np.zeros(5))
    with pytest.raises(TraceError, match="numeric"):
        paper.robustness(np.full((1000, 3), "a"))
    with pytest.raises(TraceError, match="rectangular"):
        paper.robustness([[1.0, 2.0, 3.0], [1.0]])
    with pytest.raises(TraceError, match=r"exactly tau = 100"):
        paper.flags(np.zeros((2, 99, 3)))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_rule_names_batch_signal_and_time(paper, bad):
    x = traces(4)
    x[2, 999, 2] = bad                  # theta, which the formula never reads, at the last step
    with pytest.raises(TraceError, match=r"batch index 2, signal 'theta', time step 999"):
        paper.robustness(x)
    with pytest.raises(TraceError, match=r"signal 'theta', time step 999"):
        paper.satisfied(x[2])
    with pytest.raises(TraceError, match=r"batch index 2, signal 'theta', time step 99"):
        paper.flags(x[:, 900:])
    huge = traces(2) / 6 * 1e308        # the sum overflows, yet every value is finite
    paper.robustness(huge)


def test_flags_of_simple_windows(paper):
    inside = np.tile([4.0, 4.0, 0.0], (100, 1))        # always in region 1, never in region 2
    w = np.stack([inside, inside])
    np.testing.assert_array_equal(paper.flags(w), [[0.5, -0.5]] * 2)
    np.testing.assert_array_equal(paper.flags(w[0], raw=True), [1.0, -np.inf])
    w2 = inside.copy()
    w2[37] = [4.0, 2.0, 0.0]                           # region 2 only at l = 37
    np.testing.assert_array_equal(paper.flags(w2, raw=True), [1.0, 38 / 100])
    assert paper.flags(w.astype(np.float32)).dtype == np.float32


def test_reward_formulas_and_no_overflow(paper):
    yes = np.tile([4.0, 4.0, 0.0], (100, 1))
    yes[50] = [4.0, 2.0, 0.0]
    no = np.zeros((100, 3))
    r = paper.reward(np.stack([yes, no]))
    np.testing.assert_array_equal(r, [-math.exp(-100.0), -1.0])
    eventually = stlc.loads("signal x\nspec F[0,5] G[0,2] x <= 1")
    assert eventually.kind == "F" and eventually.tau == 3
    w = np.array([[[0.0], [0.5], [1.0]], [[0.0], [2.0], [0.0]]], dtype=np.float32)
    for beta in (1.0, 100.0, 1000.0):
        got = eventually.reward(w, beta=beta)
        assert got.dtype == np.float32 and np.all(np.isfinite(got))
        np.testing.assert_array_equal(got, np.float32([1.0, math.exp(-beta)]))
    with pytest.raises(ValueError, match="beta"):
        paper.reward(w[:0], beta=-1.0)


def test_outside_the_fragment():
    spec = stlc.loads("signal p\nspec G[0,10] G[0,5] F[0,300] G[0,2] p > 2")   # M = 6·301 unrolled
    assert spec.kind is None and spec.tau is None and spec.subformulas is None
    with pytest.raises(SpecError, match="more than 512"):
        spec.flags(np.zeros((1, 4, 1)))
    with pytest.raises(SpecError, match="more than 512"):
        spec.flag_tracker(4)
    assert spec.robustness(np.zeros((318, 1))) == -2.0


def test_outside_the_fragment_as_written_the_flags_are_the_unrollings():
    spec = stlc.loads("signal p\nspec G[0,10] G[0,5] F[0,3] p > 2")
    assert (spec.kind, spec.tau, spec.M) == ("G", 9, 6) and spec.subformulas[1] == "F[1,4] p > 2"
    window = np.zeros((1, 9, 1))
    window[0, 4] = 3.0                                   # p > 2 at step 4 only: F[1,4] .. F[4,7] see it
    np.testing.assert_array_equal(spec.flags(window, raw=True)[0] > -np.inf, [False] + [True] * 4 + [False])
    assert spec.robustness(np.zeros((19, 1))) == -2.0


def test_until_spec_from_the_examples():
    spec = stlc.load(ROOT / "specs" / "dock_until.stl")
    x = np.zeros((2, 301, 3))
    x[:, :, 0], x[:, :, 1] = 4.5, 0.5
    assert spec.satisfied(x).all()
    x[1, 0] = [2.5, 2.5, 0.0]                          # in the keep-out square before docking
    np.testing.assert_array_equal(spec.satisfied(x), [True, False])
    assert spec.robustness(x)[1] < 0 < spec.robustness(x)[0]


def test_temperature_needs_torch(paper):
    with pytest.raises(ValueError, match="torch"):
        paper.robustness(traces(1), temperature=0.1)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "warm", None])
def test_a_temperature_that_is_not_finite_and_positive_is_refused(paper, bad):
    """T = 0 gave all-NaN and T < 0 a max for a min: refused before any work, numpy or torch."""
    torch = pytest.importorskip("torch")
    x = torch.from_numpy(traces(1))
    if bad is None:                     # None is "no temperature": the exact min/max
        assert paper.robustness(x, temperature=None).shape == (1,)
        return
    with pytest.raises(ValueError, match="temperature must be a finite number > 0"):
        paper.robustness(x, temperature=bad)
    with pytest.raises(ValueError, match="temperature must be a finite number > 0"):
        paper.robustness(traces(1), temperature=bad)


def test_a_path_given_as_text_and_text_given_as_a_path_are_named(tmp_path):
    """stlc.loads(path) and stlc.load(text): the error says which of the two was meant."""
    from stlc.errors import SpecSyntaxError, UsageError

    for path in (str(ROOT / "specs" / "two_wheeled_robot.stl"), "specs/two_wheeled_robot", "runs\\spec.STL"):
        with pytest.raises(SpecSyntaxError, match=re.escape("looks like a file path: stlc.load")):
            stlc.loads(path)
    with pytest.raises(UsageError, match=r"looks like spec text, not a path: use stlc.loads\(text\)"):
        stlc.load("signal x\nspec G[0,2] x <= 1")
    with pytest.raises(SpecSyntaxError) as caught:                # real text: no such hint
        stlc.loads("signal x\nspec G[0,2] x <=")
    assert "looks like a file path" not in str(caught.value)
    spec_file = tmp_path / "Robot.STL"
    spec_file.write_text("signal x\nspec G[0,2] x <= 1\n")
    from stlc.env.engine import as_compiled_spec

    assert as_compiled_spec(str(spec_file)).horizon == 2         # an upper-case suffix is a path too


@pytest.mark.parametrize("beta", ["100", True, None])
def test_reward_refuses_a_beta_that_is_not_a_number(paper, beta):
    windows = traces(2, steps=paper.tau)
    with pytest.raises(ValueError, match="beta must be a positive finite number"):
        paper.reward(windows, beta=beta)
    assert paper.reward(windows, beta=np.float32(100)).shape == (2,)


def test_flags_of_a_spec_outside_the_fragment_say_what_still_works():
    spec = stlc.loads("signal x\nspec (x <= 1) U[0,600] (x >= 2)")        # too large to unroll
    with pytest.raises(SpecError) as caught:
        spec.flags(np.zeros((1, 4, 1)))
    assert "`robustness` and `satisfied` evaluate it" in str(caught.value)
    assert float(spec.robustness(np.zeros((601, 1)))) == pytest.approx(-2.0)   # x >= 2 never holds
