"""ρ of several state formulas at the newest state of each row, in one generated program.

The ``unmet`` shaping reads ρ(x_k, ϕ_i) of every sub-formula's state formula at every step.  One
compiled spec per ϕ_i costs a full evaluator call each (validation, chunking, the NaN check), so a
spec unrolled into M = 34 sub-formulae made an env step 4× slower; here the M formulas are lowered
together (shared predicates computed once) and run as one program on (N, 1, n).  Equal, value for
value, to ``compiled_part(spec, ϕ_i).robustness(x[:, None])`` (tests/env/test_unmet_shaping.py).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from stlc.compile import runtime
from stlc.compile.numpy_backend import ROB, compile_source, emit_numpy_program
from stlc.compile.plan import lower, predicate_checks
from stlc.compile.writer import Writer
from stlc.errors import TraceError


class StateRobustness:
    """``__call__(x)``: (N, n) states → (N, len(formulas)) float64 robustness."""

    def __init__(self, formulas: Sequence[Any]) -> None:
        unique, self.columns = _distinct(formulas)
        plan = lower(unique)
        w = Writer()
        shape = emit_numpy_program(w, "_np_states", plan, ((0, 1),) * len(unique), False, ROB)
        fn = compile_source(w.source(), ["_np_states"])["_np_states"]
        self.program = runtime.Program(fn, shape.n_float, shape.n_bool, shape.roots,
                                       checks=predicate_checks(plan)[1])
        self.width = len(unique)

        self._rows = 0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The program on ``x`` directly, into buffers kept for its row count (one call per step)."""
        x = np.asarray(x, dtype=np.float64)
        rows = x.shape[0]
        if rows != self._rows:
            prog = self.program
            self._F = [np.zeros(rows) for _ in range(prog.n_float)]
            self._B = [np.zeros(rows, np.bool_) for _ in range(prog.n_bool)]
            self._out = np.empty((rows, self.width))
            self._rows = rows
        try:
            with np.errstate(all="ignore"):
                values = self.program.numpy([x[:, i] for i in range(x.shape[1])], self._F, self._B, rows, 1, 0)
        except ArithmeticError as exc:
            err = runtime.nonfinite_error(self.program, exc, TraceError)
            if err is None:
                raise
            raise err from None
        out = self._out
        for j, v in enumerate(values):          # roots over [0, 1): one column each
            out[:, j] = v if np.ndim(v) == 0 else v[:rows]
        return out.take(self.columns, axis=1)

    def plain(self, x: np.ndarray) -> np.ndarray:
        """The same through the evaluator's chunked runner (validation, buffers per call)."""
        states = np.ascontiguousarray(x, dtype=np.float64)[:, None, :]
        values = runtime.run_numpy(self.program, states, 0, np.float64, np.float64)
        return np.concatenate(values, axis=1).take(self.columns, axis=1)


class LinearStates:
    """:class:`StateRobustness` in a few calls: predicates ``signal ⋈ constant`` all at once.

    ρ of such a predicate is ``s·x_i + c`` (s = ±1; ``x >= 2`` is x + (−2), ``x <= 2`` is −x + 2),
    which IEEE rounding makes equal to x − 2 and 2 − x, negated too; ¬ is pushed onto the
    predicates, and/or become a min/max DAG evaluated by levels (:mod:`stlc.compile.levels`).  Other
    predicates go through the generated program.  Equal to :class:`StateRobustness`, tested.
    """

    def __init__(self, formulas: Sequence[Any], positive: Sequence[bool] | None = None) -> None:
        from stlc.compile.levels import LevelCombiner

        self.dag = StateDag(formulas, positive)
        self.columns = self.dag.columns
        self._combine = LevelCombiner(self.dag.nodes, self.dag.n_leaves, self.dag.roots)
        self._buffer = np.zeros((0, 0))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        V = self._combine.buffer(x.shape[0])
        if V is not self._buffer:
            self._buffer = V
            self.dag.write_constants(V)
        self.dag.write_leaves(x, V)
        values = self._combine.evaluate(V)
        return values.take(self.columns, axis=1)


