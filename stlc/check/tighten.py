"""A spec tightened by a margin m: every predicate must hold with room m to spare.

Learning on the spec as written rewards a trajectory that satisfies it by any amount, so a
learned policy settles at ρ ≈ 0 and a small drift breaks a window.  Tightening shifts every
predicate by m against its polarity (positive under an even number of negations: ρ(ψ) − m,
negative: ρ(ψ) + m), and since min, max and negation commute with the shift,

    ρ(x, tighten(Φ, m)) = ρ(x, Φ) − m        for every trace x and every bounded STL Φ,

so ``x ⊨ tighten(Φ, m)`` asks ρ(x, Φ) ≥ m (strict predicates: > m).  The rewrite keeps the
formula's shape, hence its horizon and its τd-MDP fragment (the same φ_1..φ_M, the same flags'
meaning at a deeper threshold).

    >>> from stlc.syntax.ast import Comparison, Number, SignalRef
    >>> from stlc.syntax.printer import to_text
    >>> x = SignalRef("x", 0)
    >>> to_text(tighten_formula(Comparison("<=", Number(3.75), x), 0.25))
    '4 <= x'
"""
from __future__ import annotations

import math
import numbers
from dataclasses import replace

from stlc.check.fragment import fragment_of
from stlc.check.spec import CheckedSpec
from stlc.syntax.ast import (
    Always, And, BinOp, Comparison, Eventually, Implies, Node, Not, Number, Or, Until,
)

_SIDES = {Not: ("operand",), Always: ("operand",), Eventually: ("operand",),
          And: ("left", "right"), Or: ("left", "right"), Until: ("left", "right"),
          Implies: ("left", "right")}


def check_margin(margin: object) -> float:
    """``margin`` as a float, or a ValueError that says what is wrong with it."""
    if isinstance(margin, bool) or not isinstance(margin, numbers.Real) or not math.isfinite(margin):
        raise ValueError(f"the spec margin must be a finite number, got {margin!r}")
    return float(margin)


def tighten(checked: CheckedSpec, margin: float) -> CheckedSpec:
    """``checked`` with every predicate shifted by ``margin`` (module doc); 0 gives it back."""
    margin = check_margin(margin)
    if margin == 0:
        return checked
    formula = tighten_formula(checked.formula, margin)
    fragment = None
    if checked.fragment is not None:
        view = fragment_of(formula)
        assert not isinstance(view, list), "tightening keeps the fragment's shape"
        fragment = view
    return replace(checked, formula=formula, fragment=fragment)


def tighten_formula(formula: Node, margin: float) -> Node:
    """The resolved ``formula`` with its predicates shifted by ``margin`` against their polarity.

    Iterative and keyed by (node, polarity), so deep and shared (DAG) formulas cost their size.
    """
    done: dict[tuple[int, bool], Node] = {}
    stack: list[tuple[Node, bool, bool]] = [(formula, True, False)]
    while stack:
        node, positive, ready = stack.pop()
        key = (id(node), positive)
        if key in done:
            continue
        if isinstance(node, Comparison):
            done[key] = _shift(node, -margin if positive else margin)
            continue
        sides = _SIDES.get(type(node))
        if sides is None:                   # true/false: ±inf either way
            done[key] = node
            continue
        kids = [(getattr(node, s), _polarity(node, s, positive)) for s in sides]
        if not ready:
            stack.append((node, positive, True))
            stack.extend((kid, pol, False) for kid, pol in kids if (id(kid), pol) not in done)
            continue
        done[key] = replace(node, **{s: done[(id(kid), pol)] for s, (kid, pol) in zip(sides, kids)})
    return done[(id(formula), True)]


def _polarity(node: Node, side: str, positive: bool) -> bool:
    """A negation flips the polarity below it; so does the premise of ``a implies b`` (¬a ∨ b)."""
    flips = isinstance(node, Not) or (isinstance(node, Implies) and side == "left")
    return positive != flips


def _shift(predicate: Comparison, amount: float) -> Comparison:
    """``predicate`` with ρ raised by ``amount``, folded into a literal side where there is one."""
    up, down = ("right", "left") if predicate.op in ("<=", "<") else ("left", "right")  # ρ = up − down
    if isinstance(getattr(predicate, up), Number):
        return replace(predicate, **{up: _plus(getattr(predicate, up), amount)})
    if isinstance(getattr(predicate, down), Number):
        return replace(predicate, **{down: _plus(getattr(predicate, down), -amount)})
    term = getattr(predicate, up)
    return replace(predicate, **{up: BinOp("+" if amount > 0 else "-", term, _number(abs(amount)))})


def _plus(literal: Number, amount: float) -> Number:
    return _number(literal.value + amount)


def _number(value: float) -> Number:
    return Number(value, repr(float(value)))

