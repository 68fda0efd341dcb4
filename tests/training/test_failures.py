"""``stlc eval``'s failure report against the reference semantics: for each failing path, the first
window that breaks φ (G-type; F-type: the window nearest to holding it), the sub-formulae that do
not hold there and −ρ of each, on hypothesis-generated fragment specs and paths."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from hypothesis import given

import stlc
from stlc.compile.api import compile_spec
from stlc.syntax.ast import Eventually, interval_bounds
from stlc.training.failures import explain_failures

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`
from reference import semantics as ref
from reference.strategies import REFERENCE, cases, checked_spec


def reference_late(sub, trace, t) -> int | None:
    """For F[ts,te] ϕ: the steps after t + te until ϕ next holds (None: never, or a G)."""
    if not isinstance(sub, Eventually):
        return None
    end = t + interval_bounds(sub.interval)[1]
    return next((k - end for k in range(end + 1, len(trace)) if ref.sat(sub.operand, trace, k)), None)


def reference_misses(frag, trace) -> list[tuple[int, int, float, int | None]]:
    starts = range(frag.outer_end + 1)
    if frag.kind == "G":
        t = next(t for t in starts if not ref.sat(frag.inner, trace, t))
    else:
        rhos = [ref.rho(frag.inner, trace, t) for t in starts]
        t = rhos.index(max(rhos))
    return [(t, i, max(-ref.rho(sub, trace, t), 0.0), reference_late(sub, trace, t))
            for i, sub in enumerate(frag.subformulas) if not ref.sat(sub, trace, t)]


@REFERENCE
@given(case=cases(fragment=True, extra=6))
def test_the_report_names_the_reference_s_first_failing_window_and_misses(case):
    spec = compile_spec(checked_spec(case.formula, case.signals, case.fragment))
    paths = [np.asarray(tr, dtype=np.float64) for tr in case.traces]
    success = [bool(ref.sat(case.formula, tr, 0)) for tr in case.traces]
    report = explain_failures(spec, paths, success)
    assert report.failed == success.count(False)
    want = [(j, t, i, by, late) for j, tr in enumerate(case.traces) if not success[j]
            for t, i, by, late in reference_misses(case.fragment, tr)]
    got = [(m.episode, m.t, m.subformula, m.by, m.late) for m in report.misses]
    assert [g[:3] + g[4:] for g in got] == [w[:3] + w[4:] for w in want]
    np.testing.assert_allclose([g[3] for g in got], [w[3] for w in want], rtol=1e-12, atol=1e-12)


def test_the_lines_say_which_sub_formula_missed_and_by_how_much():
    import stlc

    spec = stlc.loads("signal x, y\nspec G[0,3] (F[0,1] x >= 1 and F[0,1] y >= 1)")
    near = np.array([[1, 1], [0.98, 1], [0.9, 1], [1, 1], [1, 1]], dtype=float)   # x short by 0.02
    late = np.array([[1, 1], [1, 0], [1, 0], [1, 0], [1, 1]], dtype=float)        # y not at all
    fine = np.ones((5, 2))
    report = explain_failures(spec, [near, late, fine], [False, False, True])
    lines = report.lines()
    assert lines[0].startswith("why 2 episode(s) failed")
    assert lines[1] == ("  φ_1 = F[0,1] x >= 1: 1 of 2, missed by 0.02 – 0.02 (median 0.02); "
                        "held again 1 – 1 steps late (median 1)")
    assert lines[2] == ("  φ_2 = F[0,1] y >= 1: 1 of 2, missed by 1 – 1 (median 1); "
                        "held again 2 – 2 steps late (median 2)")
    assert explain_failures(spec, [fine], [True]).lines() == []


def test_paths_the_plant_cut_short_are_counted_apart_and_said_to_count_as_failures() -> None:
    """A plant that ends its episode (MountainCar at its goal) leaves a path shorter than T + 1:
    there is no first failing window to blame, and the line says why the success rate is 0."""
    spec = stlc.loads("signal x\nspec G[0,4] (F[0,1] x >= 1)")
    whole_fail = np.array([[1.0], [0.0], [0.0], [0.0], [1.0], [1.0]])
    cut = np.array([[1.0], [1.0]])
    report = explain_failures(spec, [whole_fail, cut, cut], [False, False, False])
    assert (report.failed, report.ended_early) == (1, 2)
    assert [m.episode for m in report.misses] == [0]
    assert report.lines()[0].startswith("2 episode(s) ended before the spec's horizon")
    assert "counted as failures" in report.lines()[0]
