"""``obs_scale``: given > the plant's declared > the observation box > the spec's constants > 1."""
from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import given, settings, strategies as st

import stlc
from stlc.errors import UsageError
from stlc.training.obs_scaling import (
    as_json,
    derive_obs_scale,
    describe_obs_scale,
    parse_obs_scale_text,
    resolve_obs_scale,
    spec_constants,
)

SPEC = stlc.loads("signal a, b, c\nspec G[0,4] (2 * a + 1 <= 9 and a >= -2 and b > 3 and a - c <= 1)\n")


def box(low: list[float], high: list[float]) -> spaces.Box:
    return spaces.Box(np.array(low), np.array(high), dtype=np.float64)


def test_the_spec_s_constants_are_where_single_signal_predicates_change_truth() -> None:
    # a - c <= 1 reads two signals: it gives neither a threshold
    assert spec_constants(SPEC) == {0: {4.0, -2.0}, 1: {3.0}}


def test_each_signal_takes_the_first_source_that_has_its_size() -> None:
    shift, scale, origin = derive_obs_scale(box([0.0, -np.inf, -np.inf], [10.0, np.inf, np.inf]), SPEC)
    assert (shift, scale) == ([5.0, 3.0, 0.0], [5.0, 1.0, 1.0])
    assert origin == ["the observation box", "the spec (one constant)", "nothing (unbounded, in no predicate)"]
    shift, scale, _ = derive_obs_scale(box([-np.inf] * 3, [np.inf] * 3), SPEC)
    assert (shift[0], scale[0]) == (1.0, 3.0)   # thresholds −2 and 4 onto ±1


def test_a_huge_finite_bound_counts_as_unbounded() -> None:
    big = float(np.finfo(np.float32).max)
    _shift, scale, origin = derive_obs_scale(box([-big] * 3, [big] * 3), SPEC)
    assert origin[0] == "the spec's constants" and scale[0] == 3.0


def test_resolution_order() -> None:
    whole = box([0.0] * 3, [2.0] * 3)
    declared = ([2.5, 2.5, 0.0], 1.0)
    assert resolve_obs_scale("0;2", declared, whole, SPEC) == ((0.0, 2.0), "given (obs_scale)")
    assert resolve_obs_scale("1,2,3;4,5,6", None, whole, SPEC)[0] == ([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    assert resolve_obs_scale("none", declared, whole, SPEC)[0] is None
    assert resolve_obs_scale("auto", declared, whole, SPEC)[0] == declared
    assert resolve_obs_scale("plant", declared, whole, SPEC)[0] == declared
    assert resolve_obs_scale("plant", None, whole, SPEC)[0] is None
    assert resolve_obs_scale("auto", None, whole, SPEC)[0] == ([1.0] * 3, [1.0] * 3)


@pytest.mark.parametrize("text", ["", "1", "a;b", "1;2;3", "0;0", "nan;1", "1,2;"])
def test_a_bad_setting_names_the_field_and_the_forms(text: str) -> None:
    with pytest.raises(UsageError, match="obs_scale"):
        parse_obs_scale_text(text)


def test_the_start_of_run_line_says_what_and_how_to_change_it() -> None:
    line = describe_obs_scale(([0.0, 1e5], [1.0, 1e4]), "derived", ["x", "v"])
    assert "x: shift 0, scale 1; v: shift 1e+05, scale 1e+04" in line and "--obs-scale" in line
    assert line.startswith("warning: the scale of v is far from 1")
    assert "unscaled" in describe_obs_scale(None, "given (obs_scale)", ["x"])
    assert as_json(([2.5, 2.5, 0.0], 1.0)) == [[2.5, 2.5, 0.0], 1.0] and as_json(None) is None


finite = st.floats(-1e5, 1e5, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite).filter(lambda p: abs(p[0] - p[1]) > 1e-3), min_size=3, max_size=3))
def test_a_derived_scaling_maps_the_finite_box_onto_minus_one_one(bounds: list[tuple[float, float]]) -> None:
    low = np.array([min(p) for p in bounds])
    high = np.array([max(p) for p in bounds])
    shift, scale, _ = derive_obs_scale(box(list(low), list(high)), SPEC)
    for x in (low, high, (low + high) / 2):
        z = (x - np.array(shift)) / np.array(scale)
        assert np.all(np.abs(z) <= 1 + 1e-9)
    np.testing.assert_allclose((low - shift) / np.array(scale), -1.0, atol=1e-9)
    np.testing.assert_allclose((high - shift) / np.array(scale), 1.0, atol=1e-9)
