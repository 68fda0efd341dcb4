"""Few-call evaluation of state formulas on one state per row (the tracker's hot path).

At N ≈ 100 rows a numpy call costs ~1 µs whatever it does, so the tracker needs
few calls, not few flops.  Two exact tricks:

* **Predicates in one compare.**  Every ``signal op const`` predicate becomes
  ``s·x_i <= c'`` with ``s = ±1``: ``x >= c`` is ``-x <= -c`` and, on floats,
  ``a < c`` is ``a <= nextafter(c, -inf)``.  ``x @ S`` (one ±1 per column) gathers
  the signed signals exactly — each output is ``±x_i`` plus zeros — and one
  ``less_equal`` evaluates them all.  Other predicates get their own ufunc steps.
* **And/or by table.**  With at most 16 predicate bits the whole and/or DAG is a
  truth table built once; per step the bits are packed (``np.packbits``) and looked
  up: one call whatever the DAG.  Larger DAGs are counted: an n-ary ``and`` of k
  inputs holds iff their 0/1 sum is k, an ``or`` iff it is >= 1, one 0/1 matmul and
  one compare per level (sums of a few thousand 0/1 doubles are exact).  The same
  counting builds the truth tables.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from stlc.compile.kernels_numpy import NonFinite
from stlc.compile.plan import Plan, predicate_checks

Step = tuple[Callable[..., Any], tuple[Any, ...]]
_ARITH = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide,
          "neg": np.negative, "abs": np.absolute}
_CMP = {"<=": np.less_equal, "<": np.less, ">=": np.greater_equal, ">": np.greater}
_MIRROR = {"<=": ">=", "<": ">", ">=": "<=", ">": "<"}


def signed_bound(cmp: str, c: float) -> tuple[float, float]:
    """(s, c') with ``x cmp c`` ⟺ ``s·x <= c'`` for every finite float x."""
    if cmp in ("<=", "<"):
        s, bound = 1.0, c
    else:
        s, bound = -1.0, -c
    if cmp in ("<", ">"):
        bound = math.nextafter(bound, -math.inf)
    return s, bound


class Gates:
    """An and/or DAG over input columns, evaluated level by level by counting.

    ``nodes[k] = (kind, children)`` with children indexing inputs (``< n_inputs``)
    or earlier nodes (``n_inputs + j``); ``outputs`` index the same space.
    """

    def __init__(self, n_inputs: int, nodes: Sequence[tuple[str, list[int]]],
                 outputs: Sequence[int], N: int) -> None:
        self.nodes, self.outputs = list(nodes), list(outputs)
        live = _reachable(n_inputs, nodes, outputs)
        level = [0] * (n_inputs + len(nodes))
        for k, (_, kids) in enumerate(nodes):
            if live[k]:
                level[n_inputs + k] = 1 + max(level[c] for c in kids)
        depth = max([level[o] for o in outputs] + [0])
        col = {i: i for i in range(n_inputs)}
        self.levels: list[tuple[np.ndarray, np.ndarray, int, int]] = []
        width = n_inputs
        for lv in range(1, depth + 1):
            group = [k for k in range(len(nodes)) if live[k] and level[n_inputs + k] == lv]
            W, thr = np.zeros((width, len(group))), np.zeros(len(group))
            for g, k in enumerate(group):
                kind, kids = nodes[k]
                for c in kids:
                    W[col[c], g] += 1.0
                thr[g] = len(kids) if kind == "and" else 1.0
                col[n_inputs + k] = width + g
            self.levels.append((W, thr, width, width + len(group)))
            width += len(group)
        self.V = np.zeros((N, width))
        self.out_cols = np.array([col[o] for o in outputs], dtype=np.intp)
        last = self.levels[-1] if self.levels else None
        # the common case: the outputs are the last level, in order -> write them directly
        self.direct = last is not None and list(self.out_cols) == list(range(last[2], last[3]))

    def run(self, out: np.ndarray) -> None:
        """Evaluate into ``out`` (N, len(outputs)) bool; inputs must be in ``V[:, :n]``."""
        V = self.V
        levels = self.levels[:-1] if self.direct else self.levels
        for W, thr, start, stop in levels:
            np.greater_equal(V[:, :start] @ W, thr, out=V[:, start:stop])
        if self.direct:
            W, thr, start, _ = self.levels[-1]
            np.greater_equal(V[:, :start] @ W, thr, out=out)
        else:
            np.greater(V[:, self.out_cols], 0.5, out=out)


def _reachable(n_inputs: int, nodes: Sequence[tuple[str, list[int]]], outputs: Sequence[int]) -> list[bool]:
    live = [False] * len(nodes)
    stack = [o - n_inputs for o in outputs if o >= n_inputs]
    while stack:
        k = stack.pop()
        if not live[k]:
            live[k] = True
            stack.extend(c - n_inputs for c in nodes[k][1] if c >= n_inputs)
    return live


def _flatten(nodes: list[tuple[str, list[int]]], uses: list[int], n_in: int) -> None:
    """Merge a junction into its same-kind parent when the parent is its only reader."""
    for kind, kids in nodes:
        changed = True
        while changed:
            changed = False
            for c in list(kids):
                if c >= n_in and nodes[c - n_in][0] == kind and uses[c] == 1:
                    kids.remove(c)
                    kids.extend(nodes[c - n_in][1])
                    uses[c] = 0
                    changed = True


#: up to this many predicate bits, a DAG is a precomputed truth table (2**bits rows).
MAX_TABLE_BITS = 16


def pack(bits: np.ndarray) -> np.ndarray:
    """Row codes ``sum_p bits[:, p] << p`` of a bool (N, P <= 16) array, in two calls."""
    packed = np.packbits(bits, axis=1, bitorder="little")
    if packed.shape[1] == 0:
        return np.zeros(bits.shape[0], dtype=np.intp)
    if packed.shape[1] == 1:
        return packed[:, 0]
    return packed.view("<u2")[:, 0]


def truth_table(n_bits: int, nodes: Sequence[tuple[str, list[int]]], outputs: Sequence[int]) -> np.ndarray:
    """The outputs of the DAG for every assignment of its input bits: (2**n_bits, outputs)."""
    rows = 1 << n_bits
    gates = Gates(n_bits, nodes, outputs, rows)
    gates.V[:, :n_bits] = (np.arange(rows)[:, None] >> np.arange(n_bits)) & 1
    table = np.zeros((rows, len(outputs)), bool)
    gates.run(table)
    return table


class DagEvaluator:
    """An and/or DAG over input bits: a truth-table lookup when small, counting gates else."""

    def __init__(self, n_bits: int, nodes: list[tuple[str, list[int]]], outputs: list[int],
                 N: int, uses: list[int] | None = None) -> None:
        if uses is not None:
            _flatten(nodes, uses, n_bits)
        self.table = truth_table(n_bits, nodes, outputs) if n_bits <= MAX_TABLE_BITS else None
        self.gates = None if self.table is not None else Gates(n_bits, nodes, outputs, N)
        self.n_bits = n_bits

    def __call__(self, bits: np.ndarray) -> np.ndarray:
        """(N, outputs) bool for (N, n_bits) bool inputs."""
        if self.table is not None:
            out: np.ndarray = self.table[pack(bits)]
            return out
        assert self.gates is not None
        self.gates.V[:, :self.n_bits] = bits
        out = np.zeros((bits.shape[0], len(self.gates.out_cols)), bool)
        self.gates.run(out)
        return out


def _leaves(plan: Plan) -> tuple[list[tuple[int, int, float, float]], list[int], list[int]]:
    """Predicates ``signal op const`` as (op, signal, s, c'); other predicates; constants."""
    simple, general, consts = [], [], []
    for i, op in enumerate(plan.ops):
        if op.kind == "pred":
            lhs, rhs = (plan.ops[a] for a in op.args)
            if lhs.kind == "signal" and rhs.is_const:
                simple.append((i, lhs.index, *signed_bound(op.cmp, rhs.value)))
            elif rhs.kind == "signal" and lhs.is_const:
                simple.append((i, rhs.index, *signed_bound(_MIRROR[op.cmp], lhs.value)))
            else:
                general.append(i)
        elif op.is_const and op.truth is not None:
            consts.append(i)
    return simple, general, consts


def _junctions(plan: Plan, col: dict[int, int], n_in: int) -> tuple[list[tuple[str, list[int]]], list[int]]:
    """The and/or ops as DAG nodes over the leaf columns, and each column's reader count."""
    nodes: list[tuple[str, list[int]]] = []
    for i, op in enumerate(plan.ops):
        if op.kind in ("and", "or"):
            col[i] = n_in + len(nodes)
            nodes.append((op.kind, [col[a] for a in op.args]))
        elif op.kind == "not":
            raise ValueError("negation left in a state formula after lowering")
    uses = [0] * (n_in + len(nodes))
    for _, kids in nodes:
        for c in kids:
            uses[c] += 1
    for r in plan.roots:
        uses[col[r]] += 2                                   # roots are never merged away
    return nodes, uses


class StateFormulas:
    """The flags plan (pointwise state formulas): matmul + compare, then table or gates.

    With at most :data:`MAX_TABLE_BITS` predicate bits, :meth:`codes` gives per row
    ``code·M`` (``code`` = the packed predicate bits, from one 0/1 ``dot``: exact sums
    of powers of two); ``table[code·M + j]`` is root j.
    """

    def __init__(self, plan: Plan, n_signals: int, N: int) -> None:
        ops = plan.ops
        simple, general, consts = _leaves(plan)
        leaves = [s[0] for s in simple] + general + consts
        col = {op_id: k for k, op_id in enumerate(leaves)}
        n_in, M = len(leaves), len(plan.roots)
        nodes, uses = _junctions(plan, col, n_in)
        self.dag = DagEvaluator(n_in, nodes, [col[r] for r in plan.roots], N, uses)
        self.table = None if self.dag.table is None else self.dag.table.reshape(-1)
        self.S = np.zeros((n_signals, len(simple)))
        for k, (_, idx, sgn, _) in enumerate(simple):
            self.S[idx, k] = sgn
        self.bound = np.array([s[3] for s in simple])
        self.n_simple, self.n_bits, self.M = len(simple), n_in, M
        self.bits = np.zeros((N, n_in), bool)
        for i in consts:
            self.bits[:, col[i]] = bool(ops[i].truth)
        self.weights = (2.0 ** np.arange(n_in) * M)[:, None]
        self.columns = np.arange(M)
        self.x = np.zeros((N, n_signals))
        self.checks: tuple[tuple[str, str], ...] = ()
        self.steps = self._general_steps(plan, general, col)

    def _bits(self, x: np.ndarray) -> None:
        if self.n_simple:
            np.less_equal(np.dot(x, self.S), self.bound, out=self.bits[:, :self.n_simple])
        if self.steps:
            np.copyto(self.x, x, casting="unsafe")
            for f, args in self.steps:
                f(*args)

    def codes(self, x: np.ndarray) -> np.ndarray:
        """(N, 1) float ``code·M`` (exact integers) for the flat truth table."""
        self._bits(x)
        codes: np.ndarray = np.dot(self.bits, self.weights)
        return codes

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The roots on states ``x`` (N, n): (N, M) bool."""
        if self.table is not None:
            roots: np.ndarray = self.table.take((self.codes(x) + self.columns).astype(np.intp))
            return roots
        self._bits(x)
        return self.dag(self.bits)

    def _general_steps(self, plan: Plan, general: list[int], col: dict[int, int]) -> list[Step]:
        """Ufunc steps for predicates over arithmetic, writing their bit columns; a side
        computed by arithmetic is tested finite (``checks``: the NaN rule, plan.predicate_checks)."""
        steps: list[Step] = []
        sides, self.checks = predicate_checks(plan)
        value: dict[int, Any] = {}
        need = set(general)
        for i in range(len(plan.ops) - 1, -1, -1):
            if i in need:
                need.update(plan.ops[i].args)
        for i, op in enumerate(plan.ops):
            if i not in need:
                continue
            if op.kind == "signal":
                value[i] = self.x[:, op.index]
            elif op.is_const:
                value[i] = op.value
            else:
                dest = self.bits[:, col[i]] if op.kind == "pred" else np.zeros(self.x.shape[0])
                f = _CMP[op.cmp] if op.kind == "pred" else _ARITH[op.kind]
                steps.append((f, (*(value[a] for a in op.args), dest)))
                value[i] = dest
                if i in sides:
                    steps.append((_require_finite, (dest, sides[i])))
        return steps


def _require_finite(v: np.ndarray, check: int) -> None:
    """Raise NonFinite (row, check) at the first NaN/inf of one value per row."""
    if math.isfinite(float(np.add.reduce(v))):    # no errstate: it alone costs ~1 µs per call
        return
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        raise NonFinite(check, int(bad[0]), 0, float(v[bad[0]]))
