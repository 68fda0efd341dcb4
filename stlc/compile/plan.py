"""Lowering of a resolved formula into a flat plan: one op per array operation.

The checker hands over a tree; every backend wants a straight list it can run
top to bottom.  :func:`lower` walks the tree once with an explicit stack (a
spec may nest thousands of ``not``s), pushes negations down to the predicates
(negation normal form: ``not (l <= r)`` *is* ``l > r``, bit for bit, so almost
no ``neg`` pass survives) and hash-conses the ops on ``(kind, args, params)``
so that a sub-formula written twice is computed once.  The simplifications are
all exact in both semantics (robustness to the last bit, Booleans exactly):

* ``not not p`` → ``p``; ``not`` of a comparison flips the operator;
* ``p and true`` → ``p``, ``p and false`` → ``false`` (dually for ``or``);
* ``G[a,b] G[c,d] p`` → ``G[a+c,b+d] p``; ``G[0,0] p`` → ``p``; a temporal
  operator over a constant is that constant;
* ``p U[0,0] q`` → ``q``; ``true U[a,b] q`` → ``F[a,b] q``; ``false U[0,b] q`` → ``q``;
  ``p U[a,b] true`` → ``G[0,a-1] p``.

:func:`stlc.compile.schedule.schedule` then decides which time steps every op
must produce.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from stlc.syntax.ast import (
    Abs,
    Always,
    And,
    BinOp,
    BoolConst,
    Comparison,
    Eventually,
    Implies,
    Neg,
    Not,
    Number,
    Or,
    SignalRef,
    Until,
    interval_bounds,
)

SIGNAL, CONST = "signal", "const"
ARITH = ("add", "sub", "mul", "div", "neg", "abs")
POINTWISE_FORMULA = ("pred", "not", "and", "or")
TEMPORAL = ("always", "eventually")
FLIP = {"<=": ">", "<": ">=", ">=": "<", ">": "<="}
_BINOPS = {"+": "add", "-": "sub", "*": "mul", "/": "div"}


@dataclass(frozen=True)
class Op:
    """One array operation.  ``args`` index earlier ops of the same plan.

    ``value``/``truth`` are a constant's robustness and Boolean value (``truth`` is
    None for an arithmetic constant); ``cmp`` is a predicate's operator (robustness
    ``r - l`` for ``<=``/``<``, ``l - r`` for ``>=``/``>``); ``lo``/``hi`` are a
    temporal operator's bounds.
    """

    kind: str
    args: tuple[int, ...] = ()
    index: int = -1
    value: float = 0.0
    truth: bool | None = None
    cmp: str = ""
    lo: int = 0
    hi: int = 0
    node: object = field(default=None, compare=False, hash=False, repr=False)
    """A predicate's source ``Comparison`` (for error messages; the first one when shared)."""

    @property
    def is_const(self) -> bool:
        return self.kind == CONST


@dataclass(frozen=True)
class Plan:
    """Ops in topological order (arguments first) and the ops the caller wants."""

    ops: tuple[Op, ...]
    roots: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.ops)

    def uses(self) -> list[int]:
        """How many ops (and roots) read each op: the executors free buffers by it."""
        count = [0] * len(self.ops)
        for op in self.ops:
            for a in op.args:
                count[a] += 1
        for r in self.roots:
            count[r] += 1
        return count

    def signals(self) -> list[int]:
        """The signal indices the plan reads (sorted)."""
        return sorted({op.index for op in self.ops if op.kind == SIGNAL})


