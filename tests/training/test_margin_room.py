"""The start-of-run warning for a spec_margin with no room in the plant's box, against the plain
reading of one-signal predicates: ``x >= c`` holds somewhere in [lo, hi] iff hi ≥ c, and tightened
by m iff hi ≥ c + m; under a negation ``not (x >= c)`` asks x < c, tightened x < c − m."""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from hypothesis import assume, given, settings, strategies as st

import stlc
from stlc.config import TrainConfig
from stlc.training.margin_room import predicates_without_room, room_warning

values = st.floats(-5, 5, allow_nan=False).map(lambda v: round(v, 2))


def reference(op: str, negated: bool, c: float, lo: float, hi: float, m: float) -> bool:
    """Whether the predicate holds somewhere in [lo, hi] as written but nowhere with room m."""
    if op == ">=":
        room = (lambda r: lo < c - r) if negated else (lambda r: hi >= c + r)
    else:
        room = (lambda r: hi > c + r) if negated else (lambda r: lo <= c - r)
    return room(0.0) and not room(m)


@settings(max_examples=150, deadline=None)
@given(op=st.sampled_from([">=", "<="]), negated=st.booleans(), c=values, a=values, b=values,
       m=st.floats(0.01, 3).map(lambda v: round(v, 2)))
def test_a_predicate_is_named_exactly_when_the_margin_leaves_it_no_room(
        op: str, negated: bool, c: float, a: float, b: float, m: float) -> None:
    lo, hi = min(a, b), max(a, b)
    assume(hi - lo > 0.05)
    assume(all(abs(edge - t) > 1e-6 for edge in (lo, hi) for t in (c, c + m, c - m)))  # no ties
    predicate = f"x {op} {c}"
    spec = stlc.loads(f"signal x, y\nspec G[0,3] ({'not ' if negated else ''}({predicate}) and y >= -100)")
    box = spaces.Box(np.array([lo, -1.0]), np.array([hi, 1.0]), dtype=np.float64)
    named = [text for text, _, _ in predicates_without_room(spec, m, box)]
    assert len(named) == reference(op, negated, c, lo, hi, m)   # y >= -100 has room to spare
    assert all(text.startswith("x ") for text in named)


def test_unbounded_signals_and_no_margin_are_never_blamed() -> None:
    spec = stlc.loads("signal x, y\nspec G[0,3] (x >= 0.95 and y >= 0.95)")
    half_open = spaces.Box(np.array([-1.0, -1.0]), np.array([1.0, np.inf]), dtype=np.float64)
    assert [t for t, _, _ in predicates_without_room(spec, 0.1, half_open)] == ["x >= 0.95"]
    assert predicates_without_room(spec, 0.0, half_open) == []


def test_the_run_s_warning_names_the_predicate_and_what_is_lost() -> None:
    spec = stlc.loads("signal cos_th, sin_th\nspec G[0,3] (F[0,2] cos_th >= 0.95)")
    box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    raw = TrainConfig(spec_units="none", spec_margin=0.1)
    line = room_warning(spec, raw, box)
    assert line is not None and "cos_th >= 0.95 → cos_th >= 1.05 (cos_th ∈ [-1, 1])" in line
    assert "spec_margin = 0.1 (in the spec's units)" in line and "bonus" in line
    assert room_warning(spec, raw.replace(spec_margin=0.02), box) is None
    assert room_warning(spec, raw.replace(spec_margin=0.0), box) is None


def test_a_margin_in_spans_is_judged_in_the_spec_s_own_units() -> None:
    """spec_units: 3 % of cos_th's span over [−1, 1] is 0.06, beyond 1; 2 % (0.04) still fits."""
    spec = stlc.loads("signal cos_th, sin_th\nspec G[0,3] (F[0,2] cos_th >= 0.95)")
    box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    spans = TrainConfig(spec_units=[[-1, 1], [-1, 1]], spec_margin=0.03)
    line = room_warning(spec, spans, box)
    assert line is not None and "cos_th >= 0.95 → cos_th >= 1.01" in line
    assert "a fraction of each predicate's span (spec_units)" in line
    assert room_warning(spec, spans.replace(spec_margin=0.02), box) is None


def test_a_shared_formula_and_many_signals_cost_their_size() -> None:
    """b = a and a, c = b and b, …: 2^40 predicates as a tree, one as a DAG; and a predicate of one
    signal among twelve is judged on its own signal's bounds (corners included)."""
    lines = ["signal " + ", ".join(f"s{i}" for i in range(12)), "a0 = F[0,1] s3 >= 0.95"]
    lines += [f"a{i} = a{i - 1} and a{i - 1}" for i in range(1, 41)]
    spec = stlc.loads("\n".join([*lines, "spec G[0,5] a40", ""]))
    box = spaces.Box(-1.0, 1.0, shape=(12,), dtype=np.float32)
    assert predicates_without_room(spec, 0.1, box) == [("s3 >= 0.95", "s3 >= 1.05", "s3 ∈ [-1, 1]")]
    assert predicates_without_room(spec, 0.05, box) == []      # exactly 1.0 at the box's corner
