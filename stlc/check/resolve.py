"""Name resolution, constant folding and type checking: one bottom-up pass per body.

Every expression is either *arithmetic* (a number at each time step) or a *formula*
(true/false at each step); the parent says which it wants, and a mismatch is reported
where the child is written.  A name that cannot be resolved has kind ``error``, which
fits anywhere, so one typo gives one message instead of a cascade.

The output tree uses the AST's own vocabulary: :class:`SignalRef` for signals,
:class:`Number` for constants (any all-constant arithmetic is folded, keeping the span
of what it replaced), and named formulas inlined as the very object their declaration
resolved to (a DAG, never a deep copy).
"""
from __future__ import annotations

import math
import operator
from collections.abc import Callable
from typing import NamedTuple

from stlc.check.bounds import FINITE_HINT, Show, bound_error, check_interval, check_literal, format_number
from stlc.check.names import Table, unknown_name
from stlc.check.walk import children
from stlc.errors import SpecError, SpecTypeError, SpecValueError
from stlc.syntax.ast import (
    Abs,
    Always,
    And,
    BinOp,
    BoolConst,
    Comparison,
    Eventually,
    Implies,
    Interval,
    Name,
    Neg,
    Node,
    Not,
    Number,
    Or,
    SignalRef,
    Until,
)

