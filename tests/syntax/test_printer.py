"""The printer: minimal parentheses, ASCII keywords, and parse(to_text(m)) == m."""
from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings

from stlc.syntax import ast
from stlc.syntax.parser import parse
from stlc.syntax.printer import format_number, to_text

from .strategies import any_nodes, modules, typed_formulas

ROUND_TRIP = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def spec_of(node: ast.Node) -> ast.Module:
    return ast.Module((ast.SpecDecl(node),))


@ROUND_TRIP
@given(typed_formulas)
def test_round_trip_of_typed_formulas(formula: ast.Node) -> None:
    module = spec_of(formula)
    assert parse(to_text(module)) == module


@ROUND_TRIP
@given(any_nodes)
def test_round_trip_of_any_node_mix(node: ast.Node) -> None:
    module = spec_of(node)
    assert parse(to_text(module)) == module


@settings(max_examples=100, deadline=None)
@given(modules)
def test_round_trip_of_modules(module: ast.Module) -> None:
    assert parse(to_text(module)) == module


@pytest.mark.parametrize("text, printed", [
    ("!(x<=1) && y ≥ 2 → F[0,1] z", "not x <= 1 and y >= 2 implies F[0,1] z"),
    ("(a -> b) -> c", "(a implies b) implies c"),
    ("a -> (b -> c)", "a implies b implies c"),
    ("(a or b) and c", "(a or b) and c"),
    ("a or (b and c)", "a or b and c"),
    ("(a and b) and c", "a and b and c"),
    ("a and (b and c)", "a and (b and c)"),
    ("(p U[0,1] q) U[0,2] r", "(p U[0,1] q) U[0,2] r"),
    ("p U[0,1] (q U[0,2] r)", "p U[0,1] q U[0,2] r"),
    ("(not p) U[0,1] q", "not p U[0,1] q"),
    ("not (p U[0,1] q)", "not (p U[0,1] q)"),
    ("□[0,5] ◇[1,2] x", "G[0,5] F[1,2] x"),
    ("always[0,5] (eventually[1,2] x until[0,3] y)", "G[0,5] (F[1,2] x U[0,3] y)"),
    ("(x + y) * z", "(x + y) * z"),
    ("x - (y - z)", "x - (y - z)"),
    ("(x - y) - z", "x - y - z"),
    ("x / (y * z)", "x / (y * z)"),
    ("-(x + 1)", "-(x + 1)"),
    ("- -x", "-(-x)"),
    ("x - -3", "x - -3"),
    ("abs(x - 1.50) <= 2.0e1", "abs(x - 1.5) <= 20"),
    ("3.75 <= x <= 5", "3.75 <= x <= 5"),
    ("a < b <= c < d", "a < b <= c < d"),
    ("(a <= b) <= c", "(a <= b) <= c"),
    ("x <= 1 and x <= 2", "x <= 1 and x <= 2"),
    ("x <= 1 and 1 <= y", "x <= 1 and 1 <= y"),
    ("not (a <= x <= b)", "not a <= x <= b"),
    ("G[-1, 0.5] x", "G[-1,0.5] x"),
    ("G[0, T] x", "G[0,T] x"),
    ("true or false", "true or false"),
])
def test_printed_form(text: str, printed: str) -> None:
    body = parse("spec " + text).statements[0].body  # type: ignore[union-attr]
    assert to_text(body) == printed
    assert parse("spec " + printed).statements[0].body == body  # type: ignore[union-attr]


def test_module_printing_groups_signals_and_ends_lines() -> None:
    text = "signal x\nsignal y, z\nconst c = 2 * 3\nr = x <= c\nspec G[0,c] r\n"
    assert to_text(parse(text)) == "signal x, y, z\nconst c = 2 * 3\nr = x <= c\nspec G[0,c] r\n"
    assert to_text(ast.Module(())) == ""


def test_statements_and_intervals_print_alone() -> None:
    module = parse("signal x\nspec G[0,10] x <= 1")
    assert to_text(module.statements[0]) == "signal x"
    assert to_text(module.statements[1]) == "spec G[0,10] x <= 1"
    assert to_text(ast.Interval(ast.Number(0.0), ast.Name("T"))) == "[0,T]"


def test_checked_trees_print_signal_refs_by_name() -> None:
    node = ast.Always(ast.Interval(ast.Number(0.0), ast.Number(5.0)),
                      ast.Comparison("<=", ast.SignalRef("x", 0), ast.Number(-3.0)))
    assert to_text(node) == "G[0,5] x <= -3"
    assert to_text(ast.Neg(ast.Number(-3.0))) == "-(-3)"


@pytest.mark.parametrize("value, text", [
    (0.0, "0"), (-0.0, "0"), (3.0, "3"), (0.25, "0.25"), (1e-05, "1e-05"),
    (1e16, "1e+16"), (123456789.0, "123456789"), (math.inf, "1e999"), (-math.inf, "-1e999"),
    (-2.5, "-2.5"), (5e-324, "5e-324"), (1.7976931348623157e308, "1.7976931348623157e+308"),
])
def test_numbers_print_to_literals_that_read_back_exactly(value: float, text: str) -> None:
    assert format_number(value) == text
    assert float(text) == value


def test_nan_has_no_literal_and_prints_as_a_name() -> None:
    assert format_number(math.nan) == "nan"


def test_printing_is_not_recursive() -> None:
    node: ast.Node = ast.Name("x")
    for _ in range(50_000):
        node = ast.Not(ast.And(node, ast.Name("y")))
    text = to_text(node)
    assert text.startswith("not (not (") and text.endswith(" and y)")


def test_long_comparison_chains_print_in_linear_time() -> None:
    node: ast.Node = ast.Comparison("<=", ast.Name("a"), ast.Name("x0"))
    for i in range(1, 20_000):
        node = ast.And(node, ast.Comparison("<=", ast.Name(f"x{i - 1}"), ast.Name(f"x{i}")))
    assert to_text(node).count("<=") == 20_000
    broken = ast.And(ast.Name("p"), ast.Comparison("<=", ast.Name("a"), ast.Name("b")))
    for _ in range(20_000):
        broken = ast.And(broken, ast.Comparison("<=", ast.Name("b"), ast.Name("c")))
    assert to_text(broken).count(" and ") == 20_001  # no chain: "p" is not a comparison
