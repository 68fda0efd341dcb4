"""``FlagTracker``: the flag state f̂ of Definition 2, updated online in O(M) per state.

Per stream and sub-formula φ_i = G/F[ts,te] ϕ_i the tracker keeps ``d``, the
number of consecutive steps without an *event* (a failure of ϕ_i for G, a
satisfaction for F) ending at the newest state, capped at ``n = te - ts + 1``:
``d' = min(d + 1, n)`` if no event, else 0.  Window position ``te`` lies a fixed
``te_age = τ - 1 - te`` steps behind the newest state ``x^τ[τ-1]``, so a ring
buffer of the last ``max(te_age) + 1`` values of ``d`` gives the distance at
``te``; the flag is then a table lookup shared with ``CompiledSpec.flags``
(G: ``d/n``, −inf at 0; F: ``(n-d)/n``, −inf at n), hence bit-identical to it.
History before the window start never changes a flag: it only lengthens runs
beyond the cap (G) or puts events more than ``n`` steps back (F).

The hot path (``update``) is a fixed, short list of numpy calls on preallocated
arrays (see :mod:`stlc.compile.gates`).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from stlc.compile.gates import Gates, StateFormulas, _flatten
from stlc.compile.runtime import reward_values
from stlc.errors import TraceError
from stlc.syntax.ast import Always, And, BoolConst, Eventually, Implies, Not, Or


def combination(inner: Any, subformulas: tuple[Any, ...], N: int) -> tuple[list[tuple[int, bool]], Gates]:
    """φ as gates over "φ_i holds" inputs: the inputs (sub-formula, polarity) and the gates.

    φ is an and/or tree over the sub-formulas (the fragment); ``not``/``implies``
    are pushed onto the leaves, true/false become constant inputs.
    """
    index = {id(s): i for i, s in enumerate(subformulas)}
    inputs: list[tuple[int, bool]] = []
    nodes: list[tuple[str, list[int]]] = []
    done: dict[tuple[int, bool], tuple[str, int]] = {}
    stack: list[tuple[Any, bool, bool]] = [(inner, True, False)]
    while stack:
        node, pos, ready = stack.pop()
        key = (id(node), pos)
        if key in done:
            continue
        if isinstance(node, (Always, Eventually, BoolConst)):
            inputs.append((_leaf(node, pos, index, subformulas), pos))
            done[key] = ("in", len(inputs) - 1)
            continue
        kids = _kids(node, pos)
        if not ready:
            stack.append((node, pos, True))
            stack.extend((k, p, False) for k, p in kids)
            continue
        conj = pos if isinstance(node, And) else not pos  # De Morgan, as in plan.lower
        nodes.append(("and" if conj else "or", [_col(done[(id(k), p)]) for k, p in kids]))
        done[key] = ("node", len(nodes) - 1)
    n_in = len(inputs)
    nodes = [(kind, [c if c >= 0 else n_in - 1 - c for c in kids]) for kind, kids in nodes]
    root = done[(id(inner), True)]
    out = root[1] if root[0] == "in" else n_in + root[1]
    return inputs, Gates(n_in, nodes, [out], N)


def _leaf(node: Any, pos: bool, index: dict[int, int], subformulas: tuple[Any, ...]) -> int:
    """Sub-formula index of a leaf; -2 / -1 for a constant true / false input."""
    if isinstance(node, BoolConst):
        return -2 if bool(node.value) == pos else -1
    if id(node) in index:
        return index[id(node)]
    for i, s in enumerate(subformulas):
        if s == node:
            return i
    raise ValueError("a temporal operator in φ is not one of the fragment's sub-formulas")


def _kids(node: Any, pos: bool) -> list[tuple[Any, bool]]:
    if isinstance(node, Not):
        return [(node.operand, not pos)]
    if isinstance(node, Implies):
        return [(node.left, not pos), (node.right, pos)]
    if isinstance(node, (And, Or)):
        return [(node.left, pos), (node.right, pos)]
    raise ValueError(f"unexpected {type(node).__name__} combining fragment sub-formulas")


def _col(ref: tuple[str, int]) -> int:
    """Inputs as they are; nodes as negative placeholders resolved once n_in is known."""
    return ref[1] if ref[0] == "in" else -1 - ref[1]


#: largest (state × predicate pattern) transition table, in entries (8 bytes each).
MAX_TRANSITION_ENTRIES = 1 << 20
#: largest table of per-slot gathers of the states at each te (depth × N × M); beyond, computed per step.
GATHER_TABLE_ENTRIES = 1 << 20


class FlagTracker:
    """Online flags for ``batch_size`` streams of one fragment spec (numpy, vectorised).

    State per (stream, sub-formula i): ``σ = unit·(offset_i + d) + shift_i``, an index
    into tables built once.  When the predicates are few, ``unit = 2**P·M``, ``shift_i
    = i`` and one lookup ``σ' = TRANS[σ + code·M]`` applies the packed predicate bits
    ``code`` (state formulas and the d-update folded together); otherwise ``unit = 2``,
    ``shift_i = 0`` and ``σ' = TRANS[σ + noevent]``.  The flag is ``F̂[σ]``.  An update
    is then six numpy calls (finite check, predicates: dot + compare, codes: dot, add,
    lookup) plus the flag lookup, whatever τ, M and N.

    >>> # spec = stlc.load("specs/two_wheeled_robot.stl"); tracker = spec.flag_tracker(8)
    >>> # f = tracker.reset(x0); f = tracker.update(x1)   # == spec.flags(window)
    """

    def __init__(self, compiled: Any, batch_size: int, dtype: Any = np.float64) -> None:
        compiled.checked.require_fragment()
        view = compiled.fragment
        if not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
            raise ValueError(f"batch_size must be a positive integer, got {batch_size!r}")
        N, M = int(batch_size), len(view.kinds)
        self.signals, self.batch_size, self.M = tuple(compiled.signals), N, M
        self.dtype = np.dtype(dtype)
        self._kind = compiled.kind
        self._state = StateFormulas(view.flags_plan, len(self.signals), N)
        self._tables(compiled._eval.tables, view)
        ages = np.array([view.tau - 1 - te for _, te in view.bounds], dtype=np.int64)
        self._ages, self._depth = ages, int(ages.max()) + 1
        self._ring = np.zeros((self._depth, N, M), dtype=np.int64)
        self._slot = 0
        self._base = np.arange(N * M, dtype=np.int64).reshape(N, M)
        self._idx = np.zeros((N, M), dtype=np.int64)
        # each slot's gather of the states at te, precomputed where the table stays small
        self._gathers = (np.stack([self._base + ((slot - ages) % self._depth) * (N * M)
                                   for slot in range(self._depth)])
                         if self._depth > 1 and self._depth * N * M <= GATHER_TABLE_ENTRIES else None)
        self._s_te = self._ring[0]
        frag = compiled.checked.require_fragment()
        inputs, gates = combination(frag.inner, frag.subformulas, 1)
        self._sat_table = _sat_table(inputs, gates, M)
        self._combine = (inputs, gates)
        self._gates: Gates | None = None                  # beyond 16 sub-formulas: built once, for N rows
        self._input_sub = np.array([max(j, 0) for j, _ in inputs], dtype=np.intp)
        self._input_pos = np.array([pol or j < 0 for j, pol in inputs])
        self._input_const = np.array([j < 0 for j, _ in inputs])
        self._input_value = np.array([j == -2 for j, _ in inputs])
        # the usual case: φ's inputs are φ_1..φ_M in order, all positive, no constants — then the
        # bits are the holds themselves (no gather, no where)
        self._inputs_are_holds = (not self._input_const.any() and bool(self._input_pos.all())
                                  and np.array_equal(self._input_sub, np.arange(len(inputs))))
        # next: no constants, the holds of φ_i in another order (and some negated): one gather
        self._inputs_gathered = not self._input_const.any() and not self._inputs_are_holds
        self._input_all_pos = bool(self._input_pos.all())
        self._rewards: dict[float, np.ndarray] = {}
        self._steps = 0                                   # updates so far, and per row the
        self._origin = np.zeros(N, dtype=np.int64)        # count at its last reset: its time step

    def _tables(self, tables: list[np.ndarray], view: Any) -> None:
        """TRANS, F̂, f and "holds" indexed by the state σ (see the class docstring)."""
        sizes = [len(t) for t in tables]
        offsets = np.cumsum([0, *sizes[:-1]]).astype(np.int64)
        total, M = sum(sizes), len(sizes)
        truth = self._state.table
        patterns = 0 if truth is None else len(truth) // M
        self._combined = truth is not None and total * patterns * M <= MAX_TRANSITION_ENTRIES
        unit = patterns * M if self._combined else 2
        shift = np.arange(M) if self._combined else np.zeros(M, dtype=np.int64)
        trans = np.zeros(total * unit, dtype=np.int64)
        for j, (off, n) in enumerate(zip(offsets, view.spans)):
            d = np.arange(n + 1)[:, None]
            if self._combined:
                keep = truth.reshape(patterns, M)[None, :, j]          # type: ignore[union-attr]
                step = np.arange(patterns)[None, :] * M                # + code·M
            else:
                keep, step = np.array([[False, True]]), np.arange(2)[None, :]  # + noevent
            trans[(off + d) * unit + shift[j] + step] = (
                unit * (off + np.where(keep, np.minimum(d + 1, n), 0)) + shift[j])
        self._trans, self._unit = trans, unit
        self._start = offsets * unit + shift
        self._full = (offsets + np.array(view.spans)) * unit + shift
        column = np.concatenate([np.full(n + 1, j) for j, n in enumerate(view.spans)])
        where = np.arange(total) * unit + shift[column]
        flat = np.concatenate(tables)
        hat = np.where(flat == -np.inf, -0.5, flat - 0.5)
        self._table_raw = _sparse(flat, where, total * unit, self.dtype)
        self._table_hat = _sparse(hat, where, total * unit, self.dtype)
        # φ_i holds: G iff d = n (f = 1), F iff d < n (f ≠ −inf); as a bool per state, and for the
        # satisfaction table (M ≤ 16) also as the bit 2**i, whose sum over i is the table's row
        holds = np.concatenate([(np.arange(n + 1) == n) if k == "G" else (np.arange(n + 1) < n)
                                for k, n in zip(view.kinds, view.spans)])
        self._held = _sparse(holds, where, total * unit, np.bool_)
        self._holds = _sparse(np.where(holds, 2 ** column, 0), where, total * unit, np.int64) if M <= 16 else None
        self._ones = np.ones(self.batch_size * len(self.signals))

    # ----------------------------------------------------------------- internals
    def _valid(self, given: Any, rows: np.ndarray | None = None) -> np.ndarray:
        """Checked states (N, n); with ``rows``, x fills those rows of a zero batch."""
        x = np.asarray(given)
        want = (self.batch_size if rows is None else int(rows.sum()), len(self.signals))
        if x.shape != want:
            raise TraceError(f"expected states of shape {want} for signals "
                             f"{', '.join(self.signals)}, got {x.shape}")
        if x.dtype.kind not in "biuf":
            raise TraceError(f"states must be numeric, got dtype {x.dtype}")
        total = np.vdot(x, self._ones) if rows is None else np.add.reduce(x, axis=None)
        if not math.isfinite(float(total)) and not np.isfinite(x).all():
            b, i = (int(v) for v in np.argwhere(~np.isfinite(x))[0])
            raise TraceError(f"state contains {x[b, i]} at batch index {b}, signal "
                             f"{self.signals[i]!r}; NaN and inf are rejected")
        if rows is None:
            return x
        full = np.zeros((self.batch_size, len(self.signals)))
        if x.shape[0]:      # rows kept are evaluated on a restarted state, never on zeros (x / y)
            full[:] = x[0]
        full[rows] = x
        return full

    def _evaluate(self, x: np.ndarray, codes: bool, time_from: int) -> np.ndarray:
        """The state formulas on x; a predicate side that is NaN/inf raises TraceError (NaN rule)."""
        try:
            return self._state.codes(x) if codes else self._state(x)
        except ArithmeticError as exc:
            found: Any = exc                  # duck-typed NonFinite (check, value, row, time)
            if not hasattr(found, "check"):
                raise
            where, text = self._state.checks[found.check]
            row = found.row
            t = time_from - int(self._origin[row]) if time_from >= 0 else 0
            raise TraceError(f"predicate {text} at {where} evaluates to {found.value} at batch "
                             f"index {row}, time step {t} although the state is finite (NaN rule: "
                             "a predicate side must be finite)") from None

    def _gather(self) -> None:
        """The state at each sub-formula's te (a fixed number of steps back)."""
        if self._depth == 1:
            self._s_te = self._ring[0]
            return
        if self._gathers is not None:
            self._s_te = self._ring.reshape(-1).take(self._gathers[self._slot])
            return
        slots = (self._slot - self._ages) % self._depth
        np.add(self._base, slots * (self.batch_size * self.M), out=self._idx)
        self._s_te = self._ring.reshape(-1).take(self._idx)

    def _flags(self, out: np.ndarray | None, raw: bool = False) -> np.ndarray:
        table = self._table_raw if raw else self._table_hat
        if out is None:
            flags: np.ndarray = table.take(self._s_te)
            return flags
        return table.take(self._s_te, out=out, mode="clip")

    # ----------------------------------------------------------------- API
    def reset(self, x0: Any, mask: Any = None, out: np.ndarray | None = None) -> np.ndarray:
        """Start new windows filled with ``x0`` (Definition 1); returns f̂ (N, M).

        With ``mask`` (N,) bool only those rows restart; ``x0`` is then (N, n) or
        (mask.sum(), n).  Other rows keep their windows.
        """
        rows: Any = slice(None)
        if mask is None:
            noevent = self._evaluate(self._valid(x0), False, -1)
        else:
            rows = np.asarray(mask, dtype=bool).reshape(self.batch_size)
            if not rows.any():
                return self._flags(out)
            x0 = np.asarray(x0)
            x0 = x0[rows] if x0.shape[:1] == (self.batch_size,) else x0
            noevent = self._evaluate(self._valid(x0, rows), False, -1)
        self._origin[rows] = self._steps
        fill = np.where(noevent, self._full, self._start)
        self._ring[:, rows] = fill[rows]
        self._gather()
        return self._flags(out)

    def reset_where(self, mask: Any, x0: Any) -> np.ndarray:
        """``reset(x0, mask=mask)``: restart only the rows where ``mask`` is True."""
        return self.reset(x0, mask=mask)

    def update(self, x: Any, out: np.ndarray | None = None, raw: bool = False) -> np.ndarray:
        """Append the newest state ``x`` (N, n) to every window; returns f̂ (N, M).

        ``out`` (N, M) receives the result (no new array); ``raw=True`` gives f.
        """
        x = self._valid(x)
        self._steps += 1
        step = self._evaluate(x, self._combined, self._steps)
        np.add(self._ring[self._slot], step, out=self._idx, casting="unsafe")
        if self._depth > 1:
            self._slot = (self._slot + 1) % self._depth
        self._trans.take(self._idx, out=self._ring[self._slot], mode="clip")
        self._gather()
        return self._flags(out, raw)

    def flags(self, raw: bool = False) -> np.ndarray:
        """The current f̂ (or f with ``raw``) without a new state."""
        return self._flags(None, raw)

    def held(self) -> np.ndarray:
        """φ_i holds on the current window, per stream and sub-formula (N, M) bool."""
        holds: np.ndarray = self._held.take(self._s_te)
        return holds

    def _sat_code(self) -> np.ndarray:
        code: np.ndarray = self._holds.take(self._s_te).sum(axis=1)   # type: ignore[union-attr]
        return code

    def satisfied(self) -> np.ndarray:
        """x^τ ⊨ φ per stream: G sub-formulas hold iff f = 1, F ones iff f ≠ −inf."""
        if self._sat_table is not None:
            return self._sat_table.take(self._sat_code())
        sat: np.ndarray = self._gated()[:, 0].copy()
        return sat

    def _gated(self) -> np.ndarray:
        """φ's gates on the holds (beyond 16 sub-formulas), (N, 1) bool, overwritten per call."""
        if self._gates is None:
            inputs, gates = self._combine
            self._gates = Gates(len(inputs), _flattened(gates, len(inputs)), gates.outputs, self.batch_size)
            self._sat_out = np.zeros((self.batch_size, 1), bool)
        bits = self._gates.V[:, :len(self._input_sub)]
        if self._inputs_are_holds:
            bits[:] = self._held.take(self._s_te)
        elif self._inputs_gathered:
            held = self._held.take(self._s_te.take(self._input_sub, axis=1))
            if self._input_all_pos:
                bits[:] = held
            else:                                         # held == pos, i.e. held ≠ ¬pos
                np.not_equal(held, ~self._input_pos, out=bits)
        else:
            bits[:] = np.where(self._input_const, self._input_value,
                                 self.held()[:, self._input_sub] == self._input_pos)
        self._gates.run(self._sat_out)
        return self._sat_out

    def reward(self, beta: float = 100.0) -> np.ndarray:
        """R_z of the current windows (same formula as ``CompiledSpec.reward``)."""
        table = self._rewards.get(beta)
        if table is None:                                 # R_z per satisfaction pattern, or [no, yes]
            yes, no = reward_values(self._kind, beta)
            verdicts = self._sat_table if self._sat_table is not None else np.array([False, True])
            table = self._rewards[beta] = np.where(verdicts, yes, no).astype(self.dtype)
        if self._sat_table is None:
            return table.take(self._gated()[:, 0])
        return table.take(self._sat_code())



