"""Printed formulas for ``CompiledSpec.subformulas``.

Uses the project printer (:func:`stlc.syntax.printer.to_text`) when it exists;
otherwise a small fully parenthesised printer, iterative so deep formulas print.
"""
from __future__ import annotations

from stlc.syntax.ast import (
    Abs, Always, And, BinOp, BoolConst, Comparison, Eventually, Implies, Neg, Not,
    Number, Or, SignalRef, Until, interval_bounds,
)


def to_text(node: object) -> str:
    """The formula as spec text.

    >>> from stlc.syntax.ast import Comparison, Number, SignalRef
    >>> to_text(Comparison("<=", SignalRef("x", 0), Number(1.0, "1")))
    'x <= 1'
    """
    try:
        from stlc.syntax.printer import to_text as project_printer
    except ImportError:
        return fallback_text(node)
    return project_printer(node)  # type: ignore[arg-type]


def _parts(node: object) -> list[object]:
    if isinstance(node, (Neg, Abs, Not, Always, Eventually)):
        return [node.operand]
    if isinstance(node, (BinOp, Comparison, And, Or, Implies, Until)):
        return [node.left, node.right]
    return []


def _join(node: object, kids: list[str]) -> str:
    if isinstance(node, SignalRef):
        return node.name
    if isinstance(node, Number):
        return node.text or repr(float(node.value))
    if isinstance(node, BoolConst):
        return "true" if node.value else "false"
    if isinstance(node, Neg):
        return f"-{kids[0]}"
    if isinstance(node, Abs):
        return f"abs({kids[0]})"
    if isinstance(node, Not):
        return f"not {kids[0]}"
    if isinstance(node, (Always, Eventually)):
        lo, hi = interval_bounds(node.interval)
        return f"{'G' if isinstance(node, Always) else 'F'}[{lo},{hi}] {kids[0]}"
    if isinstance(node, Until):
        lo, hi = interval_bounds(node.interval)
        return f"({kids[0]} U[{lo},{hi}] {kids[1]})"
    op = {And: "and", Or: "or", Implies: "implies"}.get(type(node))  # type: ignore[call-overload]
    if op is None:
        op = node.op  # type: ignore[attr-defined]
    text = f"{kids[0]} {op} {kids[1]}"
    return text if isinstance(node, Comparison) else f"({text})"


def fallback_text(node: object) -> str:
    """Fully parenthesised text of ``node`` (post-order, explicit stack)."""
    done: dict[int, str] = {}
    stack: list[tuple[object, bool]] = [(node, False)]
    while stack:
        n, ready = stack.pop()
        if id(n) in done:
            continue
        if not ready:
            stack.append((n, True))
            stack.extend((c, False) for c in _parts(n) if id(c) not in done)
            continue
        done[id(n)] = _join(n, [done[id(c)] for c in _parts(n)])
    return done[id(node)]
