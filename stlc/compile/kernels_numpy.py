"""Array kernels of the numpy backend: windowed min/max and bounded until.

Self-contained (imports only numpy): the code generator embeds this source in
every emitted module, so the emitted evaluators run exactly this code.

**Flat layout.**  A chunk of ``rows`` traces of ``L`` steps is one flat buffer,
step j of row r at ``r*L + j``.  An op computing ``n`` steps per row fills the
first ``m = (rows-1)*L + n`` entries; entries ``r*L + j`` with ``j >= n`` hold
garbage that no op ever reads at a valid position.  A time shift is then a 1-D
slice ``buf[k:k+m]``: numpy runs those ~3x faster than 2-D strided slices.

**Windows.**  ``sliding`` computes ``out[j] = op(src[off+j : off+j+w])`` in
O(m) per level: log-step doubling (``ceil(log2 w)`` SIMD passes) for windows up
to :data:`VAN_HERK_MIN_WINDOW`, van Herk/Gil-Werman beyond (block prefix and
suffix ``op.accumulate`` plus one combining pass: O(m) whatever ``w``).  Both are
exact: min/max only select.  numpy's ``accumulate`` is a sequential loop (about
4 ns per element here, against 0.35 ns for a vectorised pass), so van Herk only
wins for windows of millions of steps; a window computing one step per row is a
plain ``op.reduce``.

**Until.**  One step of ``p U[0,w] q`` is ``f_t(v) = max(q_t, min(p_t, v))``;
these clamps compose in closed form, ``(A1,B1)∘(A2,B2) = (max(A1, min(B1,A2)),
min(B1,B2))``, and every composite is idempotent (``f∘f = f``), so a window of
``w`` steps is two overlapping power-of-two blocks, built by doubling:
``(p U[0,w] q)(t) = (f_t∘…∘f_{t+w-1})(q_{t+w})``, and
``(p U[a,b] q)(t) = min(min_{s∈[t,t+a-1]} p(s), (p U[0,b-a] q)(t+a))``.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import as_strided

#: windows at least this long use van Herk (O(1) passes) instead of doubling.
VAN_HERK_MIN_WINDOW = 1 << 22

Array = np.ndarray


class NonFinite(ArithmeticError):
    """A predicate side is NaN/inf at a step the formula needs (the driver names the predicate)."""

    def __init__(self, check: int, row: int, time: int, value: float) -> None:
        super().__init__(check, row, time, value)
        self.check, self.row, self.time, self.value = check, row, time, value


def finite(v: Array, L: int, width: int, check: int, start: int) -> None:
    """Raise :class:`NonFinite` at the first NaN/inf of ``v`` (flat, ``width`` valid steps per row
    from time ``start``); one sum when all is well, garbage columns never reported."""
    if math.isfinite(float(np.add.reduce(v))):
        return
    bad = np.flatnonzero(~np.isfinite(v))
    bad = bad[bad % L < width]
    if bad.size:
        p = int(bad[0])
        raise NonFinite(check, p // L, start + p % L, float(v[p]))


def _rows(m: int, L: int) -> tuple[int, int]:
    """(rows, steps per row) of a flat extent ``m = (rows-1)*L + n``, 1 <= n <= L."""
    rows = (m - 1) // L + 1
    return rows, m - (rows - 1) * L


def sliding(op: Any, out: Array, src: Array, off: int, m: int, w: int,
            t1: Array, t2: Array, L: int) -> Array:
    """``out[j] = op.reduce(src[off+j : off+j+w])`` for ``j < m`` (op: a min/max ufunc).

    ``t1``/``t2`` are scratch buffers at least ``m + w`` long.

    >>> x = np.array([3., 1., 4., 1., 5., 9., 2., 6.])
    >>> o, a, b = np.empty(8), np.empty(8), np.empty(8)
    >>> sliding(np.maximum, o, x, 0, 6, 3, a, b, 8)[:6]
    array([4., 4., 5., 9., 9., 9.])
    """
    if w == 1:
        np.copyto(out[:m], src[off:off + m])
    elif _rows(m, L)[1] == 1:
        op.reduce(_row_windows(src, off, w, _rows(m, L)[0], L), axis=1, out=out[:m:L])
    elif w >= VAN_HERK_MIN_WINDOW:
        _van_herk(op, out, src[off:off + m + w - 1], m, w, t1, t2)
    else:
        _doubling(op, out, src[off:off + m + w - 1], m, w, t1, t2)
    return out


def _row_windows(src: Array, off: int, w: int, rows: int, L: int) -> Array:
    """The (rows, w) view of steps [off, off+w) of every row (as_strided only if short)."""
    if src.shape[0] >= rows * L:
        return src[:rows * L].reshape(rows, L)[:, off:off + w]
    base = src[off:]
    return as_strided(base, shape=(rows, w), strides=(L * base.strides[0], base.strides[0]))


def _doubling(op: Any, out: Array, x: Array, m: int, w: int, t1: Array, t2: Array) -> None:
    """Window ``w`` by doubling: widths 1, 2, 4, …, W < w, then two overlapping W-blocks."""
    cur, size, width = x, x.shape[0], 1
    bufs, k = (t1, t2), 0
    while 2 * width < w:
        size -= width
        nxt = bufs[k][:size]
        op(cur[:size], cur[width:width + size], out=nxt)
        cur, width, k = nxt, 2 * width, 1 - k
    shift = w - width
    op(cur[:m], cur[shift:shift + m], out=out[:m])


def _van_herk(op: Any, out: Array, x: Array, m: int, w: int, pre: Array, suf: Array) -> None:
    """Window ``w`` by van Herk/Gil-Werman: block prefix/suffix scans, one combine."""
    total = x.shape[0]
    nb = total // w
    full = nb * w
    op.accumulate(x[:full].reshape(nb, w), axis=1, out=pre[:full].reshape(nb, w))
    if total > full:
        op.accumulate(x[full:total], out=pre[full:total])
    rev = x[:full].reshape(nb, w)[:, ::-1]
    op.accumulate(rev, axis=1, out=suf[:full].reshape(nb, w)[:, ::-1])
    op(suf[:m], pre[w - 1:w - 1 + m], out=out[:m])


def until(vmin: Any, vmax: Any, out: Array, p: Any, po: int, q: Any, qo: int,
          m: int, a: int, b: int, s: Sequence[Array], L: int) -> Array:
    """``out[j] = (p U[a,b] q)`` at the step stored at ``p[po+j]``, for ``j < m``, b >= 1.

    ``qo`` is the offset in ``q`` of the step ``a`` later; ``vmin``/``vmax`` are
    ``np.minimum``/``np.maximum`` (robustness) or ``np.logical_and``/``logical_or``;
    ``s`` holds five scratch buffers at least ``m + b`` long.  A constant operand
    (rare: folding removes ±inf) is broadcast first.
    """
    if np.ndim(p) == 0:
        p, po = np.full(m + b, p, dtype=out.dtype), 0
    if np.ndim(q) == 0:
        q, qo = np.full(m + b, q, dtype=out.dtype), 0
    A1, B1, _, _, tmp = s
    w = b - a
    if w == 0:
        u = q[qo:qo + m]
    else:
        _until_window(vmin, vmax, out, p[po + a:], q[qo:], m, w, s)
        u = out[:m]
    if a > 0:
        sliding(vmin, tmp, p, po, m, a, A1, B1, L)
        vmin(tmp[:m], u, out=out[:m])
    return out


def _until_window(vmin: Any, vmax: Any, out: Array, P: Array, Q: Array, m: int, w: int,
                  s: Sequence[Array]) -> None:
    """``out[j] = (f_j ∘ … ∘ f_{j+w-1})(Q[j+w])`` with ``f_t = (Q[t], P[t])``, w >= 1."""
    A1, B1, A2, B2, tmp = s
    A, B = Q, P
    size, width = m + w - 1, 1
    spare = ((A1, B1), (A2, B2))
    k = 0
    while 2 * width < w:
        size -= width
        An, Bn = spare[k][0][:size], spare[k][1][:size]
        _compose(vmin, vmax, A, B, width, size, An, Bn, tmp)
        A, B, width, k = An, Bn, 2 * width, 1 - k
    An, Bn = spare[k][0][:m], spare[k][1][:m]
    _compose(vmin, vmax, A, B, w - width, m, An, Bn, tmp)
    vmin(Bn, Q[w:w + m], out=tmp[:m])
    vmax(An, tmp[:m], out=out[:m])


def _compose(vmin: Any, vmax: Any, A: Array, B: Array, shift: int, size: int,
             An: Array, Bn: Array, tmp: Array) -> None:
    """(A,B)[j] ∘ (A,B)[j+shift] for j < size: the clamp composition, three passes."""
    vmin(B[:size], A[shift:shift + size], out=tmp[:size])
    vmax(A[:size], tmp[:size], out=An)
    vmin(B[:size], B[shift:shift + size], out=Bn)
