"""AST → ``.stl`` text that re-parses to the same AST, with minimal parentheses.

ASCII keywords only (``G[a,b]``, ``F[a,b]``, ``U[a,b]``, ``not``, ``and``, ``or``,
``implies``, ``abs(...)``); an ``And`` of comparisons sharing a name prints as the
chain it was parsed from (``3.75 <= x <= 5``).  Numbers print so that ``float()``
gives the same value back (integers without ``.0``, ``inf`` as ``1e999``).
``SignalRef`` prints as its name, so checked trees print too.  The printer keeps
its own stack, so no depth makes it recurse.  Round trip: ``parse(to_text(m)) == m``
for every parsed module (the checker's folded negative constants print as ``-3``,
which re-parses as ``Neg(3)``: same value, other node).

    >>> from stlc.syntax.parser import parse
    >>> print(to_text(parse("spec G[0,5] (!(x<=1) && y ≥ 2) → F[0,1] z")), end="")
    spec G[0,5] (not x <= 1 and y >= 2) implies F[0,1] z
"""
from __future__ import annotations

import math
from typing import Any

from stlc.syntax import ast

Piece = str | tuple[Any, int]  # literal text, or (node, least precedence it needs)

# Precedence, loosest first; equal to the grammar's levels.
IMPLIES, OR, AND, UNTIL, PREFIX, COMPARISON, SUM, PRODUCT, UNARY, ATOM = range(1, 11)
_BINARY = {ast.Implies: ("implies", IMPLIES), ast.Or: ("or", OR), ast.And: ("and", AND)}
_CHAIN_LINKS = (ast.Name, ast.SignalRef)  # "3.75 <= x <= 5" yes, "x <= 1 <= y" no


MAX_PRINTED_NODES = 100_000
"""Formulas larger than this once shared named formulas are inlined are summarised, not printed."""


def printed(node: Any, cap: int = MAX_PRINTED_NODES) -> str:
    """:func:`to_text`, unless inlining shared named formulas makes it absurdly long.

    The checked formula is a DAG: ``b = a and a``, ``c = b and b``, ... doubles the
    text per line while the evaluators, which share sub-trees, do not care.
    """
    if expanded_size(node, cap) > cap:
        return f"<more than {cap:,} nodes once named formulas are inlined>"
    return to_text(node)


def expanded_size(node: Any, cap: int) -> int:
    """Nodes of ``node`` as a tree (a shared sub-tree counts at each use), capped at cap + 1."""
    from stlc.syntax.walk import children

    sizes: dict[int, int] = {}
    stack: list[tuple[Any, bool]] = [(node, False)]
    while stack:
        n, expanded = stack.pop()
        if id(n) in sizes:
            continue
        kids = children(n)
        if kids and not expanded:
            stack.append((n, True))
            stack.extend((k, False) for k in kids if id(k) not in sizes)
            continue
        sizes[id(n)] = min(cap + 1, 1 + sum(sizes[id(k)] for k in kids))
    return sizes[id(node)]


def to_text(node: Any) -> str:
    """Source text for a Module, a statement, a formula, an expression or an interval."""
    if isinstance(node, ast.Module):
        lines = _statement_lines(node.statements)
        return "".join(line + "\n" for line in lines)
    if isinstance(node, (ast.SignalDecl, ast.ConstDecl, ast.FormulaDecl, ast.SpecDecl)):
        return _statement_lines((node,))[0]
    if isinstance(node, ast.Interval):
        return _interval(node)
    return _expression(node)


def format_number(value: float) -> str:
    """A literal that parses back to ``value``: ``3``, ``0.25``, ``1e-05``, ``1e999`` (inf)."""
    if math.isnan(value):
        return "nan"  # no literal exists; re-parses as a name, which the checker rejects
    sign = "-" if value < 0 else ""
    magnitude = abs(value)
    if math.isinf(magnitude):
        return sign + "1e999"
    if magnitude == int(magnitude) and magnitude < 1e16:
        return sign + str(int(magnitude))
    return sign + repr(magnitude)


def _statement_lines(statements: tuple[Any, ...]) -> list[str]:
    lines: list[str] = []
    signals: list[str] = []
    for st in statements:
        if isinstance(st, ast.SignalDecl):
            signals.append(st.name)  # consecutive declarations share one line
            continue
        if signals:
            lines.append("signal " + ", ".join(signals))
            signals = []
        if isinstance(st, ast.ConstDecl):
            lines.append(f"const {st.name} = {_expression(st.value)}")
        elif isinstance(st, ast.FormulaDecl):
            lines.append(f"{st.name} = {_expression(st.body)}")
        elif isinstance(st, ast.SpecDecl):
            lines.append(f"spec {_expression(st.body)}")
        else:
            raise TypeError(f"not a statement: {type(st).__name__}")
    if signals:
        lines.append("signal " + ", ".join(signals))
    return lines


def _interval(interval: ast.Interval) -> str:
    return f"[{_bound(interval.lo)},{_bound(interval.hi)}]"


def _bound(node: Any) -> str:
    if isinstance(node, ast.Number):
        return format_number(node.value)
    return _expression(node)


