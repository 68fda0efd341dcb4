"""What check() returns: SignalRef leaves, folded constants (spans kept), named formulas
inlined as shared objects, implies kept; built from hand-made ASTs (no parser needed)."""
from __future__ import annotations

import pytest

from stlc.check.checker import check
from stlc.errors import Span, SpecError, SpecValueError
from stlc.syntax.ast import (
    Always,
    And,
    BinOp,
    Comparison,
    ConstDecl,
    Eventually,
    FormulaDecl,
    Implies,
    Interval,
    Module,
    Name,
    Node,
    Not,
    Number,
    SignalDecl,
    SignalRef,
    SpecDecl,
)

from .strategies import iv, num

SPAN = Span(3, 5, 3, 10, 40, 45)


def module(*statements: object) -> Module:
    return Module(tuple(statements))  # type: ignore[arg-type]


def le(left: Node, right: Node) -> Comparison:
    return Comparison("<=", left, right)


def paper_module() -> Module:
    """specs/two_wheeled_robot.stl, built by hand."""
    x, y = Name("x"), Name("y")

    def between(lo: float, e: Node, hi: float) -> And:
        return And(le(num(lo), e), le(e, num(hi)))

    return module(
        SignalDecl("x"), SignalDecl("y"), SignalDecl("theta"),
        FormulaDecl("region1", And(between(3.75, x, 5), between(3.75, y, 5))),
        FormulaDecl("region2", And(between(3.75, x, 5), between(1.25, y, 2.5))),
        SpecDecl(Always(iv(0, 900), And(Eventually(iv(0, 99), Name("region1")),
                                        Eventually(iv(0, 99), Name("region2"))))))


def test_the_papers_spec() -> None:
    checked = check(paper_module())
    frag = checked.require_fragment()
    assert checked.signals == ("x", "y", "theta")
    assert (checked.horizon, frag.kind, frag.outer_end, frag.tau, frag.M) == (999, "G", 900, 100, 2)
    assert checked.state_dims(2, 10) == (320, 25)      # Table I, the paper's Sec. V
    assert checked.state_dims(2, 0) == (300, 5)        # the τ-MDP: no past actions


def test_signals_become_signal_refs_with_their_index() -> None:
    checked = check(paper_module())
    region2 = checked.formula.operand.right.operand  # type: ignore[attr-defined]
    assert region2.right.left.right == SignalRef("y", 1)
    assert region2.left.left.right == SignalRef("x", 0)


def test_named_formulas_are_inlined_as_one_shared_object() -> None:
    p = le(Name("x"), num(1))
    checked = check(module(
        SignalDecl("x"), FormulaDecl("r", p),
        SpecDecl(Always(iv(0, 9), And(Eventually(iv(0, 3), Name("r")),
                                      Always(iv(0, 2), Name("r")))))))
    inner = checked.formula.operand  # type: ignore[attr-defined]
    assert inner.left.operand is inner.right.operand
    assert inner.left.operand == le(SignalRef("x", 0), num(1))


def test_constants_fold_into_numbers_keeping_the_span() -> None:
    checked = check(module(
        ConstDecl("b", BinOp("*", Name("a"), num(3))),   # uses a constant declared later
        ConstDecl("a", num(2)), SignalDecl("x"),
        SpecDecl(Always(Interval(num(0), Name("b")), le(Name("x"), BinOp("+", Name("a"), num(1), SPAN))))))
    assert checked.constants == {"a": 2.0, "b": 6.0}
    assert checked.formula.interval.hi == Number(6.0)  # type: ignore[attr-defined]
    bound = checked.formula.operand.right  # type: ignore[attr-defined]
    assert bound == Number(3.0) and bound.span == SPAN and bound.text == "3"
    assert checked.horizon == 6


def test_implies_is_kept() -> None:
    checked = check(module(SignalDecl("x"), SpecDecl(Always(iv(0, 5), Implies(
        le(Name("x"), num(1)), Eventually(iv(0, 2), le(num(0), Name("x"))))))))
    assert isinstance(checked.formula.operand, Implies)  # type: ignore[attr-defined]
    assert checked.horizon == 7 and not checked.in_fragment


def test_deep_nesting_checks_without_recursion_error() -> None:
    body: Node = le(Name("x"), num(1))
    for _ in range(10_000):
        body = Not(body)
    checked = check(module(SignalDecl("x"), SpecDecl(Eventually(iv(0, 3), Eventually(iv(0, 2), body)))))
    assert checked.horizon == 5 and checked.in_fragment


def test_long_chains_of_named_formulas() -> None:
    decls = [FormulaDecl("f0", le(Name("x"), num(0)))]
    decls += [FormulaDecl(f"f{i}", And(Name(f"f{i - 1}"), le(Name("x"), num(i))))
              for i in range(1, 3_000)]
    checked = check(module(SignalDecl("x"), *reversed(decls),
                           SpecDecl(Always(iv(0, 1), Eventually(iv(0, 1), Name("f2999"))))))
    assert checked.in_fragment


def test_require_fragment_raises_the_reasons() -> None:
    late = check(module(SignalDecl("x"), SpecDecl(Always(iv(1, 5), Eventually(iv(0, 1), le(Name("x"), num(0)))))))
    assert late.require_fragment() is late.unrolled and late.unrolled.outer_end == 4   # shifted exactly
    nested = Always(iv(0, 5), Eventually(iv(0, 300), Always(iv(0, 1), le(Name("x"), num(0)))))
    checked = check(module(SignalDecl("x"), SpecDecl(Always(iv(1, 5), nested))))
    with pytest.raises(SpecError, match="starts at 1"):
        checked.require_fragment()


def test_total_horizon_is_capped_even_when_each_bound_is_not() -> None:
    with pytest.raises(SpecValueError, match="beyond the cap"):
        check(module(SignalDecl("x"), SpecDecl(Always(iv(0, 900_000), Eventually(
            iv(0, 900_000), le(Name("x"), num(0)))))))


def test_exponential_sharing_stays_cheap() -> None:
    """``a_i = a_{i-1} and a_{i-1}``: 2**40 sub-formulae as written, 40 nodes as shared."""
    p = Eventually(iv(0, 1), le(Name("x"), num(0)))
    decls = [FormulaDecl("a0", p)] + [FormulaDecl(f"a{i}", And(Name(f"a{i - 1}"), Name(f"a{i - 1}")))
                                      for i in range(1, 41)]
    checked = check(module(SignalDecl("x"), *decls, SpecDecl(Always(iv(0, 5), Name("a40")))))
    assert checked.horizon == 6 and not checked.in_fragment
    assert "more than 100,000 sub-formulae" in checked.fragment_problems[0].message
