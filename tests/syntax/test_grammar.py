"""Every construct of the spec language, each alias, and the precedence rules."""
from __future__ import annotations

import math

import pytest

from stlc.syntax import ast
from stlc.syntax.ast import (
    Abs,
    Always,
    And,
    BinOp,
    BoolConst,
    Comparison,
    ConstDecl,
    Eventually,
    FormulaDecl,
    Implies,
    Interval,
    Module,
    Name,
    Neg,
    Not,
    Number,
    Or,
    SignalDecl,
    SpecDecl,
    Until,
)
from stlc.syntax.parser import parse


def body(text: str) -> ast.Node:
    """The formula of ``spec <text>``."""
    statement = parse("spec " + text).statements[0]
    assert isinstance(statement, SpecDecl)
    return statement.body


def num(value: float) -> Number:
    return Number(float(value))


def iv(lo: float | str, hi: float | str) -> Interval:
    def bound(b: float | str) -> ast.Node:
        return Name(b) if isinstance(b, str) else num(b)
    return Interval(bound(lo), bound(hi))


x, y, z, p, q, r, a, b, c = (Name(n) for n in "xyzpqrabc")


def le(left: ast.Node, right: ast.Node) -> Comparison:
    return Comparison("<=", left, right)


# ------------------------------------------------------------------ statements
def test_signal_declaration_lists_names_in_order() -> None:
    assert parse("signal x, y, theta").statements == (SignalDecl("x"), SignalDecl("y"), SignalDecl("theta"))


def test_constants_take_arithmetic_over_numbers_and_constants() -> None:
    module = parse("const v_max = 1.5\nconst twice = 2 * v_max + 1")
    assert module.statements == (
        ConstDecl("v_max", num(1.5)),
        ConstDecl("twice", BinOp("+", BinOp("*", num(2), Name("v_max")), num(1))),
    )


def test_named_formulas_in_any_order() -> None:
    module = parse("spec G[0,9] region1\nregion1 = 3.75 <= x <= 5 and 3.75 <= y <= 5")
    chain_x = And(Comparison("<=", num(3.75), x), Comparison("<=", x, num(5)))
    chain_y = And(Comparison("<=", num(3.75), y), Comparison("<=", y, num(5)))
    assert module.statements == (
        SpecDecl(Always(iv(0, 9), Name("region1"))),
        FormulaDecl("region1", And(chain_x, chain_y)),
    )


def test_paper_spec() -> None:
    module = parse("spec G[0,900] (F[0,99] region1 and F[0,99] region2)")
    assert module.statements == (SpecDecl(Always(iv(0, 900), And(
        Eventually(iv(0, 99), Name("region1")), Eventually(iv(0, 99), Name("region2"))))),)


def test_an_empty_file_is_the_checkers_no_spec_error() -> None:
    checker = pytest.importorskip("stlc.check.checker")
    from stlc.errors import SpecError
    with pytest.raises(SpecError, match="spec"):  # BAD-INPUTS 1, end to end
        checker.check(parse("# nothing but a comment\n"))


def test_zero_or_several_specs_are_syntactically_fine() -> None:
    assert parse("").statements == ()
    assert parse("# only a comment\n\n   # another\n").statements == ()
    assert len(parse("spec x\nspec y").statements) == 2  # "exactly one" is the checker's rule


# ------------------------------------------------------------------ predicates
@pytest.mark.parametrize("text, expected", [
    ("x + y", BinOp("+", x, y)),
    ("x - y", BinOp("-", x, y)),
    ("x * y", BinOp("*", x, y)),
    ("x / y", BinOp("/", x, y)),
    ("-x", Neg(x)),
    ("-3", Neg(num(3))),
    ("(x)", x),
    ("abs(x - 1)", Abs(BinOp("-", x, num(1)))),
    ("x + y * z", BinOp("+", x, BinOp("*", y, z))),
    ("(x + y) * z", BinOp("*", BinOp("+", x, y), z)),
    ("x - y - z", BinOp("-", BinOp("-", x, y), z)),
    ("x / y / z", BinOp("/", BinOp("/", x, y), z)),
    ("-x * y", BinOp("*", Neg(x), y)),
    ("x * -y", BinOp("*", x, Neg(y))),
    ("- - x", Neg(Neg(x))),
    ("x-1", BinOp("-", x, num(1))),
])
def test_arithmetic(text: str, expected: ast.Node) -> None:
    assert body(text) == expected


@pytest.mark.parametrize("text, value", [
    ("1", 1.0), ("1.5", 1.5), ("0.25", 0.25), (".5", 0.5), ("5.", 5.0), ("1e3", 1000.0),
    ("2.5E-3", 0.0025), ("1e+2", 100.0), ("007", 7.0), ("1e400", math.inf),
])
def test_number_literals(text: str, value: float) -> None:
    number = body(text)
    assert isinstance(number, Number) and number.value == value and number.text == text


