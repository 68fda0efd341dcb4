"""hrz against a plain recursive transcription of the paper (Sec. II), plus edge cases."""
from __future__ import annotations

from hypothesis import given, strategies as st

from stlc.check.horizon import MAX_HORIZON, hrz
from stlc.syntax.ast import Always, And, Comparison, Eventually, Implies, Node, Not, Or, SignalRef, Until

from .strategies import CHECK, intervals, iv, num, predicates

general_formulas = st.recursive(
    predicates,
    lambda s: st.one_of(
        st.builds(Not, s), st.builds(And, s, s), st.builds(Or, s, s), st.builds(Implies, s, s),
        st.builds(Always, intervals(), s), st.builds(Eventually, intervals(), s),
        st.builds(Until, intervals(), s, s)),
    max_leaves=10)


def paper_hrz(phi: Node) -> int:
    """Section II, line by line (with the until rule of docs/DESIGN.md)."""
    if isinstance(phi, Not):
        return paper_hrz(phi.operand)
    if isinstance(phi, (And, Or, Implies)):
        return max(paper_hrz(phi.left), paper_hrz(phi.right))
    if isinstance(phi, (Always, Eventually)):
        return int(phi.interval.hi.value) + paper_hrz(phi.operand)
    if isinstance(phi, Until):
        return int(phi.interval.hi.value) + max(paper_hrz(phi.left), paper_hrz(phi.right))
    return 0  # predicates ψ, true, false


@CHECK
@given(general_formulas)
def test_hrz_matches_the_papers_recursion(phi: Node) -> None:
    assert hrz(phi) == paper_hrz(phi)


def p() -> Comparison:
    return Comparison("<=", SignalRef("x", 0), num(1))


def test_the_papers_spec_has_horizon_999() -> None:
    inner = And(Eventually(iv(0, 99), p()), Eventually(iv(0, 99), p()))
    assert hrz(Always(iv(0, 900), inner)) == 999
    assert hrz(inner) + 1 == 100  # τ


def test_state_formula_rule_g_of_state_is_te() -> None:
    assert hrz(Always(iv(3, 7), And(p(), Not(p())))) == 7


def test_until_takes_b_plus_the_larger_operand() -> None:
    assert hrz(Until(iv(1, 4), Eventually(iv(0, 2), p()), Always(iv(0, 6), p()))) == 10


def test_shared_subtrees_are_linear_not_exponential() -> None:
    node: Node = Always(iv(0, 1), p())
    for _ in range(200):  # a DAG with 2**200 paths
        node = And(node, node)
    assert hrz(node) == 1


def test_deep_nesting_does_not_recurse() -> None:
    node: Node = p()
    for _ in range(20_000):
        node = Eventually(iv(0, 1), Not(node))
    assert hrz(node) == 20_000


def test_cap_is_a_million_steps() -> None:
    assert MAX_HORIZON == 1_000_000
