"""What a compiled spec does at call time: validate, run programs chunk by chunk, finish.

Self-contained (imports only numpy; torch support is handed in as a module), so
the code generator embeds this file verbatim and an emitted module behaves
exactly like :class:`stlc.compile.compiled.CompiledSpec`.

Rules applied here, in one place:

* **Input.** ``(batch, time, signal)`` or ``(time, signal)`` (the result is then
  unbatched); lists, bool and integer arrays become float64, float16 (and torch's
  bfloat16) becomes float32; anything else non-numeric, a wrong rank, a wrong signal count or too
  few time steps raises the spec's ``TraceError`` naming the expected shape.
* **NaN/inf** anywhere in a trace raises ``TraceError`` naming the batch index,
  signal and time step.  The check costs one reduction (a sum is finite only if
  every element is); the offender is located only on failure.
* **Arithmetic** follows IEEE (``x / 0`` is ``±inf``), but a predicate side computed by
  arithmetic that is NaN or ±inf at a step the formula needs raises ``TraceError`` naming
  the predicate (``line:col`` and text), the batch index and the time step: a finite trace
  whose predicate is not finite is a modelling error, not a robustness value.
* **Flags** come from the distance ``d`` between ``te`` and the last *event*
  (a failure for G, a satisfaction for F), capped at ``n = te - ts + 1``:
  G: ``f = d/n`` (−inf when ``d = 0``); F: ``f = (n - d)/n`` (−inf when ``d = n``).
  This is Definition 2 rewritten (``l* = te - d + 1``, resp. ``l = te - d``); the
  tables are shared with :class:`~stlc.compile.tracker.FlagTracker`.
* **Reward** ``R_z`` (DESIGN.md): G-type ``-exp(-beta * 1(x^τ ⊨ φ))``, F-type
  ``exp(beta * (1(x^τ ⊨ φ) - 1))``, so nothing overflows for any beta.
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

#: bytes of one chunk row block (per buffer): small enough to stay in L2.
CHUNK_BYTES = 1 << 18


class Program(NamedTuple):
    """A generated numpy function, its pool sizes and root layout, and its torch twin."""

    numpy: Callable[..., tuple[Any, ...]]
    n_float: int
    n_bool: int
    roots: tuple[tuple[int, int, bool], ...]
    torch: Callable[..., tuple[Any, ...]] | None = None
    checks: tuple[tuple[str, str], ...] = ()
    """(``line:col``, text) of the predicate of each NaN-rule check the program makes."""


def is_tensor(x: Any) -> bool:
    """True for torch tensors, without importing torch."""
    return type(x).__module__.startswith("torch") and hasattr(x, "detach")


def shape_problem(shape: tuple[int, ...], signals: Sequence[str], steps: int, exact: bool,
                  what: str) -> str | None:
    """Why ``shape`` is no batch of ``what`` for these signals, or None."""
    n = len(signals)
    names = ", ".join(signals)
    if len(shape) not in (2, 3):
        return (f"expected (batch, time, {n}) or (time, {n}) for signals {names}, "
                f"got shape {tuple(shape)}")
    if shape[-1] != n:
        want = f"(batch, time, {n})" if len(shape) == 3 else f"(time, {n})"
        return f"expected {want} for signals {names}, got {tuple(shape)}"
    got = shape[-2]
    if exact and got != steps:
        return f"expected {what} of exactly tau = {steps} time steps (hrz(phi) + 1), got {got}"
    if not exact and got < steps:
        return f"needs at least horizon+1 = {steps} time steps, got {got}"
    return None


def as_batch(traces: Any, signals: Sequence[str], steps: int, exact: bool, error: type,
             what: str = "traces", finite: bool = True) -> tuple[np.ndarray, bool]:
    """A contiguous float (batch, time, signal) array and whether the input was batched.

    ``finite=False`` leaves the NaN/inf check to the caller (:func:`run_numpy` does it
    per chunk, while the chunk is in cache).
    """
    try:
        x = np.asarray(traces)
    except (ValueError, TypeError) as exc:  # ragged nested lists
        raise error(f"{what} must be a rectangular array of numbers: {exc}") from None
    if x.dtype.kind not in "biuf":
        raise error(f"{what} must be numeric, got dtype {x.dtype}")
    if x.dtype.kind != "f":
        x = x.astype(np.float64)
    elif x.dtype.itemsize < 4:
        x = x.astype(np.float32)
    problem = shape_problem(x.shape, signals, steps, exact, what)
    if problem:
        raise error(problem)
    batched = x.ndim == 3
    x = np.ascontiguousarray(x if batched else x[None])
    if finite:
        check_finite(x, 0, signals, batched, error, what)
    return x, batched


def check_finite(x: np.ndarray, b0: int, signals: Sequence[str], batched: bool, error: type,
                 what: str = "traces") -> None:
    """Raise ``error`` naming the first NaN/inf of ``x`` (rows ``b0``...): one sum if all is well."""
    with np.errstate(all="ignore"):
        if not x.size or math.isfinite(float(np.add.reduce(x.reshape(-1)))):
            return
    bad = ~np.isfinite(x)
    if bad.any():
        b, t, i = (int(v) for v in np.argwhere(bad)[0])
        where = f"batch index {b0 + b}, " if batched else ""
        raise error(f"{what} contain {float(x[b, t, i])} at {where}signal {signals[i]!r}, "
                    f"time step {t}; NaN and inf are rejected (DESIGN.md, NaN rule)")


def run_numpy(prog: Program, x: np.ndarray, R: int, dtype: Any, out_dtype: Any,
              check: Callable[[np.ndarray, int], None] | None = None) -> list[np.ndarray]:
    """Run a program over (B, L, n) ``x`` chunk by chunk; one (B, cols) array per root.

    ``check(chunk, first_row)`` validates each chunk before it is used (NaN rule).
    """
    B, L, n = x.shape
    per = max(1, min(B, CHUNK_BYTES // max(1, L * np.dtype(dtype).itemsize)))
    F = [np.zeros(per * L, dtype) for _ in range(prog.n_float)]
    Bo = [np.zeros(per * L, np.bool_) for _ in range(prog.n_bool)]
    cols = [span + (R if sym else 0) for _, span, sym in prog.roots]
    outs = [np.empty((B, c), out_dtype) for c in cols]
    flat = x.reshape(-1)
    with np.errstate(all="ignore"):
        for b0 in range(0, B, per):
            rows = min(per, B - b0)
            chunk = flat[b0 * L * n:(b0 + rows) * L * n]
            if check is not None:
                check(chunk.reshape(rows, L, n), b0)
            try:
                values = prog.numpy([chunk[i::n] for i in range(n)], F, Bo, rows, L, R)
            except ArithmeticError as exc:     # a kernel's NonFinite: make the row absolute
                if hasattr(exc, "check"):
                    exc.row += b0               # type: ignore[attr-defined]
                raise
            for out, v, (off, _, _), c in zip(outs, values, prog.roots, cols):
                if np.ndim(v) == 0:
                    out[b0:b0 + rows] = v
                else:
                    out[b0:b0 + rows] = v[:rows * L].reshape(rows, L)[:, off:off + c]
    return outs


def nonfinite_error(prog: Program, exc: BaseException, error: type[Exception]) -> Exception | None:
    """The spec's error for a kernel's NonFinite (None for any other ArithmeticError)."""
    found: Any = exc            # duck-typed NonFinite (check, value, row, time), as emitted modules raise it
    if not hasattr(found, "check") or found.check >= len(prog.checks):
        return None
    where, text = prog.checks[found.check]
    return error(f"predicate {text} at {where} evaluates to {found.value} at batch index "
                 f"{found.row}, time step {found.time} although the trace is finite (NaN rule: "
                 "a predicate side must be finite; e.g. a division by a signal that is 0 there)")


def flag_tables(kinds: Sequence[str], spans: Sequence[int]) -> list[np.ndarray]:
    """f as a function of the capped event distance d ∈ [0, n], per sub-formula."""
    tables = []
    for kind, n in zip(kinds, spans):
        d = np.arange(n + 1)
        with np.errstate(divide="ignore"):
            f = np.where(d == 0, -np.inf, d / n) if kind == "G" else np.where(d < n, (n - d) / n, -np.inf)
        tables.append(f.astype(np.float64))
    return tables


def transform(f: np.ndarray) -> np.ndarray:
    """Eq. (transformed): f − 1/2, or −1/2 where f = −inf."""
    return np.where(f == -np.inf, -0.5, f - 0.5)


def event_distance(noevent: np.ndarray) -> np.ndarray:
    """Per row, steps from the last column back to the last False (n if none)."""
    rev = noevent[:, ::-1]
    d = np.argmin(rev, axis=1)
    distance: np.ndarray = np.where(rev.all(axis=1), noevent.shape[1], d)
    return distance


def smooth_temperature(temperature: Any) -> float:
    """The smooth min/max's T as a float: T → 0 is the exact min (T·log-sum-exp(x/T) divides by
    it), a negative T turns min into max, so only a finite T > 0 means what the caller asked."""
    try:
        t = float(temperature)
    except (TypeError, ValueError):
        raise ValueError(f"temperature must be a finite number > 0, got {temperature!r}") from None
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"temperature must be a finite number > 0 (omit it for the exact min/max), "
                         f"got {temperature!r}")
    return t


def reward_values(kind: str, beta: float) -> tuple[float, float]:
    """(R_z if x^τ ⊨ φ, R_z otherwise), DESIGN.md: overflow-free for every beta > 0."""
    # '100' (text) and True are not a β, though float() would take them
    b = float(beta) if isinstance(beta, numbers.Real) and not isinstance(beta, bool) else math.nan
    if not (math.isfinite(b) and b > 0):
        raise ValueError(f"beta must be a positive finite number, got {beta!r}")
    if kind == "G":
        return -math.exp(-b * 1.0), -math.exp(-b * 0.0)
    return math.exp(b * (1.0 - 1.0)), math.exp(b * (0.0 - 1.0))


def tensor_batch(t: Any, signals: Sequence[str], steps: int, exact: bool, error: type,
                 what: str = "traces") -> tuple[Any, bool]:
    """:func:`as_batch` for torch tensors, through tensor methods only (no torch import)."""
    if t.dtype.is_complex or not (t.dtype.is_floating_point or str(t.dtype).startswith(
            ("torch.int", "torch.uint", "torch.bool"))):
        raise error(f"{what} must be numeric, got dtype {t.dtype}")
    if not t.dtype.is_floating_point:
        t = t.double()
    elif t.dtype.itemsize < 4:   # float16 / bfloat16: as numpy's float16, computed in float32
        t = t.float()
    problem = shape_problem(tuple(t.shape), signals, steps, exact, what)
    if problem:
        raise error(problem)
    batched = t.dim() == 3
    t = t if batched else t.unsqueeze(0)
    if t.numel() and not math.isfinite(float(t.detach().sum().item())):
        check_finite(t.detach().cpu().double().numpy(), 0, signals, batched, error, what)
    return t, batched


class Evaluator:
    """``robustness``/``satisfied``/``flags``/``reward`` of one spec, numpy or torch in and out.

    ``programs`` maps 'rob', 'sat' (root over [0, R)), and for fragment specs
    'flags' (one root per sub-formula: its state formula for G, its negation
    for F, over [ts, te]) and 'reward' (φ at t = 0) to :class:`Program` s.
    """

    def __init__(self, signals: Sequence[str], horizon: int, programs: dict[str, Program],
                 error: type[Exception], kind: str | None = None, tau: int | None = None,
                 flag_kinds: Sequence[str] = (), flag_spans: Sequence[int] = (),
                 torch_loader: Callable[[], tuple[Any, dict[str, Any]]] | None = None) -> None:
        self.signals, self.horizon, self.programs = tuple(signals), int(horizon), dict(programs)
        self.error, self.kind, self.tau = error, kind, tau
        self.tk: Any = None
        self._torch_loader = torch_loader  # torch is imported on the first tensor only
        self.tables = flag_tables(flag_kinds, flag_spans)
        self.tables_hat = [transform(t) for t in self.tables]

    def _load_torch(self) -> Any:
        if self.tk is None:
            if self._torch_loader is None:
                raise self.error("torch tensors need torch, which is not importable here")
            self.tk, fns = self._torch_loader()
            self.programs = {k: p._replace(torch=fns[k]) for k, p in self.programs.items()}
        return self.tk

    def _batch(self, x: Any, steps: int) -> tuple[Any, bool, bool]:
        if is_tensor(x):
            self._load_torch()
            return (*tensor_batch(x, self.signals, steps, False, self.error), True)
        return (*as_batch(x, self.signals, steps, False, self.error, finite=False), False)

    def _run(self, name: str, x: Any, torch: bool, batched: bool, R: int,
             temperature: float | None = None) -> list[Any]:
        prog = self.programs[name]
        if torch:
            return self._guarded(prog, self.tk.run, prog.torch, x, R, prog.roots, name != "rob",
                                 temperature)
        if temperature is not None:
            raise ValueError("smooth min/max (temperature=) needs torch tensors")

        def check(chunk: np.ndarray, b0: int) -> None:
            check_finite(chunk, b0, self.signals, batched, self.error)

        rob = name == "rob"
        dtype = x.dtype if rob else np.float64
        return self._guarded(prog, run_numpy, prog, x if rob else x.astype(np.float64, copy=False),
                             R, dtype, dtype if rob else np.bool_, check)

    def _guarded(self, prog: Program, run: Callable[..., list[Any]], *args: Any) -> list[Any]:
        """``run(*args)``, a predicate's NaN/inf turned into the spec's error (NaN rule)."""
        try:
            return run(*args)
        except ArithmeticError as exc:
            err = nonfinite_error(prog, exc, self.error)
            if err is None:
                raise
            raise err from None

    def robustness(self, traces: Any, all_times: bool = False, temperature: float | None = None) -> Any:
        """ρ(x_{0:}, Φ) per trace, or ρ(x_{t:}, Φ) for every t ∈ [0, N−1−horizon].

        ``temperature`` (torch only) replaces min/max by T·log-sum-exp (smooth, differentiable).
        """
        if temperature is not None:
            temperature = smooth_temperature(temperature)
        x, batched, torch = self._batch(traces, self.horizon + 1)
        R = x.shape[1] - self.horizon if all_times else 1
        (rho,) = self._run("rob", x, torch, batched, R, temperature)
        return _shape(rho, all_times, batched)

    def satisfied(self, traces: Any, all_times: bool = False) -> Any:
        """x ⊨ Φ by the Boolean semantics (exact comparisons: strict ``<`` at ρ = 0 fails)."""
        x, batched, torch = self._batch(traces, self.horizon + 1)
        R = x.shape[1] - self.horizon if all_times else 1
        (sat,) = self._run("sat", x, torch, batched, R)
        return _shape(sat, all_times, batched)

    def _window(self, windows: Any) -> tuple[np.ndarray, bool, Any]:
        if self.tau is None:
            raise self.error("flags and reward need a spec in the τd-MDP fragment (robustness and "
                             "satisfied evaluate any spec); `stlc check` says which rule it breaks")
        like = windows if is_tensor(windows) else None
        if like is not None:
            windows = windows.detach().cpu().numpy()
        x, batched = as_batch(windows, self.signals, self.tau, True, self.error, "windows")
        return x, batched, like

    def flags(self, windows: Any, raw: bool = False) -> Any:
        """Flag state f̂ (Eq. transformed), shape (batch, M); ``raw=True``: f with −inf."""
        x, batched, like = self._window(windows)
        prog = self.programs["flags"]
        noevent = self._guarded(prog, run_numpy, prog, x.astype(np.float64, copy=False), 0,
                                np.float64, np.bool_)
        tables = self.tables if raw else self.tables_hat
        f = np.stack([t[event_distance(ne)] for t, ne in zip(tables, noevent)], axis=1)
        return _back(f.astype(_float(x), copy=False), batched, like)

    def reward(self, windows: Any, beta: float = 100.0) -> Any:
        """R_z per window: see the module docstring for the exact (overflow-free) formula."""
        yes, no = reward_values(self.kind or "G", beta)
        x, batched, like = self._window(windows)
        prog = self.programs["reward"]
        (sat,) = self._guarded(prog, run_numpy, prog, x.astype(np.float64, copy=False), 1,
                               np.float64, np.bool_)
        r = np.where(sat[:, 0], yes, no).astype(_float(x), copy=False)
        return _back(r, batched, like)


def _float(x: np.ndarray) -> Any:
    return x.dtype if x.dtype.kind == "f" else np.float64


def _shape(v: Any, all_times: bool, batched: bool) -> Any:
    v = v if all_times else v[:, 0]
    return v if batched else v[0]


def _back(v: np.ndarray, batched: bool, like: Any) -> Any:
    """Unbatch, and return a tensor on the input's device when the input was one."""
    v = v if batched else v[0]
    if like is None:
        return v
    import torch  # only reached with a tensor in hand

    return torch.as_tensor(np.ascontiguousarray(v), device=like.device)