ARITH, FORMULA, ERROR = "arithmetic", "formula", "error"
_TEMPORAL = frozenset({Always, Eventually, Until})
_BINARY: dict[str, Callable[[float, float], float]] = {
    "+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv}


class Resolved(NamedTuple):
    """A resolved node, its kind, and its value when it is constant arithmetic."""

    node: Node
    kind: str
    value: float | None = None


def parts(node: Node) -> tuple[Node, ...]:
    """Children including interval bounds (bounds first), as the resolver visits them."""
    if type(node) in _TEMPORAL:
        return (node.interval.lo, node.interval.hi, *children(node))  # type: ignore[union-attr]
    return children(node)


# What each node type wants of its parts, in the order of parts().
_WANTS: dict[type, tuple[str, ...]] = {
    Always: ("constant", "constant", FORMULA), Eventually: ("constant", "constant", FORMULA),
    Until: ("constant", "constant", FORMULA, FORMULA),
    Not: (FORMULA,), And: (FORMULA,) * 2, Or: (FORMULA,) * 2, Implies: (FORMULA,) * 2,
    Neg: (ARITH,), Abs: (ARITH,), BinOp: (ARITH,) * 2, Comparison: (ARITH,) * 2,
}


class Resolver:
    """Resolves bodies against a :class:`Table`, appending every problem to ``errors``."""

    def __init__(self, table: Table, errors: list[SpecError], show: Show) -> None:
        self.table, self.errors, self.show = table, errors, show
        self.index = table.signal_index
        self.constants: dict[str, float] = {}
        self.formulas: dict[str, Resolved] = {}
        self.in_constant = False  # constants are resolved before formulas exist

    def resolve(self, root: Node, want: str) -> Resolved:
        """Post-order over the source tree with an explicit stack (specs nest deeply).

        A stack entry is (node, what its parent wants, its parts once expanded).
        """
        done: dict[int, Resolved] = {}
        stack: list[tuple[Node, str, tuple[Node, ...] | None]] = [(root, want, None)]
        while stack:
            node, wanted, kids = stack.pop()
            if kids is None:
                if id(node) in done:
                    continue
                kids = parts(node)
                if not kids:
                    done[id(node)] = self._leaf(node, wanted)
                    continue
                stack.append((node, wanted, kids))
                stack.extend((k, w, None) for k, w in zip(kids[::-1], _WANTS[type(node)][::-1]))
                continue
            done[id(node)] = self._combine(node, [done[id(k)] for k in kids])
        return done[id(root)]

    def _leaf(self, node: Node, want: str) -> Resolved:
        if isinstance(node, Number):
            ok = check_literal(node, self.errors)
            return Resolved(node, ARITH, node.value) if ok else Resolved(node, ERROR)
        if isinstance(node, Name):
            return self._name(node, want)
        return Resolved(node, FORMULA if isinstance(node, BoolConst) else ARITH)  # SignalRef

    def _combine(self, node: Node, kids: list[Resolved]) -> Resolved:
        if isinstance(node, (Neg, Abs, BinOp)):
            return self._arith(node, kids)
        if isinstance(node, (Always, Eventually, Until)):
            return self._temporal(node, kids)
        want = ARITH if isinstance(node, Comparison) else FORMULA  # and the Boolean operators
        for src, kid in zip(children(node), kids):
            if kid.kind != want:
                self.expect(src, kid, want, node)
        return Resolved(_rebuild(node, kids), FORMULA)

    def _name(self, node: Name, want: str) -> Resolved:
        kind = self.table.kind_of(node.id)
        if kind == "signal":
            return Resolved(SignalRef(node.id, self.index[node.id], node.span), ARITH)
        if kind == "constant":
            value = self.constants.get(node.id)  # missing: cyclic or broken, reported already
            if value is None:
                return Resolved(node, ERROR)
            return Resolved(Number(value, format_number(value), node.span), ARITH, value)
        if kind == "formula":
            if self.in_constant:
                self.errors.append(SpecTypeError(
                    f"a constant cannot use the formula `{node.id}`", node.span,
                    hint="constants are plain numbers, known before any trace"))
                return Resolved(node, ERROR)
            body = self.formulas.get(node.id)
            return body if body is not None and body.kind == FORMULA else Resolved(node, ERROR)
        self.errors.append(unknown_name(node.id, node.span, self.table, want))
        return Resolved(node, ERROR)

    def _arith(self, node: Node, kids: list[Resolved]) -> Resolved:
        if not all([self.expect(s, k, ARITH, node) for s, k in zip(children(node), kids)]):
            return Resolved(node, ERROR)
        rebuilt = _rebuild(node, kids)
        if isinstance(node, BinOp) and node.op == "/" and kids[1].value == 0:
            self.errors.append(SpecValueError(
                "division by a constant zero", node.right.span or node.span,
                hint=f"`{self.show(node.right)}` is 0 whatever the trace; divide by a non-zero "
                     "constant"))
            return Resolved(rebuilt, ERROR)
        values = [k.value for k in kids]
        if any(v is None for v in values):
            return Resolved(rebuilt, ARITH)
        value = _evaluate(node, values)  # type: ignore[arg-type]
        if not math.isfinite(value):
            self.errors.append(SpecValueError(
                f"`{self.show(node)}` is not a finite number (it overflows to {value})",
                node.span, hint=FINITE_HINT))
            return Resolved(rebuilt, ERROR)
        return Resolved(Number(value, format_number(value), node.span), ARITH, value)

    def _temporal(self, node: Always | Eventually | Until, kids: list[Resolved]) -> Resolved:
        srcs = parts(node)
        bounds = [self._bound(src, kid) for src, kid in zip(srcs[:2], kids[:2])]
        for src, kid in zip(srcs[2:], kids[2:]):
            self.expect(src, kid, FORMULA, node)
        interval = check_interval(node.interval, bounds[0], bounds[1], self.show, self.errors)
        return Resolved(_rebuild(node, kids[2:], interval), FORMULA)

    def _bound(self, src: Node, kid: Resolved) -> float | None:
        if kid.kind == ERROR:
            return None
        if kid.kind == FORMULA or kid.value is None:
            self.errors.append(bound_error(src, self.describe(src, kid)))
            return None
        return kid.value

    # ----------------------------------------------------------------------- types
    def expect(self, src: Node, kid: Resolved, want: str, parent: Node | None) -> bool:
        """True when ``kid`` has kind ``want``; else report (once) and return False."""
        if kid.kind == want:
            return True
        if kid.kind != ERROR:
            self.errors.append(self.type_error(src, kid, want, parent))
        return False

    def type_error(self, src: Node, kid: Resolved, want: str, parent: Node | None) -> SpecError:
        found = self.describe(src, kid)
        if want == FORMULA:
            return SpecTypeError(f"expected a formula, found {found}", src.span,
                                 hint=f"compare it, e.g. `{self.show(src)} <= 1`")
        if isinstance(parent, Abs):
            hint = "abs() takes a number: compare its result instead, e.g. `abs(x) <= 1`"
        elif isinstance(parent, Comparison):
            hint = ("both sides of a comparison are numbers; combine formulas with `and`/`or` "
                    "(a range is written `a <= x <= b`)")
        else:
            hint = ("formulas are true or false, not numbers: do the arithmetic on signals and "
                    "compare the result, e.g. `x + 1 <= 2`")
        return SpecTypeError(f"expected an arithmetic expression, found {found}", src.span,
                             hint=hint)

    def describe(self, src: Node, kid: Resolved) -> str:
        """'the signal `x`', 'the formula `region1`', 'the arithmetic expression `x + 1`'."""
        if isinstance(src, Name):
            return f"the {self.table.kind_of(src.id)} `{src.id}`"
        if isinstance(src, BoolConst):
            return f"`{self.show(src)}`"
        what = "formula" if kid.kind == FORMULA else "arithmetic expression"
        if kid.kind == ARITH and kid.value is not None:
            what = "number"
        return f"the {what} `{self.show(src)}`"


def _rebuild(node: Node, kids: list[Resolved], interval: Interval | None = None) -> Node:
    """``node`` with resolved children (itself when nothing changed: keeps sharing).

    Built with the constructor, field by field: ``dataclasses.replace`` costs several
    times more, and a big spec rebuilds tens of thousands of nodes.
    """
    new = [k.node for k in kids]
    if interval is None and all(a is b for a, b in zip(new, children(node))):
        return node
    if isinstance(node, (Always, Eventually)):
        return type(node)(interval or node.interval, new[0], node.span)
    if isinstance(node, Until):
        return Until(interval or node.interval, new[0], new[1], node.span)
    if isinstance(node, (Not, Neg, Abs)):
        return type(node)(new[0], node.span)
    if isinstance(node, (BinOp, Comparison)):
        return type(node)(node.op, new[0], new[1], node.span)
    if isinstance(node, (And, Or, Implies)):
        return type(node)(new[0], new[1], node.span)
    return node


def _evaluate(node: Node, values: list[float]) -> float:
    try:
        if isinstance(node, Neg):
            return -values[0]
        if isinstance(node, Abs):
            return abs(values[0])
        assert isinstance(node, BinOp)
        return _BINARY[node.op](values[0], values[1])
    except OverflowError:
        return math.inf