class _Builder:
    """Hash-consing constructor of ops with the exact simplifications above."""

    def __init__(self) -> None:
        self.ops: list[Op] = []
        self._ids: dict[Op, int] = {}

    def add(self, op: Op) -> int:
        found = self._ids.get(op)
        if found is None:
            found = self._ids[op] = len(self.ops)
            self.ops.append(op)
        return found

    def const(self, value: float, truth: bool | None) -> int:
        return self.add(Op(CONST, value=float(value), truth=truth))

    def _is(self, i: int, truth: bool) -> bool:
        op = self.ops[i]
        return op.is_const and op.truth is truth and op.value == (math.inf if truth else -math.inf)

    def junction(self, kind: str, a: int, b: int) -> int:
        """``and`` (min) / ``or`` (max), commutative, with ±inf absorbed."""
        unit, zero = (True, False) if kind == "and" else (False, True)
        if a == b or self._is(b, unit) or self._is(a, zero):
            return a
        if self._is(a, unit) or self._is(b, zero):
            return b
        x, y = self.ops[a], self.ops[b]
        if x.is_const and y.is_const:
            pick = min if kind == "and" else max
            both = (x.truth and y.truth) if kind == "and" else (x.truth or y.truth)
            return self.const(pick(x.value, y.value), bool(both))
        return self.add(Op(kind, (min(a, b), max(a, b))))

    def negate(self, a: int) -> int:
        op = self.ops[a]
        if op.kind == "not":
            return op.args[0]
        if op.is_const:
            return self.const(-op.value, not op.truth)
        return self.add(Op("not", (a,)))

    def temporal(self, kind: str, a: int, lo: int, hi: int) -> int:
        op = self.ops[a]
        if (lo, hi) == (0, 0) or op.is_const:
            return a
        if op.kind == kind:  # G[a,b] G[c,d] p == G[a+c, b+d] p, exactly
            return self.temporal(kind, op.args[0], lo + op.lo, hi + op.hi)
        return self.add(Op(kind, (a,), lo=lo, hi=hi))

    def until(self, p: int, q: int, lo: int, hi: int) -> int:
        if hi == 0 or self._is(q, False):
            return q
        if self._is(p, True):
            return self.temporal("eventually", q, lo, hi)
        if self._is(p, False):
            return q if lo == 0 else p
        if self._is(q, True):
            return self.temporal("always", p, 0, lo - 1) if lo > 0 else q
        return self.add(Op("until", (p, q), lo=lo, hi=hi))

    def arith(self, kind: str, args: tuple[int, ...]) -> int:
        ops = [self.ops[a] for a in args]
        if all(o.is_const for o in ops):
            return self.const(_fold(kind, [o.value for o in ops]), None)
        return self.add(Op(kind, args))

    def pred(self, cmp: str, left: int, right: int, node: object = None) -> int:
        lo, ro = self.ops[left], self.ops[right]
        if lo.is_const and ro.is_const:
            lv, rv = lo.value, ro.value
            rho = rv - lv if cmp in ("<=", "<") else lv - rv
            truth = {"<=": lv <= rv, "<": lv < rv, ">=": lv >= rv, ">": lv > rv}[cmp]
            return self.const(rho, truth)
        return self.add(Op("pred", (left, right), cmp=cmp, node=node))


def predicate_checks(plan: Plan) -> tuple[dict[int, int], tuple[tuple[str, str], ...]]:
    """The NaN rule for predicates: which ops to test, and how to name each test's predicate.

    A predicate side computed by arithmetic (``x / y``) can be ±inf or NaN on a finite trace;
    such a side is tested right after it is computed.  Returns {side op: check id} and, per
    check id, (``line:col`` of the predicate, its printed text).  Plain signals and constants
    are finite already (the trace check, the compiler), so most specs have no checks at all.
    """
    from stlc.syntax.printer import to_text

    sides: dict[int, int] = {}
    named: list[tuple[str, str]] = []
    for op in plan.ops:
        if op.kind != "pred":
            continue
        for a in op.args:
            if plan.ops[a].kind in ARITH and a not in sides:
                sides[a] = len(named)
                span = getattr(op.node, "span", None)
                where = f"{span.line}:{span.column}" if span is not None else "?:?"
                named.append((where, _short(to_text(op.node)) if op.node is not None else "?"))
    return sides, tuple(named)


def _short(text: str, limit: int = 60, parens: int = 8) -> str:
    """A predicate's text for a message: at most ``limit`` characters and ``parens`` '('."""
    cut = min(len(text), limit)
    opened = [i for i, ch in enumerate(text) if ch == "("]
    if len(opened) > parens:
        cut = min(cut, opened[parens])
    return text if cut == len(text) else text[:cut].rstrip() + " …"


def _fold(kind: str, v: list[float]) -> float:
    """Constant arithmetic with IEEE semantics (x/0 = ±inf, as on arrays)."""
    import numpy as np

    with np.errstate(all="ignore"):
        a = np.float64(v[0])
        if kind == "neg":
            return float(-a)
        if kind == "abs":
            return float(abs(a))
        b = np.float64(v[1])
        return float({"add": a + b, "sub": a - b, "mul": a * b, "div": a / b}[kind])


