"""The typed AST of a ``.stl`` file: frozen, hashable dataclasses with source spans.

One vocabulary serves both the parsed file and the checked spec: the parser
cannot tell a signal from a named formula (both are bare names), so it emits
:class:`Name`; the checker resolves every name and returns a tree in which
signals are :class:`SignalRef`, constants are folded into :class:`Number` and
named formulas are inlined.  Spans never take part in equality or hashing, so
``parse(print(tree)) == tree`` and identical sub-formulae share one cache slot.

Conventions: time bounds are integer steps (``lo``/``hi`` as written, validated
by the checker); comparison operators are one of ``<= < >= >``; arithmetic
operators are one of ``+ - * /``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypeAlias

from stlc.errors import Span

_SPAN = field(default=None, compare=False, hash=False, repr=False)


# --------------------------------------------------------------------------- arithmetic
@dataclass(frozen=True)
class Number:
    """A numeric literal (or a folded constant); ``text`` is how it was written."""

    value: float
    text: str = field(default="", compare=False, hash=False)
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Name:
    """An unresolved identifier: a signal, a constant or a named formula."""

    id: str
    span: Span | None = _SPAN


@dataclass(frozen=True)
class SignalRef:
    """A resolved state component: ``index`` is its position in the observation."""

    name: str
    index: int
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Neg:
    operand: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class BinOp:
    op: str  # one of + - * /
    left: Node
    right: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Abs:
    operand: Node
    span: Span | None = _SPAN


# --------------------------------------------------------------------------- formulas
@dataclass(frozen=True)
class Comparison:
    """A predicate ``left op right``; a chain ``a <= e <= b`` parses to an And of two."""

    op: str  # one of <= < >= >
    left: Node
    right: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class BoolConst:
    value: bool
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Not:
    operand: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class And:
    left: Node
    right: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Or:
    left: Node
    right: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Implies:
    left: Node
    right: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Interval:
    """``[lo, hi]`` as written: Number or Name (a constant) before checking."""

    lo: Node
    hi: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Always:
    interval: Interval
    operand: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Eventually:
    interval: Interval
    operand: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class Until:
    interval: Interval
    left: Node
    right: Node
    span: Span | None = _SPAN


Node: TypeAlias = (
    Number | Name | SignalRef | Neg | BinOp | Abs
    | Comparison | BoolConst | Not | And | Or | Implies | Always | Eventually | Until
)
ARITHMETIC = (Number, Name, SignalRef, Neg, BinOp, Abs)
TEMPORAL = (Always, Eventually, Until)


# --------------------------------------------------------------------------- statements
@dataclass(frozen=True)
class SignalDecl:
    """``signal x, y, theta``: one declaration per name, in observation order."""

    name: str
    span: Span | None = _SPAN


@dataclass(frozen=True)
class ConstDecl:
    name: str
    value: Node  # arithmetic over numbers and earlier constants
    span: Span | None = _SPAN


@dataclass(frozen=True)
class FormulaDecl:
    name: str
    body: Node
    span: Span | None = _SPAN


@dataclass(frozen=True)
class SpecDecl:
    body: Node
    span: Span | None = _SPAN


Statement: TypeAlias = SignalDecl | ConstDecl | FormulaDecl | SpecDecl


@dataclass(frozen=True)
class Module:
    """A whole ``.stl`` file: statements in source order (the checker validates them)."""

    statements: tuple[Statement, ...]
    filename: str = field(default="<string>", compare=False, hash=False)
    source: str = field(default="", compare=False, hash=False, repr=False)


def interval_bounds(interval: Interval) -> tuple[int, int]:
    """The integer bounds of a *checked* interval (both are Numbers by then)."""
    lo, hi = interval.lo, interval.hi
    assert isinstance(lo, Number) and isinstance(hi, Number), "interval not checked"
    return int(lo.value), int(hi.value)


def step_interval(lo: int, hi: int) -> Interval:
    """A checked interval [lo, hi] of whole steps (the inverse of :func:`interval_bounds`), for
    rewrites that compute new bounds."""
    return Interval(Number(float(lo), str(lo)), Number(float(hi), str(hi)))
