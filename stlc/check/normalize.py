"""A spec in the units of its own predicates: each predicate divided by its range.

``spec_margin`` and the shaping's saturation are sizes of robustness, and robustness is in the
units of whatever a predicate compares: metres on the paper's robot, radians or volts elsewhere.
A default of 0.1 is a tenth of a metre on one plant and more than a cosine can move on another.
Dividing both sides of each predicate ``a ⋈ b`` by a number r > 0 keeps its verdict at every
state (so the spec's satisfaction and the τd-MDP's flags are unchanged) and divides its
robustness by r.  With r the range the predicate's robustness spans over the signals' ranges,
every predicate's robustness is a fraction of its own span, and one margin or saturation means
the same on every spec.

    >>> from stlc.syntax.ast import Comparison, Number, SignalRef
    >>> from stlc.syntax.printer import to_text
    >>> to_text(scale_predicate(Comparison("<=", Number(3.75), SignalRef("x", 0)), 5.0))
    '0.75 <= x / 5'
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from stlc.check.spec import CheckedSpec
from stlc.check.tighten import map_predicates, with_formula
from stlc.syntax.ast import BinOp, Comparison, Node, Number


def normalize(checked: CheckedSpec, range_of: Callable[[Comparison], float]) -> CheckedSpec:
    """``checked`` with each predicate divided by ``range_of(predicate)`` (a range that is not a
    finite number > 0 — a predicate on constants — leaves the predicate as it is)."""
    def rewrite(predicate: Comparison, positive: bool) -> Node:
        r = float(range_of(predicate))
        return scale_predicate(predicate, r) if math.isfinite(r) and r > 0 and r != 1.0 else predicate

    return with_formula(checked, map_predicates(checked.formula, rewrite))


def scale_predicate(predicate: Comparison, r: float) -> Comparison:
    """``a/r ⋈ b/r``, a literal side folded (so a later tightening folds into it too)."""
    divisor = Number(r, repr(float(r)))

    def side(node: Node) -> Node:
        if isinstance(node, Number):
            value = node.value / r
            return Number(value, repr(value))
        return BinOp("/", node, divisor)

    return replace(predicate, left=side(predicate.left), right=side(predicate.right))
