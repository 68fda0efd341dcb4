"""Lark parse tree → typed AST, without recursion.

Method names are the grammar's rule (and terminal) names.  The transformer is
lark's ``Transformer_NonRecursive``: the recursive one dies near 500 levels,
while a 20,000-term sum is a 20,000-deep tree (the depth limit is applied to the
finished AST, see :mod:`stlc.syntax.walk`).

    >>> from stlc.syntax.grammar import get_parser
    >>> to_statements(get_parser().parse("spec G[0,1] x <= 2"))[0].body.interval.hi.value
    1.0
"""
from __future__ import annotations

from typing import Any

from lark import Token, Transformer_NonRecursive, Tree, v_args

from stlc.errors import Span
from stlc.syntax import ast

rule = v_args(meta=True)
CMP_OPS = {"<=": "<=", "<": "<", ">=": ">=", ">": ">", "≤": "<=", "≥": ">="}


def to_statements(tree: Tree[Token]) -> tuple[ast.Statement, ...]:
    """The statements of a parsed file, in source order."""
    result: tuple[ast.Statement, ...] = ToAst().transform(tree)
    return result


def span_of(pos: Any) -> Span:
    """The span of a lark ``Token`` or rule ``Meta`` (both carry lark's position fields)."""
    return Span(pos.line, pos.column, pos.end_line, pos.end_column, pos.start_pos, pos.end_pos)


def join_spans(first: Span | None, last: Span | None) -> Span | None:
    """The span from the start of ``first`` to the end of ``last``."""
    if first is None or last is None:
        return first or last
    return Span(first.line, first.column, last.end_line, last.end_column, first.start_pos, last.end_pos)


class ToAst(Transformer_NonRecursive[Token, Any]):
    """One method per grammar rule; ``?rule`` pass-throughs never reach here."""

    # ------------------------------------------------------------------ statements
    @rule
    def start(self, meta: Any, items: list[Any]) -> tuple[ast.Statement, ...]:
        out: list[ast.Statement] = []
        for item in items:
            out.extend(item if isinstance(item, list) else [item])
        return tuple(out)

    @rule
    def signal_decl(self, meta: Any, names: list[ast.Name]) -> list[ast.SignalDecl]:
        return [ast.SignalDecl(n.id, span=n.span) for n in names]

    @rule
    def const_decl(self, meta: Any, items: list[Any]) -> ast.ConstDecl:
        name, value = items
        return ast.ConstDecl(name.id, value, span=name.span)  # the name: where errors point

    @rule
    def formula_decl(self, meta: Any, items: list[Any]) -> ast.FormulaDecl:
        name, body = items
        return ast.FormulaDecl(name.id, body, span=name.span)

    @rule
    def spec_decl(self, meta: Any, items: list[Any]) -> ast.SpecDecl:
        return ast.SpecDecl(items[0], span=span_of(meta))

    # ------------------------------------------------------------------ formulas
    @rule
    def implies(self, meta: Any, items: list[Any]) -> ast.Implies:
        return ast.Implies(items[0], items[1], span=span_of(meta))

    @rule
    def or_(self, meta: Any, items: list[Any]) -> ast.Or:
        return ast.Or(items[0], items[1], span=span_of(meta))

    @rule
    def and_(self, meta: Any, items: list[Any]) -> ast.And:
        return ast.And(items[0], items[1], span=span_of(meta))

    @rule
    def until(self, meta: Any, items: list[Any]) -> ast.Until:
        left, interval, right = items
        return ast.Until(interval, left, right, span=span_of(meta))

    @rule
    def not_(self, meta: Any, items: list[Any]) -> ast.Not:
        return ast.Not(items[0], span=span_of(meta))

    @rule
    def always(self, meta: Any, items: list[Any]) -> ast.Always:
        return ast.Always(items[0], items[1], span=span_of(meta))

    @rule
    def eventually(self, meta: Any, items: list[Any]) -> ast.Eventually:
        return ast.Eventually(items[0], items[1], span=span_of(meta))

    @rule
    def chain(self, meta: Any, items: list[Any]) -> ast.Node:
        """``a <= e <= b`` → ``And(a <= e, e <= b)``; longer chains nest to the left."""
        operands, ops = items[0::2], items[1::2]
        result: ast.Node | None = None
        for i, op in enumerate(ops):
            left, right = operands[i], operands[i + 1]
            cmp = ast.Comparison(CMP_OPS[str(op)], left, right, span=join_spans(left.span, right.span))
            result = cmp if result is None else ast.And(result, cmp, span=join_spans(result.span, cmp.span))
        assert result is not None
        return result

    @rule
    def interval(self, meta: Any, items: list[Any]) -> ast.Interval:
        return ast.Interval(items[0], items[1], span=span_of(meta))

    @rule
    def negative_bound(self, meta: Any, items: list[Any]) -> ast.Number:
        number = items[0]  # kept as one literal so the checker can say "negative"
        return ast.Number(-number.value, text="-" + number.text, span=span_of(meta))

    # ------------------------------------------------------------------ arithmetic
    def _binop(self, op: str, meta: Any, items: list[Any]) -> ast.BinOp:
        return ast.BinOp(op, items[0], items[1], span=span_of(meta))

    @rule
    def add(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("+", meta, items)

    @rule
    def sub(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("-", meta, items)

    @rule
    def mul(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("*", meta, items)

    @rule
    def div(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("/", meta, items)

    @rule
    def neg(self, meta: Any, items: list[Any]) -> ast.Neg:
        return ast.Neg(items[0], span=span_of(meta))

    @rule
    def abs_(self, meta: Any, items: list[Any]) -> ast.Abs:
        return ast.Abs(items[0], span=span_of(meta))

    @rule
    def paren(self, meta: Any, items: list[Any]) -> ast.Node:
        inner: ast.Node = items[0]
        return inner  # parentheses make no node; the parent's span includes them

    # ------------------------------------------------------------------ tokens
    def NAME(self, tok: Token) -> ast.Name:
        return ast.Name(str(tok), span=span_of(tok))

    def NUMBER(self, tok: Token) -> ast.Number:
        # The lexer admits ASCII digits only, and float() never fails on them: a
        # 5000-digit literal or 1e400 becomes inf, which the checker rejects.
        return ast.Number(float(tok), text=str(tok), span=span_of(tok))

    def TRUE(self, tok: Token) -> ast.BoolConst:
        return ast.BoolConst(True, span=span_of(tok))

    def FALSE(self, tok: Token) -> ast.BoolConst:
        return ast.BoolConst(False, span=span_of(tok))
