"""Declarations of a module: the symbol table, and every problem with names.

Signals, constants and named formulas share one namespace, may appear in any order,
and must not be keywords.  Named formulas and constants may refer to each other in any
order as long as there is no cycle; :func:`dependency_order` gives an order that
resolves each before its users and reports the cycles.
"""
from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

from stlc.errors import Span, SpecError, SpecNameError
from stlc.syntax.ast import ConstDecl, FormulaDecl, Module, SignalDecl, SpecDecl

#: Words of the language that can never name a signal, constant or formula.
KEYWORDS = frozenset({
    "signal", "const", "spec", "not", "and", "or", "implies", "until", "always", "eventually",
    "G", "F", "U", "abs", "true", "false",
})
#: Names users reach for that stlc deliberately lacks (in any case: ``NaN``, ``Inf``, ``INFINITY``).
NOT_NUMBERS = frozenset({"nan", "inf", "infinity"})


def reads_as_a_number(name: str) -> bool:
    """Whether ``name`` reads as a number stlc has none of: declared, ``F[0,inf]`` would look
    unbounded while meaning the constant's steps, and ``x <= nan`` a comparison that never holds."""
    return name.lower() in NOT_NUMBERS

Kind = Literal["signal", "constant", "formula"]
Decl = SignalDecl | ConstDecl | FormulaDecl
_KIND: dict[type, Kind] = {SignalDecl: "signal", ConstDecl: "constant", FormulaDecl: "formula"}


@dataclass
class Table:
    """The first declaration of every name, by kind, in source order."""

    signals: dict[str, SignalDecl] = field(default_factory=dict)
    constants: dict[str, ConstDecl] = field(default_factory=dict)
    formulas: dict[str, FormulaDecl] = field(default_factory=dict)
    specs: list[SpecDecl] = field(default_factory=list)

    def kind_of(self, name: str) -> Kind | None:
        for kind, names in (("signal", self.signals), ("constant", self.constants),
                            ("formula", self.formulas)):
            if name in names:
                return kind  # type: ignore[return-value]
        return None

    @property
    def signal_index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.signals)}


def declare(module: Module, errors: list[SpecError]) -> Table:
    """Build the table; duplicates and keyword names go to ``errors``."""
    table = Table()
    for stmt in module.statements:
        if isinstance(stmt, SpecDecl):
            _add_spec(table, stmt, errors)
            continue
        if stmt.name in KEYWORDS:
            errors.append(SpecNameError(
                f"`{stmt.name}` is a keyword and cannot name a {_KIND[type(stmt)]}", stmt.span,
                hint=f"pick another name, e.g. `{stmt.name}_1`"))
        elif reads_as_a_number(stmt.name):
            errors.append(SpecNameError(
                f"`{stmt.name}` reads as a number and cannot name a {_KIND[type(stmt)]}", stmt.span,
                hint="every number in stlc is finite, and a name like `inf` or `nan` would make the "
                     "spec read as what it is not (`F[0,inf]` bounded by a constant); pick a name "
                     "that says what it is, e.g. `horizon` or `limit`"))
        first = _lookup(table, stmt.name)
        if first is not None:
            errors.append(_duplicate(stmt, first))
            continue
        {SignalDecl: table.signals, ConstDecl: table.constants,
         FormulaDecl: table.formulas}[type(stmt)][stmt.name] = stmt  # type: ignore[index]
    return table


def _lookup(table: Table, name: str) -> Decl | None:
    return table.signals.get(name) or table.constants.get(name) or table.formulas.get(name)


def _line(span: Span | None) -> str:
    return f" on line {span.line}" if span is not None else ""


def _duplicate(stmt: Decl, first: Decl) -> SpecNameError:
    return SpecNameError(
        f"`{stmt.name}` is already declared as a {_KIND[type(first)]}{_line(first.span)}",
        stmt.span, hint="each signal, constant and formula needs its own name; rename one of them")


def _add_spec(table: Table, stmt: SpecDecl, errors: list[SpecError]) -> None:
    if table.specs:
        errors.append(SpecNameError(
            "more than one `spec` statement", stmt.span,
            hint=f"a file holds exactly one spec (the first is{_line(table.specs[0].span)}); "
                 "combine them with `and`, or name one with `name = ...`"))
    table.specs.append(stmt)


def missing_spec() -> SpecNameError:
    return SpecNameError("no `spec` statement", None,
                         hint="a file needs exactly one, e.g. `spec G[0,10] x <= 1`")


def unknown_name(name: str, span: Span | None, table: Table, wanted: str) -> SpecNameError:
    """'unknown signal or constant' (or formula), listing what is known, closest first."""
    pools: dict[str, Sequence[str]] = {
        "signal": list(table.signals), "constant": list(table.constants),
        "formula": list(table.formulas)}
    preferred = {"arithmetic": ("signal", "constant"), "formula": ("formula",),
                 "constant": ("constant",)}[wanted]
    what = {"arithmetic": "signal or constant", "formula": "formula",
            "constant": "constant"}[wanted]
    known = "; ".join(f"{k}s: {', '.join(v)}" for k, v in pools.items() if v)
    hint = f"known {known}" if known else "nothing is declared yet"
    if reads_as_a_number(name):
        hint = (f"stlc has no `{name}`: every number must be finite (write a large finite "
                f"bound, or use `true`/`false`); {hint}")
    close = _closest(name, [n for k in preferred for n in pools[k]]) or \
        _closest(name, [n for v in pools.values() for n in v])
    if close:
        hint += f"; did you mean `{close}`?"
    elif wanted == "constant" and not reads_as_a_number(name):   # `const inf = 10` would read as a joke
        hint += f"; declare it, e.g. `const {name} = 10`"
    return SpecNameError(f"unknown {what} `{name}`", span, hint=hint)


def _closest(name: str, candidates: Sequence[str]) -> str | None:
    match = difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)
    if not match:  # case slips (`X` for `x`) score low in difflib
        match = [c for c in candidates if c.lower() == name.lower()]
    return match[0] if match else None


def dependency_order(graph: Mapping[str, Sequence[str]]) -> tuple[list[str], list[list[str]]]:
    """Names in an order where each comes after those it uses, plus the cycles found.

    A cycle is reported as its path, first node repeated at the end (``a -> b -> a``).
    Iterative DFS, so a chain of 10,000 named formulas is fine.

    >>> dependency_order({"a": ["b"], "b": ["a"], "c": ["a"]})
    (['b', 'a', 'c'], [['a', 'b', 'a']])
    """
    state: dict[str, int] = dict.fromkeys(graph, 0)  # 0 new, 1 on the path, 2 done
    order: list[str] = []
    cycles: list[list[str]] = []
    seen_cycles: set[frozenset[str]] = set()
    for root in graph:
        if state[root]:
            continue
        path, stack = [root], [iter(graph[root])]
        state[root] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                stack.pop()
                done = path.pop()
                state[done] = 2
                order.append(done)
            elif state.get(nxt) == 1:
                cycle = [*path[path.index(nxt):], nxt]
                if frozenset(cycle) not in seen_cycles:
                    seen_cycles.add(frozenset(cycle))
                    cycles.append(cycle)
            elif state.get(nxt) == 0:
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(graph[nxt]))
    return order, cycles
