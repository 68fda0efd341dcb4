"""Torch kernels: the numpy kernels' algorithms on (batch, time) tensors, differentiable.

Self-contained (imports only torch): emitted modules embed this source when torch
is importable.  Exact mode only selects (min/max), so ρ is piecewise linear in the
trace and autograd sends each gradient to the selected element: windows use
log-step doubling (van Herk with ``cummax`` for huge ones), until the clamp
composition documented in :mod:`stlc.compile.kernels_numpy`.  With gradients on,
two small autograd functions keep the backward pass cheap: :class:`_Pick` (min/max
of two tensors, one saved mask) and :class:`_Window` (a window that tracks the
selected step, one ``scatter_add``); on ties the first operand / earliest step wins.

Smooth mode (``T`` = temperature, robustness only): every min/max becomes
``∓T·logsumexp(∓x/T)`` (windows through ``unfold``, O(n·w) memory), until
``softmax_k softmin(q(t+k), softmin_{j<k} p(t+j))`` through ``logcumsumexp``.
It converges to the exact value as ``T → 0`` and is smooth everywhere.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import torch

VAN_HERK_MIN_WINDOW = 1 << 22
#: on CPU, batches run in row blocks of about this many bytes per signal (cache-sized)
CHUNK_BYTES = 1 << 19
Tensor = torch.Tensor


def _like(v: Any, ref: Tensor) -> Tensor:
    return v if torch.is_tensor(v) else torch.full_like(ref, float(v))


def _apply(function: type[torch.autograd.Function], *args: Any) -> Tensor:
    """``function.apply(*args)``, typed: torch leaves ``Function.apply`` unannotated."""
    out: Tensor = function.apply(*args)  # type: ignore[no-untyped-call]
    return out


class _Pick(torch.autograd.Function):
    """Exact min/max of two tensors whose backward routes the gradient by one saved mask.

    torch.minimum's own backward splits ties (eq/div/masked_fill) and costs ~10x the
    forward pass; a tie here sends the whole gradient to the first operand (a valid
    subgradient; on tie-free inputs both agree).
    """

    @staticmethod
    def forward(ctx: Any, a: Tensor, b: Tensor, high: bool) -> Tensor:
        first = a >= b if high else a <= b
        ctx.save_for_backward(first)
        return torch.maximum(a, b) if high else torch.minimum(a, b)

    @staticmethod
    def backward(ctx: Any, g: Tensor) -> tuple[Tensor, Tensor, None]:
        (first,) = ctx.saved_tensors
        to_a = g * first                   # torch.where is ~3x slower on CPU
        return to_a, g - to_a, None


def _min(a: Tensor, b: Tensor) -> Tensor:
    if a.requires_grad or b.requires_grad:
        return _apply(_Pick, a, b, False)
    return torch.minimum(a, b)


def _max(a: Tensor, b: Tensor) -> Tensor:
    if a.requires_grad or b.requires_grad:
        return _apply(_Pick, a, b, True)
    return torch.maximum(a, b)


class _Window(torch.autograd.Function):
    """Exact sliding min/max by doubling that tracks the selected step of each output,
    so the backward pass is one ``scatter_add`` instead of a graph of log2(w) levels."""

    @staticmethod
    def forward(ctx: Any, x: Tensor, w: int, high: bool) -> Tensor:
        n = x.shape[1] - w + 1
        index = torch.arange(x.shape[1], device=x.device, dtype=torch.int32).expand(x.shape[0], -1)
        cur, width = x, 1
        while 2 * width < w:
            cur, index = _select(cur[:, :-width], cur[:, width:], index[:, :-width],
                                 index[:, width:], high)
            width *= 2
        s = w - width
        out, index = _select(cur[:, :n], cur[:, s:s + n], index[:, :n], index[:, s:s + n], high)
        ctx.save_for_backward(index.long())
        ctx.length = x.shape[1]
        return out

    @staticmethod
    def backward(ctx: Any, g: Tensor) -> tuple[Tensor, None, None]:
        (index,) = ctx.saved_tensors
        grad = g.new_zeros((g.shape[0], ctx.length)).scatter_add_(1, index, g)
        return grad, None, None


def _select(a: Tensor, b: Tensor, ia: Tensor, ib: Tensor, high: bool) -> tuple[Tensor, Tensor]:
    """Values and positions of the pairwise extremum (masks and arithmetic: torch.where
    is several times slower on CPU)."""
    first = a >= b if high else a <= b
    value = torch.maximum(a, b) if high else torch.minimum(a, b)
    return value, ib + (ia - ib) * first


def vmin(a: Any, b: Any, T: float | None) -> Tensor:
    """min(a, b), or the smooth ``-T·log(e^{-a/T} + e^{-b/T})``; one may be a number."""
    if not torch.is_tensor(a):
        a, b = b, a
    if T is None:
        return torch.clamp(a, max=b) if not torch.is_tensor(b) else _min(a, b)
    return -T * torch.logaddexp(-a / T, -_like(b, a) / T)


def vmax(a: Any, b: Any, T: float | None) -> Tensor:
    """max(a, b), or the smooth ``T·log(e^{a/T} + e^{b/T})``; one may be a number."""
    if not torch.is_tensor(a):
        a, b = b, a
    if T is None:
        return torch.clamp(a, min=b) if not torch.is_tensor(b) else _max(a, b)
    return T * torch.logaddexp(a / T, _like(b, a) / T)


def vabs(a: Tensor) -> Tensor:
    return torch.abs(a)


def land(a: Any, b: Any) -> Tensor:
    if not torch.is_tensor(a):
        a, b = b, a
    return (a if b else torch.zeros_like(a)) if isinstance(b, bool) else torch.logical_and(a, b)


def lor(a: Any, b: Any) -> Tensor:
    if not torch.is_tensor(a):
        a, b = b, a
    return (torch.ones_like(a) if b else a) if isinstance(b, bool) else torch.logical_or(a, b)


def lnot(a: Tensor) -> Tensor:
    return torch.logical_not(a)


_EXACT: dict[str, Callable[[Tensor, Tensor], Tensor]] = {
    "min": _min, "max": _max, "all": torch.logical_and, "any": torch.logical_or,
}


def sliding(kind: str, x: Tensor, w: int, T: float | None) -> Tensor:
    """``out[:, j] = kind(x[:, j:j+w])``; kind is min/max (robustness) or all/any (Boolean)."""
    n = x.shape[1] - w + 1
    if w == 1:
        return x
    if T is not None and kind in ("min", "max"):
        sign = -1.0 if kind == "min" else 1.0
        return sign * T * torch.logsumexp(sign * x.unfold(1, w, 1) / T, dim=-1)
    if n == 1:
        reduce: dict[str, Callable[..., Tensor]] = {"min": torch.amin, "max": torch.amax, "all": torch.all,
                                                    "any": torch.any}
        return reduce[kind](x, dim=1, keepdim=True)
    if w >= VAN_HERK_MIN_WINDOW:
        return _van_herk(kind, x, w, n)
    if x.requires_grad:
        return _apply(_Window, x, w, kind == "max")
    op = _EXACT[kind]
    cur, width = x, 1
    while 2 * width < w:
        cur = op(cur[:, :-width], cur[:, width:])
        width *= 2
    return op(cur[:, :n], cur[:, w - width:w - width + n])


def _van_herk(kind: str, x: Tensor, w: int, n: int) -> Tensor:
    """O(T) window via block prefix/suffix ``cummax``/``cummin`` (padding with the identity)."""
    boolean = x.dtype == torch.bool
    v = x.to(torch.uint8) if boolean else x
    high = kind in ("max", "any")
    fill = 0 if boolean and high else 1 if boolean else (-torch.inf if high else torch.inf)
    B, L = v.shape
    nb = -(-L // w)
    padded = torch.cat([v, torch.full((B, nb * w - L), fill, dtype=v.dtype, device=v.device)], 1)
    blocks = padded.view(B, nb, w)
    scan = torch.cummax if high else torch.cummin
    pre = scan(blocks, dim=2).values.reshape(B, -1)
    suf = scan(blocks.flip(2), dim=2).values.flip(2).reshape(B, -1)
    out = (torch.maximum if high else torch.minimum)(suf[:, :n], pre[:, w - 1:w - 1 + n])
    return out.bool() if boolean else out


def until(p: Any, q: Any, a: int, b: int, n: int, sat: bool, T: float | None) -> Tensor:
    """p U[a,b] q for n steps; ``p`` covers [t, t+n+b-1), ``q`` covers [t+a, t+n+b)."""
    ref = p if torch.is_tensor(p) else q
    shape = (ref.shape[0], n + b - 1)
    p = p if torch.is_tensor(p) else torch.full(shape, p, dtype=ref.dtype, device=ref.device)
    q = q if torch.is_tensor(q) else torch.full((ref.shape[0], n + b - a), q, dtype=ref.dtype,
                                                device=ref.device)
    if T is not None and not sat:
        return _smooth_until(p, q, a, b, n, T)
    lo = torch.logical_and if sat else _min
    hi = torch.logical_or if sat else _max
    w = b - a
    u = q[:, :n] if w == 0 else _until_window(lo, hi, p[:, a:], q, n, w)
    if a > 0:
        u = lo(sliding("all" if sat else "min", p[:, :n + a - 1], a, None), u)
    return u


def _until_window(lo: Callable[[Tensor, Tensor], Tensor], hi: Callable[[Tensor, Tensor], Tensor],
                  P: Tensor, Q: Tensor, n: int, w: int) -> Tensor:
    """(f_t ∘ … ∘ f_{t+w-1})(Q[t+w]) with f_t = (Q[t], P[t]) by doubling (see kernels_numpy)."""
    A, B = Q[:, :n + w - 1], P[:, :n + w - 1]
    width = 1
    while 2 * width < w:
        size = A.shape[1] - width
        A, B = hi(A[:, :size], lo(B[:, :size], A[:, width:width + size])), \
            lo(B[:, :size], B[:, width:width + size])
        width *= 2
    s = w - width
    Af = hi(A[:, :n], lo(B[:, :n], A[:, s:s + n]))
    Bf = lo(B[:, :n], B[:, s:s + n])
    return hi(Af, lo(Bf, Q[:, w:w + n]))


def _smooth_until(p: Tensor, q: Tensor, a: int, b: int, n: int, T: float) -> Tensor:
    """softmax over k ∈ [a,b] of softmin(q(t+k), softmin p(t..t+k-1)), empty softmin = +inf."""
    Qw = q.unfold(1, b - a + 1, 1)[:, :n]
    Pw = p[:, :n + b - 1].unfold(1, b, 1)
    C = -T * torch.logcumsumexp(-Pw / T, dim=-1)
    C = torch.cat([torch.full_like(C[..., :1], torch.inf), C], dim=-1)[..., a:b + 1]
    terms = -T * torch.logaddexp(-Qw / T, -C / T)
    return T * torch.logsumexp(terms / T, dim=-1)


class NonFinite(ArithmeticError):
    """A predicate side is NaN/inf at a step the formula needs (the driver names the predicate)."""

    def __init__(self, check: int, row: int, time: int, value: float) -> None:
        super().__init__(check, row, time, value)
        self.check, self.row, self.time, self.value = check, row, time, value


def finite(v: Tensor, check: int, start: int) -> None:
    """Raise :class:`NonFinite` at the first NaN/inf of the (batch, steps) side ``v`` (from ``start``)."""
    if bool(torch.isfinite(v.detach().sum())):        # one reduction and one sync if all is well
        return
    if bool(torch.isfinite(v.detach()).all()):      # a finite sum that overflowed
        return
    row, col = (int(i) for i in torch.nonzero(~torch.isfinite(v.detach()))[0])
    raise NonFinite(check, row, start + col, float(v.detach()[row, col]))


def run(fn: Callable[..., tuple[Any, ...]], x: Tensor, R: int, roots: Sequence[tuple[int, int, bool]],
        sat: bool, T: float | None) -> list[Tensor]:
    """Call a generated torch program on (B, N, n) ``x``; one (B, cols) tensor per root.

    Single-threaded on CPU, the batch runs in cache-sized row blocks (about 2x faster
    than one pass over a large batch; ``torch.cat`` keeps autograd intact); with
    several threads (and on GPUs) whole-batch ops parallelise better.  The Boolean
    pass computes arithmetic in float64 so comparisons are exact.
    """
    if sat:
        x = x.detach().to(torch.float64)
    B, N = x.shape[0], x.shape[1]
    blocks = x.device.type == "cpu" and torch.get_num_threads() == 1
    rows = max(1, CHUNK_BYTES // max(1, N * x.element_size())) if blocks else B
    if rows >= B:
        return _run_block(fn, x, R, roots, sat, T)
    parts = []
    for b in range(0, B, rows):
        try:
            parts.append(_run_block(fn, x[b:b + rows], R, roots, sat, T))
        except NonFinite as exc:
            exc.row += b
            raise
    return [torch.cat(cols) for cols in zip(*parts)]


def _run_block(fn: Callable[..., tuple[Any, ...]], x: Tensor, R: int, roots: Sequence[tuple[int, int, bool]],
               sat: bool, T: float | None) -> list[Tensor]:
    values = fn([x[..., i] for i in range(x.shape[-1])], R, T)
    outs = []
    for v, (off, span, sym) in zip(values, roots):
        c = span + (R if sym else 0)
        if torch.is_tensor(v):
            outs.append(v[:, off:off + c])
        else:
            out = torch.full((x.shape[0], c), v, dtype=torch.bool if sat else x.dtype,
                             device=x.device)
            if not sat and x.requires_grad:
                out = out + _zero_from(x)
            outs.append(out)
    return outs


def _zero_from(x: Tensor) -> Tensor:
    """A (B, 1) zero that depends on ``x``, so a spec that folds to a constant still has a
    robustness autograd can differentiate (a zero gradient, not "does not require grad")."""
    return torch.nan_to_num(x[:, :1, 0] * 0, nan=0.0, posinf=0.0, neginf=0.0)