def _children(node: object, positive: bool) -> list[tuple[object, bool]]:
    """The operands of ``node`` and the polarity each is lowered with."""
    if isinstance(node, (SignalRef, Number, BoolConst)):
        return []
    if isinstance(node, (Neg, Abs)):
        return [(node.operand, True)]
    if isinstance(node, (BinOp, Comparison)):
        return [(node.left, True), (node.right, True)]
    if isinstance(node, Not):
        return [(node.operand, not positive)]
    if isinstance(node, (And, Or)):
        return [(node.left, positive), (node.right, positive)]
    if isinstance(node, Implies):
        return [(node.left, not positive), (node.right, positive)]
    if isinstance(node, (Always, Eventually)):
        return [(node.operand, positive)]
    if isinstance(node, Until):
        return [(node.left, True), (node.right, True)]
    raise TypeError(f"cannot compile node {type(node).__name__}: {node!r}"[:200])


def _build(b: _Builder, node: object, positive: bool, args: list[int]) -> int:
    """The op for ``node`` (with polarity) once its operands are lowered."""
    if isinstance(node, SignalRef):
        return b.add(Op(SIGNAL, index=int(node.index)))
    if isinstance(node, Number):
        return b.const(float(node.value), None)
    if isinstance(node, BoolConst):
        truth = bool(node.value) == positive
        return b.const(math.inf if truth else -math.inf, truth)
    if isinstance(node, Neg):
        return b.arith("neg", (args[0],))
    if isinstance(node, Abs):
        return b.arith("abs", (args[0],))
    if isinstance(node, BinOp):
        return b.arith(_BINOPS[node.op], (args[0], args[1]))
    if isinstance(node, Comparison):
        return b.pred(node.op if positive else FLIP[node.op], args[0], args[1], node)
    if isinstance(node, Not):
        return args[0]
    if isinstance(node, (And, Or, Implies)):
        # De Morgan: not (a and b) = not a or not b; a implies b = not a or b
        conj = positive if isinstance(node, And) else not positive
        return b.junction("and" if conj else "or", args[0], args[1])
    lo, hi = interval_bounds(node.interval)  # type: ignore[attr-defined]
    if isinstance(node, (Always, Eventually)):
        kind = "always" if isinstance(node, Always) == positive else "eventually"
        return b.temporal(kind, args[0], lo, hi)
    op = b.until(args[0], args[1], lo, hi)
    return op if positive else b.negate(op)


def lower(roots: Sequence[object], negate: Sequence[bool] | None = None) -> Plan:
    """Lower formulas (resolved AST nodes) into one plan sharing common sub-trees.

    ``negate[i]`` lowers ``not roots[i]`` instead (the flags want failures of G
    sub-formulas).  Iterative post-order; nodes reached twice (named formulas
    inlined by reference) are lowered once, keyed by identity, so DAG-shaped
    input costs its size, not its unfolded size.

    >>> from stlc.syntax.ast import Comparison, Not, Number, SignalRef
    >>> x = SignalRef("x", 0)
    >>> plan = lower([Not(Not(Comparison("<=", x, Number(1.0))))])
    >>> [op.kind for op in plan.ops]
    ['signal', 'const', 'pred']
    """
    b = _Builder()
    memo: dict[tuple[int, bool], int] = {}
    keep: list[object] = []  # keep nodes alive so their ids stay unique
    out = []
    for k, root in enumerate(roots):
        positive = not (negate[k] if negate else False)
        stack: list[tuple[object, bool, bool]] = [(root, positive, False)]
        while stack:
            node, pol, ready = stack.pop()
            key = (id(node), pol)
            if key in memo:
                continue
            kids = _children(node, pol)
            if not ready:
                stack.append((node, pol, True))
                stack.extend((c, p, False) for c, p in reversed(kids) if (id(c), p) not in memo)
                continue
            keep.append(node)
            memo[key] = _build(b, node, pol, [memo[(id(c), p)] for c, p in kids])
        out.append(memo[(id(root), positive)])
    return Plan(tuple(b.ops), tuple(out))


def horizon(node: object) -> int:
    """hrz(node) as in DESIGN.md (until: b + max(hrz p, hrz q)), iteratively."""
    memo: dict[int, int] = {}
    keep: list[object] = []
    stack: list[tuple[object, bool]] = [(node, False)]
    while stack:
        n, ready = stack.pop()
        if id(n) in memo:
            continue
        kids = [c for c, _ in _children(n, True)]
        if not ready:
            stack.append((n, True))
            stack.extend((c, False) for c in kids if id(c) not in memo)
            continue
        keep.append(n)
        inner = max((memo[id(c)] for c in kids), default=0)
        if isinstance(n, (Always, Eventually, Until)):
            inner += interval_bounds(n.interval)[1]
        memo[id(n)] = inner
    return memo[id(node)]