class StateDag:
    """State formulas as a min/max DAG over leaf columns (what :class:`LinearStates` evaluates),
    for programs that extend it: leaves ``s·x_i + c`` (linear predicates), then the generated
    program's predicates, then constants; ``nodes`` refer to leaves by column and to node k as
    ``n_leaves + k`` (:class:`~stlc.compile.levels.LevelCombiner`'s convention); ``roots[j]`` is
    the distinct formula j's column, ``columns`` each given formula's distinct index.
    ``positive[i]`` False asks for ρ(¬ϕ_i) = −ρ(ϕ_i), with ¬ pushed onto the predicates."""

    def __init__(self, formulas: Sequence[Any], positive: Sequence[bool] | None = None) -> None:
        signs = [True] * len(formulas) if positive is None else [bool(p) for p in positive]
        unique, self.columns = _distinct([_Signed(f, p) for f, p in zip(formulas, signs)])
        self._leaves: list[tuple[str, Any]] = []          # ("lin", (i, s, c)) | ("gen", node) | ("const", v)
        self._memo: dict[tuple[int, bool], int] = {}
        self._nodes: list[tuple[str, list[int]]] = []     # kids: -1 - leaf index, or node index
        found = [self._walk(u.formula, u.positive) for u in unique]
        order = sorted(range(len(self._leaves)), key=lambda j: ("lin", "gen", "const").index(self._leaves[j][0]))
        col = {j: k for k, j in enumerate(order)}
        n_in = self.n_leaves = len(order)

        def ref(r: int) -> int:
            return col[-1 - r] if r < 0 else n_in + r

        self.nodes = [(kind, [ref(c) for c in kids]) for kind, kids in self._nodes]
        self.roots = [ref(r) for r in found]
        leaves = [self._leaves[j] for j in order]
        lin = [v for kind, v in leaves if kind == "lin"]
        self._idx = np.array([i for i, _, _ in lin], dtype=np.intp)
        self._sign = np.array([s for _, s, _ in lin])
        self._const = np.array([c for _, _, c in lin])
        general = [v for kind, v in leaves if kind == "gen"]
        self._general = StateRobustness(general) if general else None
        self._fixed = np.array([v for kind, v in leaves if kind == "const"])
        self._n = (len(lin), len(general))
        self._views_of: np.ndarray | None = None
        self._views: tuple[np.ndarray, ...] = ()

    def write_constants(self, V: np.ndarray) -> None:
        """The constant leaves (±inf, from true/false) into their columns of ``V``, once per buffer."""
        V[:, sum(self._n):self.n_leaves] = self._fixed

    def write_leaves(self, x: np.ndarray, V: np.ndarray, scale: float = 1.0) -> None:
        """The non-constant leaves at the states ``x`` (N, n), divided by ``scale``, into
        ``V[:, :n_leaves]`` (constants are ±inf: dividing leaves them as they are)."""
        if V is not self._views_of:                       # the slices of this buffer, bound once
            n_lin, n_gen = self._n
            self._views_of, self._views = V, (V[:, :n_lin], V[:, n_lin:n_lin + n_gen], V[:, :n_lin + n_gen])
        lin, gen, both = self._views
        if self._n[0]:
            np.multiply(x.take(self._idx, axis=1), self._sign, out=lin)
            np.add(lin, self._const, out=lin)
        if self._n[1]:
            gen[...] = self._general(x)   # type: ignore[misc]
        if scale != 1.0 and self._n[0] + self._n[1]:
            np.divide(both, scale, out=both)

    def _walk(self, node: Any, pos: bool) -> int:
        from stlc.syntax.ast import And, BoolConst, Comparison, Implies, Not, Or

        while isinstance(node, Not):
            node, pos = node.operand, not pos
        key = (id(node), pos)
        if key in self._memo:
            return self._memo[key]
        if isinstance(node, (And, Or, Implies)):
            left = self._walk(node.left, pos if not isinstance(node, Implies) else not pos)
            right = self._walk(node.right, pos)
            conj = isinstance(node, And) == pos if not isinstance(node, Implies) else not pos
            self._nodes.append(("and" if conj else "or", [left, right]))
            out = len(self._nodes) - 1
        else:
            if isinstance(node, BoolConst):
                leaf: tuple[str, Any] = ("const", np.inf if node.value == pos else -np.inf)
            elif isinstance(node, Comparison) and _linear(node) is not None:
                i, s, c = _linear(node)  # type: ignore[misc]
                leaf = ("lin", (i, s, c) if pos else (i, -s, -c))
            else:
                leaf = ("gen", node if pos else Not(node))
            self._leaves.append(leaf)
            out = -len(self._leaves)
        self._memo[key] = out
        return out


@dataclass(frozen=True, eq=False)
class _Signed:
    """A formula at a polarity; distinct by both (a repeated object keeps its identity)."""

    formula: Any
    positive: bool


def _distinct(formulas: Sequence[Any]) -> tuple[list[Any], np.ndarray]:
    """The distinct formulas (by identity, first seen first) and each formula's column among them:
    an unrolled spec repeats a few state formulas (the same objects) over many sub-formulae."""
    first: dict[Any, int] = {}
    unique: list[Any] = []
    for f in formulas:
        key = (id(f.formula), f.positive) if isinstance(f, _Signed) else id(f)
        if key not in first:
            first[key] = len(unique)
            unique.append(f)
    keys = [(id(f.formula), f.positive) if isinstance(f, _Signed) else id(f) for f in formulas]
    return unique, np.array([first[k] for k in keys], dtype=np.intp)


def _linear(p: Any) -> tuple[int, float, float] | None:
    """(i, s, c) with ρ(p) = s·x_i + c for ``signal ⋈ number`` / ``number ⋈ signal``, else None."""
    from stlc.syntax.ast import Number, SignalRef

    if isinstance(p.left, SignalRef) and isinstance(p.right, Number):
        x, c, signal_left = p.left, float(p.right.value), True
    elif isinstance(p.left, Number) and isinstance(p.right, SignalRef):
        x, c, signal_left = p.right, float(p.left.value), False
    else:
        return None
    up = (p.op in (">=", ">")) == signal_left            # ρ grows with the signal
    return (x.index, 1.0, -c) if up else (x.index, -1.0, c)
