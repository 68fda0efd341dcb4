"""The numpy kernels against naive definitions: windows (every algorithm) and bounded until.

The until tests check the derivation in kernels_numpy's docstring step by step: the
clamp composition law, idempotency, and the [a,b] → [0,b-a] decomposition, each against
the definition in DESIGN.md.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from stlc.compile import kernels_numpy as k

SETTINGS = settings(max_examples=60, deadline=None)
POOL = st.sampled_from([-2.0, -1.0, 0.0, 0.5, 1.0, 3.0])


def naive_window(op, x: np.ndarray, w: int) -> np.ndarray:
    return np.array([op.reduce(x[j:j + w]) for j in range(len(x) - w + 1)])


def naive_until(p: np.ndarray, q: np.ndarray, a: int, b: int, n: int, boolean: bool = False):
    """DESIGN.md: max over t' in [t+a, t+b] of min(q(t'), min over [t, t'-1] of p)."""
    lo, hi = (np.logical_and, np.logical_or) if boolean else (np.minimum, np.maximum)
    out = []
    for t in range(n):
        best = False if boolean else -np.inf
        for s in range(t + a, t + b + 1):
            before = lo.reduce(p[t:s]) if s > t else (True if boolean else np.inf)
            best = hi(best, lo(q[s], before))
        out.append(best)
    return np.array(out)


def run_sliding(op, x, w, rows=1, L=None):
    L = L or len(x)
    m = (rows - 1) * L + L - w + 1
    out, t1, t2 = (np.zeros(rows * L, x.dtype) for _ in range(3))
    return k.sliding(op, out, x, 0, m, w, t1, t2, L)[:m]


@SETTINGS
@given(data=st.lists(POOL, min_size=1, max_size=40), w=st.integers(1, 40),
       op=st.sampled_from([np.minimum, np.maximum]))
def test_sliding_matches_naive(data, w, op):
    x = np.array(data)
    if w > len(x):
        w = len(x)
    np.testing.assert_array_equal(run_sliding(op, x, w), naive_window(op, x, w))


@pytest.mark.parametrize("w", [1, 2, 3, 4, 5, 7, 8, 9, 16, 31, 64, 100])
@pytest.mark.parametrize("algorithm", ["doubling", "van_herk"])
def test_both_window_algorithms_on_flat_rows(monkeypatch, w, algorithm):
    """Several rows in one flat buffer: each row's valid steps are exact, whatever w."""
    monkeypatch.setattr(k, "VAN_HERK_MIN_WINDOW", 1 if algorithm == "van_herk" else 1 << 30)
    rng = np.random.default_rng(w)
    rows, L = 5, 120
    x = rng.integers(-5, 5, rows * L).astype(np.float64)
    got = run_sliding(np.minimum, x, w, rows, L)
    for r in range(rows):
        row = x[r * L:(r + 1) * L]
        np.testing.assert_array_equal(got[r * L:r * L + L - w + 1], naive_window(np.minimum, row, w))


def test_one_step_per_row_is_a_reduction():
    """G[0,w-1] at t = 0 only: one reduce per row, read through a strided signal view."""
    rng = np.random.default_rng(1)
    trace = rng.random((4, 50, 3))
    sig = trace.reshape(-1)[1::3]                   # signal 1 of every row, stride 3
    out = np.zeros(4 * 50)
    m = 3 * 50 + 1
    k.sliding(np.maximum, out, sig, 7, m, 20, np.zeros(200), np.zeros(200), 50)
    np.testing.assert_array_equal(out[:m:50], trace[:, 7:27, 1].max(axis=1))


@pytest.mark.parametrize("op", [np.logical_and, np.logical_or])
@pytest.mark.parametrize("algorithm", ["doubling", "van_herk"])
def test_boolean_windows(monkeypatch, op, algorithm):
    monkeypatch.setattr(k, "VAN_HERK_MIN_WINDOW", 1 if algorithm == "van_herk" else 1 << 30)
    x = np.random.default_rng(2).random(200) > 0.3
    for w in (1, 2, 5, 13, 50):
        np.testing.assert_array_equal(run_sliding(op, x, w), naive_window(op, x, w))


# --------------------------------------------------------------------------- until
def clamp(A, B):
    return lambda v: np.maximum(A, np.minimum(B, v))


@given(vals=st.lists(POOL, min_size=5, max_size=5))
def test_clamp_composition_law_and_idempotency(vals):
    """(A1,B1)∘(A2,B2) = (max(A1, min(B1,A2)), min(B1,B2)); every clamp f has f∘f = f."""
    A1, B1, A2, B2, v = vals
    f, g = clamp(A1, B1), clamp(A2, B2)
    h = clamp(max(A1, min(B1, A2)), min(B1, B2))
    assert f(g(v)) == h(v)
    assert f(f(v)) == f(v) and h(h(v)) == h(v)


@given(p=st.lists(POOL, min_size=8, max_size=8), q=st.lists(POOL, min_size=8, max_size=8),
       w=st.integers(0, 6))
def test_until_is_a_composition_of_steps(p, q, w):
    """(p U[0,w] q)(0) = f_0∘…∘f_{w-1}(q_w) with f_t(v) = max(q_t, min(p_t, v))."""
    p, q = np.array(p), np.array(q)
    v = q[w]
    for t in range(w - 1, -1, -1):
        v = clamp(q[t], p[t])(v)
    assert v == naive_until(p, q, 0, w, 1)[0]


@given(p=st.lists(POOL, min_size=14, max_size=14), q=st.lists(POOL, min_size=14, max_size=14),
       a=st.integers(0, 5), extra=st.integers(0, 5))
def test_until_interval_decomposition(p, q, a, extra):
    """p U[a,b] q (t) = min(min_{[t,t+a-1]} p, (p U[0,b-a] q)(t+a))."""
    p, q = np.array(p), np.array(q)
    b = a + extra
    n = len(p) - b
    direct = naive_until(p, q, a, b, n)
    gp = naive_window(np.minimum, p, a)[:n] if a else np.full(n, np.inf)
    shifted = naive_until(p[a:], q[a:], 0, b - a, n)
    np.testing.assert_array_equal(direct, np.minimum(gp, shifted))


def run_until(p, q, a, b, n, rows=1, L=None, boolean=False):
    L = L or (n + b)
    m = (rows - 1) * L + n
    lo, hi = (np.logical_and, np.logical_or) if boolean else (np.minimum, np.maximum)
    out = np.zeros(rows * L, p.dtype if hasattr(p, "dtype") else q.dtype)
    scratch = [np.zeros(rows * L + b, out.dtype) for _ in range(5)]
    return k.until(lo, hi, out, p, 0, q, a, m, a, b, scratch, L)[:m]


@settings(max_examples=150, deadline=None)
@given(p=st.lists(POOL, min_size=30, max_size=30), q=st.lists(POOL, min_size=30, max_size=30),
       a=st.integers(0, 8), extra=st.integers(0, 12), boolean=st.booleans())
def test_until_kernel_matches_definition(p, q, a, extra, boolean):
    b = max(1, a + extra)
    p, q = np.array(p), np.array(q)
    if boolean:
        p, q = p > 0, q > 0.25
    n = len(p) - b
    np.testing.assert_array_equal(run_until(p, q, a, b, n, boolean=boolean),
                                  naive_until(p, q, a, b, n, boolean))


def test_until_kernel_on_flat_rows_and_constant_operands():
    rng = np.random.default_rng(3)
    rows, L, a, b = 4, 60, 3, 17
    p, q = rng.integers(-3, 3, rows * L).astype(float), rng.integers(-3, 3, rows * L).astype(float)
    n = L - b
    got = run_until(p, q, a, b, n, rows, L)
    for r in range(rows):
        s = slice(r * L, (r + 1) * L)
        np.testing.assert_array_equal(got[r * L:r * L + n], naive_until(p[s], q[s], a, b, n))
    qc = run_until(p[:L], 0.5, a, b, n)                     # a constant q is broadcast
    np.testing.assert_array_equal(qc, naive_until(p[:L], np.full(L, 0.5), a, b, n))
