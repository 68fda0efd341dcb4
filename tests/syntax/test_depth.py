"""Deep nesting (BAD-INPUTS 12): works, or a clean "nested too deeply (N > limit)"."""
from __future__ import annotations

import pytest

from stlc.errors import SpecSyntaxError, SpecTooDeepError
from stlc.syntax import ast
from stlc.syntax.parser import parse
from stlc.syntax.printer import to_text
from stlc.syntax.walk import MAX_DEPTH, check_depth, children, iter_nodes, nesting_depth


def test_thousands_of_parentheses_work() -> None:
    module = parse("signal x\nspec " + "(" * 5000 + "x <= 1" + ")" * 5000)
    assert module.statements[1] == ast.SpecDecl(ast.Comparison("<=", ast.Name("x"), ast.Number(1.0)))


def test_thousands_of_nots_get_a_clean_error() -> None:
    with pytest.raises(SpecTooDeepError, match=rf"nested too deeply \(5002 > {MAX_DEPTH}\)"):
        parse("signal x\nspec " + "not " * 5000 + "x <= 1")


def test_a_20000_term_sum_gets_a_clean_error() -> None:
    with pytest.raises(SpecTooDeepError, match=rf"nested too deeply \(20001 > {MAX_DEPTH}\)") as info:
        parse("spec " + " + ".join(["x"] * 20_000) + " <= 1")
    assert info.value.span is not None and info.value.span.column == 6


def test_the_limit_is_exact() -> None:
    assert nesting_depth(parse("spec " + "not " * (MAX_DEPTH - 1) + "x").statements[0].body) == MAX_DEPTH  # type: ignore[union-attr]
    with pytest.raises(SpecTooDeepError, match=rf"\({MAX_DEPTH + 1} > {MAX_DEPTH}\)"):
        parse("spec " + "not " * MAX_DEPTH + "x")


def test_const_and_formula_bodies_are_limited_too() -> None:
    with pytest.raises(SpecTooDeepError):
        parse("const c = " + "-" * 300 + "1")
    with pytest.raises(SpecTooDeepError):
        parse("f = " + "not " * 300 + "x")


def test_grouping_a_long_chain_stays_under_the_limit() -> None:
    terms = [f"x <= {i}" for i in range(2048)]
    while len(terms) > 1:
        terms = [f"({a} and {b})" for a, b in zip(terms[::2], terms[1::2], strict=True)]
    body = parse("spec " + terms[0]).statements[0].body  # type: ignore[union-attr]
    assert nesting_depth(body) == 11 + 2


def test_trees_at_the_limit_compare_hash_repr_and_print() -> None:
    # why the limit is what it is: dataclass __eq__/__hash__/__repr__ recurse
    text = "spec " + " + ".join(["x"] * (MAX_DEPTH - 1)) + " <= 1"
    m1, m2 = parse(text), parse(text)
    assert m1 == m2 and hash(m1) == hash(m2) and len(repr(m1)) > MAX_DEPTH
    assert parse(to_text(m1)) == m1


def test_beyond_the_limit_dataclass_equality_would_recurse() -> None:
    def chain(n: int) -> ast.Node:
        node: ast.Node = ast.Name("x")
        for _ in range(n):
            node = ast.Not(node)
        return node
    with pytest.raises(RecursionError):
        _ = chain(5000) == chain(5000)


@pytest.mark.parametrize("text", [
    "spec " + "(" * 20_000 + "x",
    "spec " + "(" * 20_000 + "x $",
    "spec " + " and ".join(["x"] * 20_000) + " )",
    "spec " + "not " * 20_000,
])
def test_syntax_errors_in_deep_input_are_clean(text: str) -> None:
    with pytest.raises(SpecSyntaxError):
        parse(text)


def test_depth_of_shared_subtrees_is_linear() -> None:
    node: ast.Node = ast.Name("x")
    for _ in range(60):  # as a tree this has 2**60 leaves; as a DAG 61 nodes
        node = ast.And(node, node)
    assert nesting_depth(node) == 61
    with pytest.raises(SpecTooDeepError, match=r"\(61 > 50\)"):
        check_depth(node, limit=50)


def test_walk_helpers() -> None:
    body = parse("spec G[0,2] (x <= 1 U[1,3] -y)").statements[0].body  # type: ignore[union-attr]
    assert [type(c).__name__ for c in children(body)] == ["Interval", "Until"]
    assert [type(n).__name__ for n in iter_nodes(body)] == [
        "Always", "Interval", "Number", "Number", "Until", "Interval", "Number", "Number",
        "Comparison", "Name", "Number", "Neg", "Name"]
    assert children(ast.Name("x")) == ()
