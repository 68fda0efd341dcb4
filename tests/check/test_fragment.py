"""The τd-MDP fragment, both directions: generated fragment specs are accepted with the
paper's T, τ, M; each mutation out of it is rejected under the rule it breaks."""
from __future__ import annotations

from hypothesis import given

from stlc.check.checker import check
from stlc.check.fragment import (
    RULE_INNER,
    RULE_SPEC,
    RULE_STATE,
    fragment_of,
    is_fragment_inner,
    is_fragment_spec,
    is_inner,
    is_predicate,
    is_state_formula,
    is_subformula,
)
from stlc.check.spec import Fragment
from stlc.syntax.ast import Always, And, BoolConst, Comparison, Eventually, Implies, Node, Not, Or, SignalRef, Until
from stlc.syntax.parser import parse
from stlc.syntax.printer import to_text

from .strategies import CHECK, SIGNALS, FragmentCase, fragment_specs, iv, module_of, mutated_specs, num


def p(i: int = 0) -> Comparison:
    return Comparison("<=", SignalRef("xyz"[i], i), num(i))


# --------------------------------------------------------------------------- properties
@CHECK
@given(fragment_specs())
def test_fragment_specs_are_accepted_with_the_papers_numbers(case: FragmentCase) -> None:
    checked = check(module_of(case.formula))
    frag = checked.require_fragment()
    assert checked.horizon == case.horizon                 # T = Te + τ - 1
    assert (frag.kind, frag.outer_end, frag.tau, frag.M) == (
        case.kind, case.outer_end, case.tau, len(case.leaves))
    assert frag.subformulas == case.leaves                 # left to right
    direct = fragment_of(case.formula)
    assert isinstance(direct, Fragment)
    assert all(a is b for a, b in zip(direct.subformulas, case.leaves, strict=True))
    assert is_fragment_spec(checked.formula) and is_inner(frag.inner)


@CHECK
@given(fragment_specs())
def test_fragment_specs_written_as_text_are_accepted(case: FragmentCase) -> None:
    """The same through the real front end: print, parse, check."""
    text = "signal " + ", ".join(SIGNALS) + "\nspec " + to_text(case.formula) + "\n"
    checked = check(parse(text, filename="generated.stl"))
    frag = checked.require_fragment()
    assert (checked.horizon, frag.tau, frag.M) == (case.horizon, case.tau, len(case.leaves))


@CHECK
@given(mutated_specs())
def test_mutations_are_rejected_under_the_rule_they_break(mutation: tuple[Node, str, str]) -> None:
    formula, rule, word = mutation
    checked = check(module_of(formula))   # still valid STL
    assert not checked.in_fragment and not is_fragment_spec(formula)
    messages = [e.message for e in checked.fragment_problems]
    assert any(rule in m and word in m for m in messages), messages
    assert all(e.hint for e in checked.fragment_problems)


# --------------------------------------------------------------------------- predicates
def test_named_predicates() -> None:
    sub = Eventually(iv(0, 3), And(p(0), Not(p(1))))
    assert is_predicate(p()) and is_predicate(BoolConst(True)) and not is_predicate(sub)
    assert is_state_formula(Implies(p(0), Or(p(1), BoolConst(False))))
    assert not is_state_formula(And(p(), sub))
    assert is_subformula(sub) and not is_subformula(Always(iv(0, 1), sub))
    assert is_inner(Or(sub, And(sub, Always(iv(2, 4), p())))) and not is_inner(Not(sub))
    assert is_fragment_inner is is_inner
    assert is_fragment_spec(Always(iv(0, 9), sub)) and not is_fragment_spec(Always(iv(1, 9), sub))


def test_implies_is_allowed_inside_a_state_formula() -> None:
    frag = fragment_of(Always(iv(0, 5), Eventually(iv(0, 2), Implies(p(0), p(1)))))
    assert isinstance(frag, Fragment) and frag.M == 1


def test_a_subformula_written_twice_counts_twice() -> None:
    sub = Eventually(iv(0, 99), p())
    frag = fragment_of(Always(iv(0, 900), And(sub, sub)))
    assert isinstance(frag, Fragment)
    assert frag.M == 2 and frag.subformulas[0] is frag.subformulas[1]