def _flattened(gates: Gates, n_in: int) -> list[tuple[str, list[int]]]:
    """The and/or DAG with single-reader same-kind chains merged: an unrolled spec's balanced
    ⋁/⋀ trees become one level each, so a step is a few matmuls, not one per tree level."""
    nodes = [(kind, list(kids)) for kind, kids in gates.nodes]
    uses = [0] * (n_in + len(nodes))
    for _, kids in nodes:
        for c in kids:
            uses[c] += 1
    for o in gates.outputs:
        uses[o] += 1
    _flatten(nodes, uses, n_in)
    return nodes


def _sparse(values: np.ndarray, where: np.ndarray, size: int, dtype: Any) -> np.ndarray:
    """``values[c]`` stored at the state ``where[c]`` (see FlagTracker), zeros elsewhere."""
    out = np.zeros(size, dtype=dtype)
    out[where] = values
    return out


def _sat_table(inputs: list[tuple[int, bool]], gates: Gates, M: int) -> np.ndarray | None:
    """x^τ ⊨ φ for every pattern of "φ_i holds" bits (None beyond 16 sub-formulas)."""
    if M > 16:
        return None
    rows = np.arange(1 << M)
    held = (rows[:, None] >> np.arange(M)) & 1 == 1
    cols = [held[:, j] if j >= 0 else np.full(len(rows), j == -2) for j, _ in inputs]
    bits = np.stack([c if pol or j < 0 else ~c for c, (j, pol) in zip(cols, inputs)], axis=1)
    return _run_gates(gates, bits)


def _run_gates(gates: Gates, bits: np.ndarray) -> np.ndarray:
    """Evaluate combination gates on any number of rows (they are rebuilt per row count)."""
    g = Gates(bits.shape[1], gates.nodes, gates.outputs, bits.shape[0])
    g.V[:, :bits.shape[1]] = bits
    out = np.zeros((bits.shape[0], 1), bool)
    g.run(out)
    return out[:, 0]
