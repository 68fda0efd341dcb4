"""Hypothesis strategies: random *resolved* formulas (as the checker emits them) and traces.

Formulas are built directly from :mod:`stlc.syntax.ast` nodes (``SignalRef`` leaves,
``Number`` constants, integer ``Interval`` bounds), so the compiler can be tested without
the parser or checker.  Intervals are small (b <= 3, total horizon bounded) so that the
per-time-step reference stays fast.  Constants and trace values share a pool of dyadic
numbers, so ties (l == r) are frequent: that is where strict and non-strict predicates
differ, and where ``satisfied`` must not be computed as ``ρ >= 0``.

Division only ever divides by a non-zero constant or by ``abs(e) + c`` with ``c > 0``,
so a finite trace always gives finite robustness.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from hypothesis import HealthCheck, settings, strategies as st

from stlc.check.spec import CheckedSpec, Fragment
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
    Module,
    Neg,
    Node,
    Not,
    Number,
    Or,
    SignalDecl,
    SignalRef,
    SpecDecl,
    Until,
)

from .semantics import hrz

SIGNALS = ("x", "y", "z")
POOL = (-1.0, -0.5, 0.0, 0.25, 0.5, 0.75, 1.0, 2.0)   # exact in binary: ties are real ties
COMPARISONS = ("<=", "<", ">=", ">")

settings.register_profile(
    "stlc-reference",
    max_examples=int(os.environ.get("STLC_REF_EXAMPLES", "150")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.filter_too_much],
)
REFERENCE = settings.get_profile("stlc-reference")   # use as @REFERENCE on each test


# --------------------------------------------------------------------------- leaves
def number(value: float) -> Number:
    return Number(float(value), text=repr(float(value)))


def interval(lo: int, hi: int) -> Interval:
    return Interval(number(lo), number(hi))


def floats() -> st.SearchStrategy[float]:
    """Trace values and constants: mostly the tie pool, sometimes any float in [-3, 3]."""
    return st.one_of(
        st.sampled_from(POOL),
        st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False, allow_subnormal=False),
    )


def signal_refs(n_signals: int) -> st.SearchStrategy[SignalRef]:
    return st.integers(0, n_signals - 1).map(lambda i: SignalRef(SIGNALS[i], i))


# --------------------------------------------------------------------------- arithmetic
def _has_signal(expr: Node) -> bool:
    if isinstance(expr, SignalRef):
        return True
    if isinstance(expr, (Neg, Abs)):
        return _has_signal(expr.operand)
    if isinstance(expr, BinOp):
        return _has_signal(expr.left) or _has_signal(expr.right)
    return False


@st.composite
def terms(draw: st.DrawFn, n_signals: int, depth: int = 2) -> Node:
    """h(x): signals, constants, - (unary), + - * /, abs; division never by zero."""
    if depth == 0:
        return draw(st.one_of(signal_refs(n_signals), floats().map(number)))
    kind = draw(st.sampled_from(["leaf", "leaf", "neg", "abs", "+", "-", "*", "/c", "/abs"]))
    sub = terms(n_signals, depth - 1)
    if kind == "leaf":
        return draw(terms(n_signals, 0))
    if kind == "neg":
        return Neg(draw(sub))
    if kind == "abs":
        return Abs(draw(sub))
    if kind in "+-*":
        return BinOp(kind, draw(sub), draw(sub))
    if kind == "/c":
        return BinOp("/", draw(sub), number(draw(st.sampled_from([-2.0, -0.5, 0.25, 2.0, 3.0]))))
    positive = number(draw(st.sampled_from([0.5, 1.0, 2.0])))
    return BinOp("/", draw(sub), BinOp("+", Abs(draw(sub)), positive))


@st.composite
def predicates(draw: st.DrawFn, n_signals: int) -> Comparison:
    """``l op r`` with a signal on at least one side; half are ``x op c`` on the tie pool."""
    op = draw(st.sampled_from(COMPARISONS))
    shape = draw(st.sampled_from(["x c", "c x", "x c", "term term"]))
    if shape == "x c":
        return Comparison(op, draw(signal_refs(n_signals)), number(draw(st.sampled_from(POOL))))
    if shape == "c x":
        return Comparison(op, number(draw(st.sampled_from(POOL))), draw(signal_refs(n_signals)))
    left, right = draw(terms(n_signals)), draw(terms(n_signals, 1))
    if not (_has_signal(left) or _has_signal(right)):
        left = draw(signal_refs(n_signals))
    return Comparison(op, left, right)


# --------------------------------------------------------------------------- formulas
@st.composite
def state_formulas(draw: st.DrawFn, n_signals: int, depth: int = 2, extended: bool = False) -> Node:
    """ϕ ::= ψ | ¬ϕ | ϕ∧ϕ | ϕ∨ϕ (the paper's), plus ⇒ and true/false when ``extended``."""
    kinds = ["pred", "pred", "not", "and", "or"] + (["implies", "const"] if extended else [])
    kind = draw(st.sampled_from(kinds)) if depth > 0 else "pred"
    sub = state_formulas(n_signals, depth - 1, extended)
    if kind == "pred":
        return draw(predicates(n_signals))
    if kind == "const":
        return BoolConst(draw(st.booleans()))
    if kind == "not":
        return Not(draw(sub))
    if kind == "implies":
        return Implies(draw(sub), draw(sub))
    return (And if kind == "and" else Or)(draw(sub), draw(sub))


@st.composite
def formulas(draw: st.DrawFn, n_signals: int, depth: int = 3, budget: int = 6,
             width: int = 3) -> Node:
    """Full bounded STL: nesting of G, F, U under ¬ ∧ ∨ ⇒, true/false, all predicates.

    ``budget`` bounds hrz of the result (each temporal operator spends its b <= ``width``).
    """
    if depth == 0:
        if draw(st.integers(0, 7)) == 0:            # true/false, rarely
            return BoolConst(draw(st.booleans()))
        return draw(predicates(n_signals))
    kind = draw(st.sampled_from(
        ["atom", "not", "and", "or", "implies", "G", "F", "U", "G", "F", "U", "shared"]))
    if kind == "atom":
        return draw(formulas(n_signals, 0))
    if kind == "shared":            # one sub-tree used twice: a compiler's shared slot
        f = draw(formulas(n_signals, depth - 1, budget // 2, width))
        hi = draw(st.integers(0, min(width, budget - hrz(f))))
        wrap = draw(st.sampled_from([Always, Eventually, Until, Not]))
        other = (Until(interval(0, hi), f, f) if wrap is Until else
                 Not(f) if wrap is Not else wrap(interval(draw(st.integers(0, hi)), hi), f))
        return draw(st.sampled_from([And, Or, Implies]))(f, other)
    if kind in ("not", "and", "or", "implies"):
        sub = formulas(n_signals, depth - 1, budget, width)
        if kind == "not":
            return Not(draw(sub))
        cls = {"and": And, "or": Or, "implies": Implies}[kind]
        return cls(draw(sub), draw(sub))
    hi = draw(st.integers(0, min(width, budget)))
    lo = draw(st.integers(0, hi))
    sub = formulas(n_signals, depth - 1, budget - hi, width)
    if kind == "U":
        return Until(interval(lo, hi), draw(sub), draw(sub))
    return (Always if kind == "G" else Eventually)(interval(lo, hi), draw(sub))


def _combine(draw: st.DrawFn, parts: list[Node]) -> Node:
    """A random ∧/∨ tree over ``parts`` whose in-order leaves are ``parts`` in order."""
    if len(parts) == 1:
        return parts[0]
    cut = draw(st.integers(1, len(parts) - 1))
    cls = draw(st.sampled_from([And, Or]))
    return cls(_combine(draw, parts[:cut]), _combine(draw, parts[cut:]))


@st.composite
def fragment_formulas(draw: st.DrawFn, n_signals: int, max_te: int = 4,
                      extended: bool | None = None) -> tuple[Node, Fragment]:
    """Φ = G/F[0,Te] φ, φ an ∧/∨ tree of sub-formulas G/F[ts,te] ϕ_i (Sec. II).

    Returns the formula and its :class:`Fragment` view (φ_1..φ_M left to right);
    a sub-formula is sometimes repeated verbatim, which a compiler that shares
    sub-trees must still report as M separate flags.  ``extended`` (drawn when None)
    also allows ⇒ and true/false inside ϕ, as stlc's checker does.
    """
    if extended is None:
        extended = draw(st.booleans())
    kind = draw(st.sampled_from(["G", "F"]))
    outer_end = draw(st.integers(0, 4))
    subs: list[Node] = []
    for _ in range(draw(st.integers(1, 3))):
        if subs and draw(st.integers(0, 5)) == 0:
            subs.append(subs[-1])
            continue
        te = draw(st.integers(0, max_te))
        ts = draw(st.integers(0, te))
        body = draw(state_formulas(n_signals, 2, extended))
        subs.append((Always if draw(st.booleans()) else Eventually)(interval(ts, te), body))
    inner = _combine(draw, subs)
    outer = (Always if kind == "G" else Eventually)(interval(0, outer_end), inner)
    return outer, Fragment(kind=kind, outer_end=outer_end, inner=inner, subformulas=tuple(subs))


# --------------------------------------------------------------------------- traces
@st.composite
def traces(draw: st.DrawFn, n_signals: int, length: int) -> list[list[float]]:
    """One trace ``[time][signal]``; states are sometimes repeated (plateaus, ties in time)."""
    states: list[list[float]] = []
    while len(states) < length:
        if states and draw(st.integers(0, 3)) == 0:
            states.append(list(states[-1]))
        else:
            states.append([draw(floats()) for _ in range(n_signals)])
    return states


def batches(n_signals: int, length: int, max_batch: int = 3) -> st.SearchStrategy[list]:
    return st.lists(traces(n_signals, length), min_size=1, max_size=max_batch)


# --------------------------------------------------------------------------- cases
@dataclass(frozen=True)
class Case:
    """A formula over the first ``len(signals)`` signals and a batch of traces for it."""

    formula: Node
    signals: tuple[str, ...]
    traces: list            # [batch][time][signal]
    fragment: Fragment | None = None

    @property
    def horizon(self) -> int:
        return hrz(self.formula)


@st.composite
def cases(draw: st.DrawFn, fragment: bool = False, extra: int = 4, max_batch: int = 3,
          wide: bool = False) -> Case:
    """A random formula (full STL, or the τd-MDP fragment) with traces of length hrz+1..hrz+1+extra.

    ``wide``: shallower formulas with windows up to 13 steps and longer traces, for
    block-based sliding min/max (van Herk) whose bugs hide at block boundaries.
    """
    n = draw(st.integers(1, len(SIGNALS)))
    frag: Fragment | None = None
    if fragment:
        formula, frag = draw(fragment_formulas(n, max_te=12 if wide else 4))
    elif wide:
        formula = draw(formulas(n, depth=2, budget=16, width=12))
        extra = max(extra, 20)
    else:
        formula = draw(formulas(n))
    length = hrz(formula) + 1 + draw(st.integers(0, extra))
    return Case(formula, SIGNALS[:n], draw(batches(n, length, max_batch)), frag)


@st.composite
def windows(draw: st.DrawFn, max_batch: int = 3) -> tuple[Node, Fragment, tuple[str, ...], list]:
    """A fragment spec and a batch of windows x^τ of shape (batch, τ, signal)."""
    n = draw(st.integers(1, len(SIGNALS)))
    formula, frag = draw(fragment_formulas(n))
    tau = hrz(frag.inner) + 1
    return formula, frag, SIGNALS[:n], draw(batches(n, tau, max_batch))


def checked_spec(formula: Node, signals: tuple[str, ...],
                 fragment: Fragment | None = None) -> CheckedSpec:
    """The CheckedSpec the checker would produce for ``spec formula`` (no parser needed)."""
    statements = (*tuple(SignalDecl(s) for s in signals), SpecDecl(formula))
    return CheckedSpec(module=Module(statements), signals=tuple(signals), constants={},
                       formula=formula, horizon=hrz(formula), fragment=fragment)