def test_deep_and_chains_are_fine() -> None:
    inner: Node = Eventually(iv(0, 1), p())
    for k in range(5_000):
        inner = And(inner, Always(iv(0, k % 7), p()))
    frag = fragment_of(Always(iv(0, 10), inner))
    assert isinstance(frag, Fragment) and frag.M == 5_001 and frag.tau == 7


# --------------------------------------------------------------------------- messages
def problems(formula: Node) -> list[tuple[str, str]]:
    found = fragment_of(formula)
    assert isinstance(found, list)
    return [(e.message, e.hint or "") for e in found]


def test_negated_eventually_suggests_always_not() -> None:
    ((message, hint),) = problems(Always(iv(0, 9), Not(Eventually(iv(2, 5), p()))))
    assert RULE_INNER in message and "negated" in message
    assert "G[2,5] not" in hint


def test_negated_always_suggests_eventually_not() -> None:
    ((_, hint),) = problems(Always(iv(0, 9), Not(Always(iv(0, 5), p()))))
    assert "F[0,5] not" in hint


def test_outer_start_suggests_the_equivalent_shift() -> None:
    inner = And(Eventually(iv(0, 99), p(0)), Eventually(iv(0, 99), p(1)))
    ((message, hint),) = problems(Always(iv(5, 900), inner))
    assert RULE_SPEC in message and "starts at 5" in message
    assert "G[0,895]" in hint and "F[5,104]" in hint and "equivalent" in hint


def test_nested_temporal_names_full_stl_and_merges_same_kind() -> None:
    ((message, hint),) = problems(Always(iv(0, 9), Always(iv(0, 5), Eventually(iv(0, 3), p()))))
    assert "full STL" in message and RULE_STATE in message and "unrolls it exactly" in hint
    ((_, hint),) = problems(Always(iv(0, 9), Always(iv(1, 5), Always(iv(2, 3), p()))))
    assert "G[3,8]" in hint


def test_until_is_unrolled_and_true_until_is_eventually() -> None:
    ((message, hint),) = problems(Always(iv(0, 9), Until(iv(0, 3), p(0), p(1))))
    assert "until" in message and "G[0,t'−1] p" in hint and "unrolls it exactly" in hint
    ((_, hint),) = problems(Always(iv(0, 9), Until(iv(0, 3), BoolConst(True), p(1))))
    assert "F[0,3]" in hint


def test_missing_outer_operator_suggests_wrapping() -> None:
    ((message, hint),) = problems(And(Eventually(iv(0, 9), p(0)), Eventually(iv(0, 9), p(1))))
    assert RULE_SPEC in message and "G[0,0]" in hint
    ((message, hint),) = problems(p())
    assert "no temporal operator" in message and "G[0,0] G[0,0]" in hint


def test_outer_and_of_equal_always_suggests_distributing() -> None:
    left = Always(iv(0, 9), Eventually(iv(0, 3), p(0)))
    right = Always(iv(0, 9), Eventually(iv(0, 4), p(1)))
    ((message, hint),) = problems(And(left, right))
    assert "`and`" in message and RULE_SPEC in message
    assert "G[0,9] (" in hint and "distributes" in hint
    ((_, hint),) = problems(Or(left, right))  # G does not distribute over or
    assert "unrolls it exactly" in hint


def test_state_formula_among_subformulas_suggests_g00() -> None:
    ((message, hint),) = problems(Always(iv(0, 9), And(Eventually(iv(0, 3), p()), p(1))))
    assert "state formula" in message and "G[0,0]" in hint


def test_implies_between_subformulas_suggests_not_or() -> None:
    ((message, hint),) = problems(
        Always(iv(0, 9), Implies(Eventually(iv(0, 3), p(0)), Always(iv(0, 2), p(1)))))
    assert "implies" in message and "G[0,3] not" in hint and " or " in hint


def test_every_problem_is_reported() -> None:
    inner = And(Not(Eventually(iv(0, 3), p())), Until(iv(0, 2), p(), p()))
    assert len(problems(Always(iv(4, 9), inner))) == 3
