"""Where a predicate on one signal changes truth: the values a box for that signal must contain.

stlc measures a spec's margins and its observations' scale against the signals' ranges; for a
signal the plant leaves unbounded, the spec's own thresholds are what mark its range.  A region
is most often written ``abs(px - 14) <= 0.25``: its truth turns at 13.75 and 14.25, not at a
constant read off the text.  The predicate's two sides, as functions of the one signal, are
piecewise affine wherever they use + − ×constant /constant and abs; between the kinks of the abs
(found the same way, inside out) the difference is affine and has at most one root.  Predicates
on several signals, or not piecewise affine (x·x), give none.
"""
from __future__ import annotations

import itertools
import math
from typing import Any

from stlc.syntax.ast import Abs, BinOp, Comparison, Neg, Number, SignalRef
from stlc.syntax.walk import iter_nodes


def crossings(predicate: Comparison) -> tuple[int, list[float]] | None:
    """(signal index, the sorted values where ``predicate`` changes truth), or None."""
    used = {n.index for n in iter_nodes(predicate) if isinstance(n, SignalRef)}
    if len(used) != 1:
        return None
    (index,) = used
    if not (_affine(predicate.left) and _affine(predicate.right)):
        return None   # x·x·x sampled at −1, 0, 1 looks affine: say so from the formula, not samples

    def difference(x: float) -> float:
        return _value(predicate.left, x) - _value(predicate.right, x)

    try:
        kinks = _kinks(predicate.left) + _kinks(predicate.right)
        roots = _roots(difference, kinks)
    except (ValueError, ZeroDivisionError, OverflowError):
        return None
    return (index, roots) if roots else None


def spec_constants(spec: Any) -> dict[int, set[float]]:
    """Signal index → the values at which a predicate on that signal alone changes truth
    (``2*x + 1 <= 9`` gives x: 4, ``abs(x - 3) <= 1`` x: 2 and 4; :mod:`stlc.check.crossings`)."""
    out: dict[int, set[float]] = {}
    for node in iter_nodes(spec.checked.formula):
        found = crossings(node) if isinstance(node, Comparison) else None
        if found is not None:
            out.setdefault(found[0], set()).update(found[1])
    return out


def _kinks(node: Any) -> list[float]:
    """The signal values where an abs inside ``node`` bends (inner ones first)."""
    if isinstance(node, Abs):
        inner = _kinks(node.operand)
        return inner + _roots(lambda x: _value(node.operand, x), inner)
    if isinstance(node, Neg):
        return _kinks(node.operand)
    if isinstance(node, BinOp):
        return _kinks(node.left) + _kinks(node.right)
    return []


def _roots(f: Any, kinks: list[float]) -> list[float]:
    """The roots of ``f``, affine between consecutive ``kinks``; ValueError where it is not."""
    points = sorted(set(kinks))
    edges = [-math.inf, *points, math.inf]
    found: set[float] = set()
    for a, b in itertools.pairwise(edges):
        x0, x1, x2 = _samples(a, b)
        f0, f1, f2 = f(x0), f(x1), f(x2)
        slope = (f1 - f0) / (x1 - x0)
        if not math.isclose((f2 - f1) / (x2 - x1), slope, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError("not piecewise affine")
        if slope == 0:
            continue
        root = x0 - f0 / slope
        root -= f(root) / slope                        # one refinement: 0.1, not 0.0999…87
        if a <= root <= b:
            found.add(float(root))
    found.update(k for k in points if f(k) == 0)      # a touch at a kink
    return sorted(found)


def _samples(a: float, b: float) -> tuple[float, float, float]:
    if math.isinf(a) and math.isinf(b):
        return -1.0, 0.0, 1.0
    if math.isinf(a):
        return b - 3.0, b - 2.0, b - 1.0
    if math.isinf(b):
        return a + 1.0, a + 2.0, a + 3.0
    step = (b - a) / 4
    return a + step, a + 2 * step, a + 3 * step


def _has_signal(node: Any) -> bool:
    return any(isinstance(n, SignalRef) for n in iter_nodes(node))


def _affine(node: Any) -> bool:
    """Whether ``node`` is piecewise affine in its signal by its form: a product or quotient has
    the signal on one side at most, and never in a divisor."""
    for n in iter_nodes(node):
        if isinstance(n, BinOp) and ((n.op == "*" and _has_signal(n.left) and _has_signal(n.right))
                                     or (n.op == "/" and _has_signal(n.right))):
            return False
    return True


def _value(node: Any, x: float) -> float:
    """An arithmetic node with its one signal at x (Number, SignalRef, −, + − * /, abs)."""
    if isinstance(node, Number):
        return float(node.value)
    if isinstance(node, SignalRef):
        return x
    if isinstance(node, Neg):
        return -_value(node.operand, x)
    if isinstance(node, Abs):
        return abs(_value(node.operand, x))
    if isinstance(node, BinOp):
        a, b = _value(node.left, x), _value(node.right, x)
        return {"+": a + b, "-": a - b, "*": a * b}[node.op] if node.op != "/" else a / b
    raise ValueError(f"not arithmetic: {type(node).__name__}")