def _expression(root: Any) -> str:
    """Print without recursion: a stack of pending text pieces and sub-nodes."""
    out: list[str] = []
    chains: dict[int, bool] = {}
    stack: list[Piece] = [(root, 0)]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            out.append(item)
            continue
        node, needed = item
        pieces = _pieces(node, chains)
        if _precedence(node, chains) < needed:
            pieces = ["(", *pieces, ")"]
        stack.extend(reversed(pieces))
    return "".join(out)


def _precedence(node: Any, chains: dict[int, bool]) -> int:
    if isinstance(node, ast.And) and _is_chain(node, chains):
        return COMPARISON
    if isinstance(node, ast.Number):
        return UNARY if node.value < 0 else ATOM
    if isinstance(node, ast.BinOp):
        return SUM if node.op in "+-" else PRODUCT
    return _PRECEDENCE.get(type(node), ATOM)


_PRECEDENCE = {
    ast.Implies: IMPLIES, ast.Or: OR, ast.And: AND, ast.Until: UNTIL,
    ast.Not: PREFIX, ast.Always: PREFIX, ast.Eventually: PREFIX,
    ast.Comparison: COMPARISON, ast.Neg: UNARY,
}


def _pieces(node: Any, chains: dict[int, bool]) -> list[Piece]:
    """One level of ``node``: its own text around its children and their needs."""
    if isinstance(node, (ast.Name, ast.SignalRef, ast.BoolConst, ast.Number)):
        return [_leaf(node)]
    if isinstance(node, ast.And) and _is_chain(node, chains):
        return _chain_pieces(node)
    if type(node) in _BINARY:
        word, prec = _BINARY[type(node)]
        right_assoc = isinstance(node, ast.Implies)
        return [(node.left, prec + right_assoc), f" {word} ", (node.right, prec + (not right_assoc))]
    if isinstance(node, ast.Until):
        return [(node.left, PREFIX), f" U{_interval(node.interval)} ", (node.right, UNTIL)]
    if isinstance(node, ast.Not):
        return ["not ", (node.operand, PREFIX)]
    if isinstance(node, (ast.Always, ast.Eventually)):
        keyword = "G" if isinstance(node, ast.Always) else "F"
        return [f"{keyword}{_interval(node.interval)} ", (node.operand, PREFIX)]
    if isinstance(node, ast.Comparison):
        return [(node.left, SUM), f" {node.op} ", (node.right, SUM)]
    if isinstance(node, ast.BinOp):
        prec = SUM if node.op in "+-" else PRODUCT
        return [(node.left, prec), f" {node.op} ", (node.right, prec + 1)]
    if isinstance(node, ast.Neg):
        # "-(-x)" rather than "--x": same tree, easier to read
        starts_negative = isinstance(node.operand, ast.Neg) or _precedence(node.operand, {}) == UNARY
        return ["-", (node.operand, ATOM if starts_negative else UNARY)]
    if isinstance(node, ast.Abs):
        return ["abs(", (node.operand, 0), ")"]
    if isinstance(node, ast.Interval):
        return [_interval(node)]
    raise TypeError(f"cannot print {type(node).__name__}")


def _leaf(node: Any) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.SignalRef):
        return node.name
    if isinstance(node, ast.BoolConst):
        return "true" if node.value else "false"
    return format_number(node.value)


def _same_leaf(a: Any, b: Any) -> bool:
    """The same name (a flat comparison: no recursion into sub-trees)."""
    return type(a) is type(b) and isinstance(a, _CHAIN_LINKS) and a == b


def _is_chain(node: ast.And, chains: dict[int, bool]) -> bool:
    """Whether ``node`` is ``a op b op c ...`` (And of comparisons linked by a shared leaf).

    Results are cached per node, and a whole left spine is settled in one pass, so a
    long ``and`` chain costs linear time.
    """
    spine: list[ast.And] = []
    current: Any = node
    while (isinstance(current, ast.And) and id(current) not in chains
           and isinstance(current.right, ast.Comparison)):
        spine.append(current)
        current = current.left
    ok = isinstance(current, ast.Comparison) or chains.get(id(current), False)
    for link in reversed(spine):
        right = link.right
        ok = ok and isinstance(right, ast.Comparison) and _same_leaf(_last_operand(link.left), right.left)
        chains[id(link)] = ok
    return chains.get(id(node), False)


def _last_operand(chain: ast.Node) -> ast.Node | None:
    """The right-hand operand of a chain's last comparison."""
    if isinstance(chain, ast.And):
        chain = chain.right
    return chain.right if isinstance(chain, ast.Comparison) else None


def _chain_pieces(node: ast.And) -> list[Piece]:
    comparisons: list[Any] = []  # all Comparison: _is_chain said so
    current: Any = node
    while isinstance(current, ast.And):
        comparisons.append(current.right)
        current = current.left
    comparisons.append(current)
    comparisons.reverse()
    pieces: list[Piece] = [(comparisons[0].left, SUM)]
    for cmp in comparisons:
        pieces += [f" {cmp.op} ", (cmp.right, SUM)]
    return pieces
