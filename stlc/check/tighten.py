"""A spec tightened by a margin: every predicate must hold with room m, every event k steps early.

Learning on the spec as written rewards a trajectory that satisfies it by any amount, so a
learned policy settles at ρ ≈ 0 and a small drift breaks a window.  Tightening shifts every
predicate by m against its polarity (positive under an even number of negations: ρ(ψ) − m,
negative: ρ(ψ) + m), and since min, max and negation commute with the shift,

    ρ(x, tighten(Φ, m)) = ρ(x, Φ) − m        for every trace x and every bounded STL Φ,

so ``x ⊨ tighten(Φ, m)`` asks ρ(x, Φ) ≥ m (strict predicates: > m).  The rewrite keeps the
formula's shape, hence its horizon and its τd-MDP fragment (the same φ_1..φ_M, the same flags'
meaning at a deeper threshold).

Room in space does not help a policy that is late: a learned robot that loops between two regions
with a period just under the window's 100 steps fails the spec once the loop slows by a few steps.
:func:`tighten_time` gives a fragment spec slack in time instead: each sub-formula
F[ts,te] ϕ becomes F[ts+k,te] ϕ (the event must lie within the newest te − ts − k + 1 steps of the
window, so it may come up to k steps later and the spec still holds) and G[ts,te] ϕ becomes
G[max(ts−k, 0),te] ϕ (held k steps longer, as far as the window reaches: G[0,te] stays as it is).  Both are
strengthenings, so x ⊨ tighten_time(Φ, k) implies x ⊨ Φ, and hrz, τ and M stay.

    >>> from stlc.syntax.ast import Comparison, Number, SignalRef
    >>> from stlc.syntax.printer import to_text
    >>> x = SignalRef("x", 0)
    >>> to_text(tighten_formula(Comparison("<=", Number(3.75), x), 0.25))
    '4 <= x'
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import replace
from typing import Any, cast

from stlc.check.fragment import fragment_of
from stlc.check.spec import CheckedSpec, Fragment, SubFormula
from stlc.syntax.ast import (
    Always,
    And,
    BinOp,
    Comparison,
    Eventually,
    Implies,
    Node,
    Not,
    Number,
    Or,
    Until,
    interval_bounds,
    step_interval,
)

_SIDES = {Not: ("operand",), Always: ("operand",), Eventually: ("operand",),
          And: ("left", "right"), Or: ("left", "right"), Until: ("left", "right"),
          Implies: ("left", "right")}


def check_margin(margin: object) -> float:
    """``margin`` as a float, or a ValueError that says what is wrong with it."""
    if isinstance(margin, bool) or not isinstance(margin, numbers.Real) or not math.isfinite(margin):
        raise ValueError(f"the spec margin must be a finite number, got {margin!r}")
    return float(margin)


def check_steps(steps: object) -> int:
    """``steps`` as an int >= 0, or a ValueError that says what is wrong with it."""
    if isinstance(steps, bool) or not isinstance(steps, numbers.Integral) or steps < 0:
        raise ValueError(f"the spec's time margin must be a whole number of steps >= 0, got {steps!r}")
    return int(steps)


def tighten(checked: CheckedSpec, margin: float) -> CheckedSpec:
    """``checked`` with every predicate shifted by ``margin`` (module doc); 0 gives it back."""
    margin = check_margin(margin)
    if margin == 0:
        return checked
    return with_formula(checked, tighten_formula(checked.formula, margin))


def tighten_time(checked: CheckedSpec, steps: int) -> CheckedSpec:
    """A fragment spec whose sub-formulae leave ``steps`` of slack in time (module doc).

    A ValueError names the sub-formula, and where it is written, whose interval is too short.
    """
    steps = check_steps(steps)
    if steps == 0:
        return checked
    outer, frag = _fragment_spec(checked)
    retimed: dict[int, Node] = {id(sub): _retime(sub, steps) for sub in frag.subformulas}
    return with_formula(checked, replace(outer, operand=_replace_leaves(frag.inner, retimed)))


def with_room_bonus(checked: CheckedSpec, tightened: CheckedSpec) -> CheckedSpec:
    """The fragment spec outer(φ ∧ φ'), φ' the inner formula of ``tightened`` (``spec_margin_mode =
    "bonus"``): its sub-formulae are those of φ and of φ', so its flags tell the agent both how the
    window stands on the spec and how on its tightening (the two halves of the bonus reward)."""
    (outer, frag), tight = _fragment_spec(checked), tightened.require_fragment()
    return with_formula(checked, replace(outer, operand=And(frag.inner, tight.inner)))


def _fragment_spec(checked: CheckedSpec) -> tuple[SubFormula, Fragment]:
    """The formula G/F[0,Te] φ the τd-MDP uses (the spec, or its unrolling) and its fragment.

    The agent's spec is built on it: a spec outside the fragment as written is retimed or
    doubled on its unrolling, whose φ_1..φ_M are the flags the agent sees."""
    frag = checked.require_fragment()
    if checked.fragment is not None:        # in the fragment as written: the spec is G/F[0,Te] φ
        return cast(SubFormula, checked.formula), frag
    return frag.formula, frag


def with_formula(checked: CheckedSpec, formula: Node) -> CheckedSpec:
    """``checked`` with ``formula`` (an exact rewrite or a tightening of it): its τd-MDP view is
    derived again the way the checker derives it, in the fragment as written or unrolled."""
    fragment: Fragment | None = None
    unrolled: Fragment | None = None
    if checked.tau_d is not None:
        view = fragment_of(formula)
        if isinstance(view, Fragment):
            fragment = view
        else:
            from stlc.check.unroll import unroll

            unrolled = unroll(formula, checked.horizon).fragment
            assert unrolled is not None, "a rewrite keeps the unrolling's shape"
    return replace(checked, formula=formula, fragment=fragment, unrolled=unrolled)


def _retime(sub: SubFormula, steps: int) -> Node:
    ts, te = interval_bounds(sub.interval)
    if isinstance(sub, Eventually):
        if ts + steps > te:
            from stlc.syntax.printer import to_text

            where = f" (line {sub.span.line}, column {sub.span.column})" if sub.span else ""
            raise ValueError(f"a time margin of {steps} steps is more than `{to_text(sub)}`{where} "
                             f"allows: its interval [{ts},{te}] leaves at most {te - ts} steps of slack")
        ts += steps
    else:
        ts = max(ts - steps, 0)
    return replace(sub, interval=step_interval(ts, te))


def _replace_leaves(inner: Node, new: dict[int, Node]) -> Node:
    """The and/or tree ``inner`` with its leaves swapped for ``new[id(leaf)]`` (iterative)."""
    done: dict[int, Node] = {}
    stack: list[tuple[Node, bool]] = [(inner, False)]
    while stack:
        node, ready = stack.pop()
        if id(node) in done:
            continue
        if not isinstance(node, (And, Or)):
            done[id(node)] = new[id(node)]
        elif not ready:
            stack.append((node, True))
            stack.extend((kid, False) for kid in (node.left, node.right) if id(kid) not in done)
        else:
            done[id(node)] = replace(node, left=done[id(node.left)], right=done[id(node.right)])
    return done[id(inner)]


def tighten_formula(formula: Node, margin: float) -> Node:
    """The resolved ``formula`` with its predicates shifted by ``margin`` against their polarity."""
    return tighten_each(formula, lambda predicate: margin)


def tighten_each(formula: Node, margin_of: Callable[[Comparison], float]) -> Node:
    """``formula`` with each predicate shifted by its own ``margin_of(predicate)`` against its polarity."""
    def shift(node: Comparison, positive: bool) -> Node:
        margin = margin_of(node)
        return _shift(node, -margin if positive else margin)

    return map_predicates(formula, shift)


def map_predicates(formula: Node, rewrite: Callable[[Comparison, bool], Node]) -> Node:
    """``formula`` with each predicate replaced by ``rewrite(predicate, polarity)`` (True: under an
    even number of negations).  Iterative and keyed by (node, polarity), so deep and shared (DAG)
    formulas cost their size."""
    done: dict[tuple[int, bool], Node] = {}
    stack: list[tuple[Node, bool, bool]] = [(formula, True, False)]
    while stack:
        node, positive, ready = stack.pop()
        key = (id(node), positive)
        if key in done:
            continue
        if isinstance(node, Comparison):
            done[key] = rewrite(node, positive)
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
        new_sides: dict[str, Any] = {s: done[(id(kid), pol)] for s, (kid, pol) in zip(sides, kids)}
        done[key] = replace(node, **new_sides)
    return done[(id(formula), True)]


def _polarity(node: Node, side: str, positive: bool) -> bool:
    """A negation flips the polarity below it; so does the premise of ``a implies b`` (¬a ∨ b)."""
    flips = isinstance(node, Not) or (isinstance(node, Implies) and side == "left")
    return positive != flips


def _shift(predicate: Comparison, amount: float) -> Comparison:
    """``predicate`` with ρ raised by ``amount``, folded into a literal side where there is one."""
    up, down = ("right", "left") if predicate.op in ("<=", "<") else ("left", "right")  # ρ = up − down
    side: dict[str, Any]                    # the one side replaced, named at run time
    if isinstance(getattr(predicate, up), Number):
        side = {up: _plus(getattr(predicate, up), amount)}
    elif isinstance(getattr(predicate, down), Number):
        side = {down: _plus(getattr(predicate, down), -amount)}
    else:
        side = {up: BinOp("+" if amount > 0 else "-", getattr(predicate, up), _number(abs(amount)))}
    return replace(predicate, **side)


def _plus(literal: Number, amount: float) -> Number:
    return _number(literal.value + amount)


def _number(value: float) -> Number:
    return Number(value, repr(float(value)))