def test_a_5000_digit_literal_is_inf_not_a_crash() -> None:
    number = body("9" * 5000)
    assert isinstance(number, Number) and number.value == math.inf and len(number.text) == 5000


@pytest.mark.parametrize("name", ["nan", "inf", "NaN", "Infinity"])
def test_nan_and_inf_are_plain_names(name: str) -> None:
    assert body(name) == Name(name)


@pytest.mark.parametrize("op, expected", [
    ("<=", "<="), ("<", "<"), (">=", ">="), (">", ">"), ("≤", "<="), ("≥", ">="),
])
def test_comparisons(op: str, expected: str) -> None:
    assert body(f"x {op} 1") == Comparison(expected, x, num(1))


@pytest.mark.parametrize("text, expected", [
    ("a <= x <= b", And(le(a, x), le(x, b))),
    ("a < x ≤ b", And(Comparison("<", a, x), le(x, b))),
    ("a <= x <= y <= b", And(And(le(a, x), le(x, y)), le(y, b))),
    ("1 >= x > 0", And(Comparison(">=", num(1), x), Comparison(">", x, num(0)))),
    ("a + 1 <= x * 2 <= b", And(le(BinOp("+", a, num(1)), BinOp("*", x, num(2))),
                                le(BinOp("*", x, num(2)), b))),
])
def test_chained_comparisons(text: str, expected: ast.Node) -> None:
    assert body(text) == expected


# ------------------------------------------------------------------ Boolean and temporal aliases
@pytest.mark.parametrize("word", ["not", "!", "¬"])
def test_not_aliases(word: str) -> None:
    assert body(f"{word} x") == Not(x)
    assert body(f"{word}(x)") == Not(x)


@pytest.mark.parametrize("word", ["and", "&", "&&", "∧"])
def test_and_aliases(word: str) -> None:
    assert body(f"x {word} y") == And(x, y)


@pytest.mark.parametrize("word", ["or", "|", "||", "∨"])
def test_or_aliases(word: str) -> None:
    assert body(f"x {word} y") == Or(x, y)


@pytest.mark.parametrize("word", ["implies", "->", "→"])
def test_implies_aliases(word: str) -> None:
    assert body(f"x {word} y") == Implies(x, y)


def test_boolean_constants() -> None:
    assert body("true or false") == Or(BoolConst(True), BoolConst(False))


@pytest.mark.parametrize("word", ["G", "always", "□"])
def test_always_aliases(word: str) -> None:
    assert body(f"{word}[0,5] x") == Always(iv(0, 5), x)
    assert body(f"{word} [ 0 , 5 ] x") == Always(iv(0, 5), x)


@pytest.mark.parametrize("word", ["F", "eventually", "◇"])
def test_eventually_aliases(word: str) -> None:
    assert body(f"{word}[2,7] x") == Eventually(iv(2, 7), x)


@pytest.mark.parametrize("word", ["U", "until"])
def test_until_aliases(word: str) -> None:
    assert body(f"p {word}[0,5] q") == Until(iv(0, 5), p, q)


@pytest.mark.parametrize("text, expected", [
    ("G[0,T] x", Always(iv(0, "T"), x)),
    ("G[-1,5] x", Always(Interval(Number(-1.0), num(5)), x)),
    ("G[0,1.5] x", Always(iv(0, 1.5), x)),
    ("G[10,0] x", Always(iv(10, 0), x)),
    ("G[0,1e12] x", Always(iv(0, 1e12), x)),
])
def test_interval_bounds_as_written_for_the_checker(text: str, expected: ast.Node) -> None:
    assert body(text) == expected


def test_negative_bound_keeps_its_text() -> None:
    lo = body("G[-1,5] x").interval.lo  # type: ignore[union-attr]
    assert isinstance(lo, Number) and lo.text == "-1" and lo.value == -1.0


