"""Every node carries the span of its source text (1-based line/column, 0-based offsets)."""
from __future__ import annotations

from typing import Any

from stlc.errors import Span
from stlc.syntax import ast
from stlc.syntax.parser import parse
from stlc.syntax.walk import iter_nodes

TEXT = """signal x, y
const c = 2 * 3
near = 0 <= x <= c   # a chain
spec G[0, c] (near and
    F[1,2] not (y > 1)) U[0,5] abs(x) < 1
"""


def text_of(span: Span | None) -> str:
    assert span is not None
    return TEXT[span.start_pos:span.end_pos]


def module() -> ast.Module:
    return parse(TEXT, filename="spans.stl")


def test_every_node_has_a_span() -> None:
    for statement in module().statements:
        for node in iter_nodes(statement):
            assert node.span is not None, node


def test_offsets_and_line_columns_agree() -> None:
    lines = TEXT.splitlines(keepends=True)
    for statement in module().statements:
        for node in iter_nodes(statement):
            span = node.span
            start = sum(len(line) for line in lines[: span.line - 1]) + span.column - 1
            end = sum(len(line) for line in lines[: span.end_line - 1]) + span.end_column - 1
            assert (start, end) == (span.start_pos, span.end_pos), node


def test_declarations_point_at_their_names() -> None:
    _signal_x, signal_y, const, formula, spec = module().statements
    assert signal_y.span == Span(1, 11, 1, 12, 10, 11)
    assert text_of(const.span) == "c"
    assert text_of(formula.span) == "near"
    assert text_of(spec.span).startswith("spec G[0, c]") and text_of(spec.span).endswith("abs(x) < 1")


def test_spans_of_operators_cover_their_operands() -> None:
    spec = module().statements[-1]
    until = spec.body
    assert isinstance(until, ast.Until)
    assert text_of(until.interval.span) == "[0,5]"
    assert text_of(until.right.span) == "abs(x) < 1"
    left = until.left
    assert isinstance(left, ast.Always)
    assert text_of(left.span) == "G[0, c] (near and\n    F[1,2] not (y > 1))"
    assert (left.span.line, left.span.end_line) == (4, 5)
    assert text_of(left.interval.span) == "[0, c]"
    assert text_of(left.interval.hi.span) == "c"


def test_parenthesised_operands_widen_the_parent_not_the_child() -> None:
    spec = module().statements[-1]
    not_node = spec.body.left.operand.right.operand  # type: ignore[union-attr]
    assert isinstance(not_node, ast.Not)
    assert text_of(not_node.span) == "not (y > 1)"
    assert text_of(not_node.operand.span) == "y > 1"


def test_chain_spans() -> None:
    chain = module().statements[3].body
    assert isinstance(chain, ast.And)
    assert text_of(chain.span) == "0 <= x <= c"
    assert text_of(chain.left.span) == "0 <= x"
    assert text_of(chain.right.span) == "x <= c"


def test_negative_bound_span_includes_the_sign() -> None:
    text = "spec G[ -1 ,5] x"
    lo: Any = parse(text).statements[0].body.interval.lo  # type: ignore[union-attr]
    assert text[lo.span.start_pos:lo.span.end_pos] == "-1"


def test_spans_count_characters_not_bytes() -> None:
    text = "# ünïcödé comment\nspec □[0,1] x ≤ 1"
    body: Any = parse(text.encode("utf-8")).statements[0].body
    assert body.span.line == 2 and body.span.column == 6
    assert text[body.operand.span.start_pos:body.operand.span.end_pos] == "x ≤ 1"
