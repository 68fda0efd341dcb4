"""FlagTracker: the online flags equal CompiledSpec.flags on every window of random streams."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import stlc
from stlc.compile import gates, tracker as tracker_module
from stlc.errors import TraceError

ROOT = Path(__file__).parents[2]
SPECS = [
    "signal x, y\nspec G[0,20] (F[0,4] x <= 0.5 and G[1,3] y > 0.25)",
    "signal x, y\nspec F[0,9] (G[2,2] (x >= 0 and y < 0.5) or F[0,6] not (x < 0.5))",
    "signal x, y\nspec G[0,7] (F[3,5] x + y <= 0.75 or (G[0,1] true and F[0,3] abs(x - y) > 0.5))",
    "signal x, y\nspec G[0,3] (G[0,0] not (x <= 0.5) or F[0,2] y >= 0.5)",
]
VALUES = st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0])          # ties on the thresholds


def windows(stream: np.ndarray, tau: int, k: int) -> np.ndarray:
    """x^τ after k updates: the window of Definition 1, padded with x0 on the left."""
    padded = np.concatenate([np.repeat(stream[:, :1], tau - 1, axis=1), stream], axis=1)
    return padded[:, k:k + tau]


MODES = {"combined": {}, "transition": {"MAX_TRANSITION_ENTRIES": 0},
         "gates": {"MAX_TRANSITION_ENTRIES": 0, "MAX_TABLE_BITS": 0}}


@pytest.mark.parametrize("mode", sorted(MODES))
@pytest.mark.parametrize("text", SPECS)
@settings(max_examples=20, deadline=None)
@given(data=st.data())
def test_tracker_equals_flags_on_random_streams(text, mode, data):
    """Every table strategy: the one-lookup transition table, the noevent + d-update
    tables, and counting gates (what specs with more than 16 predicates use)."""
    spec = stlc.loads(text)
    with pytest.MonkeyPatch.context() as mp:
        for name, value in MODES[mode].items():
            mp.setattr(gates if name == "MAX_TABLE_BITS" else tracker_module, name, value)
        tracker = spec.flag_tracker(data.draw(st.integers(1, 4)))
    check_stream(spec, tracker, data)


def check_stream(spec, tracker, data) -> None:
    N = tracker.batch_size
    steps = data.draw(st.integers(1, 3 * spec.tau))
    stream = np.array(data.draw(st.lists(st.lists(st.lists(VALUES, min_size=2, max_size=2),
                                                  min_size=steps, max_size=steps),
                                         min_size=N, max_size=N)))
    got = tracker.reset(stream[:, 0])
    for k in range(steps):
        if k:
            got = tracker.update(stream[:, k])
        w = windows(stream, spec.tau, k)
        np.testing.assert_array_equal(got, spec.flags(w))
        np.testing.assert_array_equal(tracker.flags(raw=True), spec.flags(w, raw=True))
        np.testing.assert_array_equal(tracker.reward(3.0), spec.reward(w, beta=3.0))
        yes = -np.exp(-1.0) if spec.kind == "G" else 1.0
        np.testing.assert_array_equal(tracker.satisfied(), spec.reward(w, beta=1.0) == yes)


def test_paper_spec_long_stream_and_out_buffer():
    spec = stlc.load(ROOT / "specs" / "two_wheeled_robot.stl")
    rng = np.random.default_rng(0)
    stream = rng.choice([1.0, 3.75, 4.5, 5.0, 2.0], size=(6, 350, 3))
    tracker = spec.flag_tracker(6, dtype=np.float32)
    out = np.empty((6, 2), np.float32)
    assert tracker._combined
    assert tracker.reset(stream[:, 0], out=out) is out
    for k in range(1, 350):
        got = tracker.update(stream[:, k], out=out)
        assert got is out and got.dtype == np.float32
        np.testing.assert_array_equal(got, spec.flags(windows(stream, 100, k)).astype(np.float32))


def test_masked_reset_restarts_only_some_rows():
    spec = stlc.loads(SPECS[0])
    rng = np.random.default_rng(1)
    a, b = rng.random((3, 40, 2)), rng.random((3, 40, 2))
    tracker, fresh = spec.flag_tracker(3), spec.flag_tracker(3)
    tracker.reset(a[:, 0])
    for k in range(1, 40):
        tracker.update(a[:, k])
    mask = np.array([False, True, False])
    x0 = np.where(mask[:, None], b[:, 0], a[:, 0])
    f = tracker.reset(x0, mask=mask)
    expect = fresh.reset(b[:, 0])
    np.testing.assert_array_equal(f[1], expect[1])
    np.testing.assert_array_equal(f[[0, 2]], spec.flags(windows(a, spec.tau, 39))[[0, 2]])
    tracker.reset_where(mask, b[mask, 0])                  # the compact form: one row per True
    np.testing.assert_array_equal(tracker.update(b[:, 1])[1], fresh.update(b[:, 1])[1])


def test_state_errors():
    spec = stlc.loads(SPECS[0])
    tracker = spec.flag_tracker(2)
    with pytest.raises(TraceError, match=r"expected states of shape \(2, 2\).*got \(2, 3\)"):
        tracker.reset(np.zeros((2, 3)))
    bad = np.zeros((2, 2))
    bad[1, 1] = np.nan
    with pytest.raises(TraceError, match=r"batch index 1, signal 'y'"):
        tracker.update(bad)
    with pytest.raises(ValueError, match="batch_size"):
        spec.flag_tracker(0)


def test_many_subformulas_and_predicates_use_counting_gates():
    """17 sub-formulas over 18 predicates: beyond the 16-bit truth tables."""
    parts = [f"F[0,{i % 3}] x <= {i / 4}" for i in range(16)] + ["G[0,2] (x > 1 or y < 0.5 or y > 3)"]
    spec = stlc.loads("signal x, y\nspec G[0,5] (" + " and ".join(parts) + ")")
    assert spec.M == 17
    tracker = spec.flag_tracker(3)
    assert tracker._sat_table is None and tracker._state.table is None
    rng = np.random.default_rng(5)
    stream = rng.choice([0.0, 0.5, 1.0, 2.0, 3.5], size=(3, 12, 2))
    got = tracker.reset(stream[:, 0])
    for k in range(12):
        if k:
            got = tracker.update(stream[:, k])
        w = windows(stream, spec.tau, k)
        np.testing.assert_array_equal(got, spec.flags(w))
        np.testing.assert_array_equal(tracker.reward(), spec.reward(w))


@pytest.mark.parametrize("gather_table", [True, False])
def test_more_than_63_subformulas_keep_every_flag(gather_table):
    """M = 80 (an unrolled F over G): the sub-formulae past the 63rd once lost their "holds" bit
    (2**i overflowed int64), so a window met only late in F[0,39] was judged unmet."""
    spec = stlc.loads("signal x, y\nspec G[0,50] F[0,39] (G[0,1] x >= 0.5 or G[0,1] not y >= 0.5)")
    assert spec.M == 80
    with pytest.MonkeyPatch.context() as mp:
        if not gather_table:
            mp.setattr(tracker_module, "GATHER_TABLE_ENTRIES", 0)
        tracker = spec.flag_tracker(2)
    assert (tracker._gathers is not None) == gather_table
    k_steps = 130
    stream = np.ones((2, k_steps, 2))                       # y = 1: the ¬ part never holds
    stream[:, :, 0] = 0.0
    for start in (3, 50, 97):
        stream[0, start:start + 2, 0] = 1.0                  # row 0: a visit of two steps, now and then
    stream[1, ::5, 1] = 0.0                                  # row 1: ¬y for one step at a time only
    got = tracker.reset(stream[:, 0])
    verdicts = set()
    for k in range(k_steps):
        if k:
            got = tracker.update(stream[:, k])
        w = windows(stream, spec.tau, k)
        np.testing.assert_array_equal(got, spec.flags(w))
        np.testing.assert_array_equal(tracker.reward(), spec.reward(w))
        np.testing.assert_array_equal(tracker.satisfied(), spec.reward(w, beta=1.0) == -np.exp(-1.0))
        verdicts.update(tracker.satisfied().tolist())
    assert verdicts == {True, False}