# ------------------------------------------------------------------ precedence
@pytest.mark.parametrize("text, expected", [
    ("not a and b", And(Not(a), b)),
    ("a or b and c", Or(a, And(b, c))),
    ("a and b or c", Or(And(a, b), c)),
    ("a and b and c", And(And(a, b), c)),
    ("a or b or c", Or(Or(a, b), c)),
    ("a -> b -> c", Implies(a, Implies(b, c))),
    ("a or b -> c", Implies(Or(a, b), c)),
    ("a -> b or c", Implies(a, Or(b, c))),
    ("p U[0,5] q and r", And(Until(iv(0, 5), p, q), r)),
    ("r or p U[0,5] q", Or(r, Until(iv(0, 5), p, q))),
    ("p U[0,1] q U[0,2] r", Until(iv(0, 1), p, Until(iv(0, 2), q, r))),
    ("G[0,5] x <= 3", Always(iv(0, 5), le(x, num(3)))),
    ("G[0,5] p U[0,1] q", Until(iv(0, 1), Always(iv(0, 5), p), q)),
    ("not p U[0,1] q", Until(iv(0, 1), Not(p), q)),
    ("not x <= 3", Not(le(x, num(3)))),
    ("not not x", Not(Not(x))),
    ("F[0,1] G[0,2] x", Eventually(iv(0, 1), Always(iv(0, 2), x))),
    ("G[0,5] a and b", And(Always(iv(0, 5), a), b)),
    ("G[0,5] (a and b)", Always(iv(0, 5), And(a, b))),
    ("a <= b and c", And(le(a, b), c)),
    ("not a -> b", Implies(Not(a), b)),
    ("-x <= 3", le(Neg(x), num(3))),
    ("x + 1 <= y * 2", le(BinOp("+", x, num(1)), BinOp("*", y, num(2)))),
    ("(x <= 1) + 1", BinOp("+", le(x, num(1)), num(1))),  # the checker reports the type error
])
def test_precedence(text: str, expected: ast.Node) -> None:
    assert body(text) == expected


# ------------------------------------------------------------------ keywords glued to names
@pytest.mark.parametrize("name", [
    "notx", "G1", "Fx", "Ux", "always_on", "eventually2", "until_done", "andy", "orbit",
    "implies_x", "abs_x", "true1", "falsey", "spec_x", "signal_y", "constant", "Gx", "F_",
])
def test_keywords_glued_to_names_are_names(name: str) -> None:
    assert body(f"{name} <= 1") == le(Name(name), num(1))
    assert body(f"not {name}") == Not(Name(name))


def test_glued_keyword_after_an_operand_is_not_split() -> None:
    from stlc.errors import SpecSyntaxError
    with pytest.raises(SpecSyntaxError, match="found name 'andy'"):
        parse("spec x andy")


def test_statement_keywords_may_start_formula_names() -> None:
    module = parse("signalled = x <= 1\nspecial = x > 2\nconstant = y\nspec signalled")
    assert [s.name for s in module.statements[:3]] == ["signalled", "special", "constant"]  # type: ignore[union-attr]


def test_operator_letters_are_names_where_no_operator_fits() -> None:
    # after `signal` only a name can follow, so the contextual lexer reads G as one;
    # the checker then reports keywords used as names.
    assert parse("signal G, F, U, not").statements == tuple(SignalDecl(n) for n in ["G", "F", "U", "not"])


# ------------------------------------------------------------------ layout
def test_comments_blank_lines_crlf_and_no_final_newline() -> None:
    text = "# header\r\n\r\nsignal x   # state\r\n\r\n\r\nspec x <= 1 # done"
    assert parse(text).statements == (SignalDecl("x"), SpecDecl(le(x, num(1))))


def test_a_formula_continues_inside_parentheses() -> None:
    text = "spec G[0,5] (x <= 1\n\n   # comment inside\n   and y <= 2)\nsignal x"
    assert parse(text).statements[0] == SpecDecl(Always(iv(0, 5), And(le(x, num(1)), le(y, num(2)))))


def test_a_formula_continues_after_a_trailing_operator() -> None:
    assert body("x <= 1 and\n  y <= 2 or\n  z") == Or(And(le(x, num(1)), le(y, num(2))), z)
    assert body("G[0,5]\n x") == Always(iv(0, 5), x)
    assert parse("const c =\n  3").statements == (ConstDecl("c", num(3)),)


def test_a_formula_continues_before_a_leading_operator() -> None:
    assert body("x <= 1\n  and y <= 2\n  -> z") == Implies(And(le(x, num(1)), le(y, num(2))), z)
    assert body("x\n - 1 <= 2") == le(BinOp("-", x, num(1)), num(2))


def test_a_newline_after_a_complete_statement_ends_it() -> None:
    module = parse("spec x\nspec y\nsignal until_x, and_y\nor_z = x")
    assert module.statements == (SpecDecl(x), SpecDecl(y), SignalDecl("until_x"), SignalDecl("and_y"),
                                 FormulaDecl("or_z", x))


def test_module_keeps_filename_and_source_outside_equality() -> None:
    m1 = parse("spec x", filename="a.stl")
    m2 = parse("spec   x # same", filename="b.stl")
    assert m1 == m2 and m1.filename == "a.stl" and m2.source == "spec   x # same"
    assert hash(m1) == hash(m2)
    assert parse("spec x").filename == "<string>"


def test_parse_is_reexported_from_the_package() -> None:
    import stlc

    assert stlc.parse("spec x") == Module((SpecDecl(x),))
