"""Hypothesis strategies: resolved formulas inside the τd-MDP fragment, and mutations out of it.

Formulas are built from AST nodes exactly as the checker emits them (``SignalRef``
leaves, ``Number`` bounds), so the fragment predicates and ``hrz`` are tested without
the parser.  Each generated spec comes with what the paper says it should have:
T = Te + max te, τ = max te + 1, and the sub-formulae left to right.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from hypothesis import HealthCheck, settings, strategies as st

from stlc.syntax.ast import (
    Always,
    And,
    BoolConst,
    Comparison,
    Eventually,
    Implies,
    Interval,
    Module,
    Node,
    Not,
    Number,
    Or,
    SignalDecl,
    SignalRef,
    SpecDecl,
    Until,
)

SIGNALS = ("x", "y", "z")
CHECK = settings(max_examples=int(os.environ.get("STLC_CHECK_EXAMPLES", "60")), deadline=None,
                 suppress_health_check=[HealthCheck.too_slow])


def num(value: float) -> Number:
    return Number(float(value), repr(float(value)))


def iv(lo: int, hi: int) -> Interval:
    return Interval(num(lo), num(hi))


def module_of(formula: Node) -> Module:
    """A module declaring SIGNALS, with ``formula`` (already resolved) as its spec."""
    return Module((*(SignalDecl(s) for s in SIGNALS), SpecDecl(formula)))


predicates = st.one_of(
    st.builds(lambda i, op, c: Comparison(op, SignalRef(SIGNALS[i], i), num(c)),
              st.integers(0, 2), st.sampled_from(["<=", "<", ">=", ">"]), st.integers(-3, 3)),
    st.builds(BoolConst, st.booleans()),
)
state_formulas = st.recursive(
    predicates,
    lambda s: st.one_of(st.builds(Not, s), st.builds(And, s, s), st.builds(Or, s, s),
                        st.builds(Implies, s, s)),
    max_leaves=4)


@st.composite
def intervals(draw: st.DrawFn, start: int | None = None, top: int = 12) -> Interval:
    lo = draw(st.integers(0, top)) if start is None else start
    return iv(lo, lo + draw(st.integers(0, top)))


@st.composite
def subformulas(draw: st.DrawFn) -> Node:
    op = draw(st.sampled_from([Always, Eventually]))
    return op(draw(intervals()), draw(state_formulas))


inner_formulas = st.recursive(
    subformulas(), lambda s: st.one_of(st.builds(And, s, s), st.builds(Or, s, s)), max_leaves=6)


@dataclass(frozen=True)
class FragmentCase:
    formula: Node
    kind: str
    outer_end: int
    leaves: tuple[Node, ...]      # the sub-formulae left to right

    @property
    def tau(self) -> int:
        return max(int(s.interval.hi.value) for s in self.leaves) + 1

    @property
    def horizon(self) -> int:
        return self.outer_end + self.tau - 1


def leaves_of(inner: Node) -> tuple[Node, ...]:
    if isinstance(inner, (And, Or)):
        return leaves_of(inner.left) + leaves_of(inner.right)
    return (inner,)


@st.composite
def fragment_specs(draw: st.DrawFn) -> FragmentCase:
    op = draw(st.sampled_from([Always, Eventually]))
    te = draw(st.integers(0, 50))
    inner = draw(inner_formulas)
    return FragmentCase(op(iv(0, te), inner), "G" if op is Always else "F", te, leaves_of(inner))


def replace_leaf(inner: Node, index: int, new: Node) -> Node:
    """``inner`` with its ``index``-th sub-formula (left to right) replaced by ``new``."""
    if not isinstance(inner, (And, Or)):
        return new
    count = len(leaves_of(inner.left))
    if index < count:
        return type(inner)(replace_leaf(inner.left, index, new), inner.right)
    return type(inner)(inner.left, replace_leaf(inner.right, index - count, new))


def with_inner(case: FragmentCase, inner: Node) -> Node:
    return type(case.formula)(case.formula.interval, inner)


# Mutations out of the fragment, each paired with the rule it must be reported under.
@st.composite
def mutated_specs(draw: st.DrawFn) -> tuple[Node, str, str]:
    """(formula, rule broken, a word the message must contain)."""
    from stlc.check.fragment import RULE_INNER, RULE_SPEC, RULE_STATE

    case = draw(fragment_specs())
    i = draw(st.integers(0, len(case.leaves) - 1))
    leaf = case.leaves[i]
    how = draw(st.sampled_from(["nest", "negate", "start", "until", "bare"]))
    if how == "nest":
        temporal = draw(st.sampled_from([Always, Eventually]))(draw(intervals()), leaf.operand)
        nested = type(leaf)(leaf.interval, draw(st.sampled_from(
            [temporal, And(leaf.operand, temporal), Not(temporal)])))
        return with_inner(case, replace_leaf(case.formula.operand, i, nested)), RULE_STATE, "nested"
    if how == "negate":
        return with_inner(case, replace_leaf(case.formula.operand, i, Not(leaf))), RULE_INNER, "negated"
    if how == "start":
        start = draw(st.integers(1, 20))
        moved = type(case.formula)(iv(start, start + case.outer_end), case.formula.operand)
        return moved, RULE_SPEC, "starts at"
    if how == "until":
        until = Until(draw(intervals()), leaf.operand, draw(state_formulas))
        return with_inner(case, replace_leaf(case.formula.operand, i, until)), RULE_INNER, "until"
    if len(case.leaves) > 1:  # one bare sub-formula G[0,b] ϕ is itself of the outer form
        return case.formula.operand, RULE_SPEC, "no outer"
    return with_inner(case, Not(leaf)), RULE_INNER, "negated"
