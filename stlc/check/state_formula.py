"""ψ and ϕ of the paper's fragment: predicates, and Boolean combinations of them.

Apart from ``fragment.py`` because the rewrite hints (``rewrite.py``) need these tests
too, and ``fragment.py`` uses the hints: one leaf both import keeps the imports one way.
"""
from __future__ import annotations

from stlc.check.walk import preorder
from stlc.syntax.ast import And, BoolConst, Comparison, Implies, Node, Not, Or

_BOOLEAN = (Not, And, Or, Implies)


def is_predicate(node: Node) -> bool:
    """ψ: a comparison of arithmetic expressions, or ``true``/``false``."""
    return isinstance(node, (Comparison, BoolConst))


def is_state_formula(node: Node) -> bool:
    """ϕ: predicates under not/and/or/implies, no temporal operator anywhere.

    >>> from stlc.syntax.ast import Interval, Number, SignalRef
    >>> p = Comparison("<=", SignalRef("x", 0), Number(1.0))
    >>> is_state_formula(Not(And(p, p)))
    True
    >>> is_state_formula(Always(Interval(Number(0.0), Number(1.0)), p))
    False
    """
    for n in preorder(node, lambda n: isinstance(n, _BOOLEAN)):
        if not isinstance(n, _BOOLEAN) and not is_predicate(n):
            return False
    return True
