"""Where a one-signal predicate changes truth (stlc.check.crossings): hand cases and a scan."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

import stlc
from stlc.check.crossings import crossings
from stlc.training.obs_scaling import spec_constants
from stlc.training.spec_units import thresholds

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from reference import semantics as ref
from reference.strategies import REFERENCE, predicates


def _predicate(text: str):
    return stlc.loads(f"signal x, y\nspec G[0,0] ({text})").checked.formula.operand


@pytest.mark.parametrize(("text", "want"), [
    ("x >= 2", [2.0]),
    ("2 * x + 1 <= 9", [4.0]),
    ("abs(x - 14) <= 0.25", [13.75, 14.25]),          # a region's edges, not the constant 14
    ("abs(x) <= 0.1", [-0.1, 0.1]),
    ("abs(abs(x - 1) - 2) <= 0.5", [-1.5, -0.5, 2.5, 3.5]),
    ("-x / 2 > 1", [-2.0]),
])
def test_hand_cases(text, want):
    assert crossings(_predicate(text)) == (0, want)


@pytest.mark.parametrize("text", ["x * x <= 4", "x * x * x <= -0.5", "1 / x <= 2", "x + y <= 1", "abs(x) >= -1",
                                  "1 <= 2"])
def test_no_single_signal_affine_crossing(text):
    assert crossings(_predicate(text)) is None


def test_the_scaling_and_the_units_read_the_same_crossings():
    spec = stlc.loads("signal px, v\nspec G[0,5] (abs(px - 14) <= 0.25 and abs(v) <= 1)")
    assert spec_constants(spec) == {0: {13.75, 14.25}, 1: {-1.0, 1.0}}
    assert thresholds(spec) == [(0, 13.75), (0, 14.25), (1, -1.0), (1, 1.0)]


@settings(REFERENCE, max_examples=min(REFERENCE.max_examples, 200))
@given(p=predicates(1))
def test_every_truth_change_on_a_fine_scan_is_a_crossing(p):
    found = crossings(p)
    grid = np.linspace(-8, 8, 3201)                      # step 0.005
    truth = np.array([ref.rho(p, [[float(x)]], 0) >= 0 for x in grid])
    flips = grid[1:][truth[1:] != truth[:-1]]
    if found is None:
        return                                            # not piecewise affine: nothing promised
    assert found[0] == 0
    for x in flips:
        assert min(abs(x - c) for c in found[1]) <= 0.006, (x, found)
