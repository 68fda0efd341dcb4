"""Hypothesis strategies for random ASTs: every node type, random intervals.

Two shapes: ``typed_formulas`` are the specs people write (arithmetic inside
comparisons inside Boolean/temporal operators); ``any_nodes`` mixes every node
anywhere, which the unified grammar accepts syntactically, so the printer's
parenthesisation is tested against the parser in all combinations.  Only trees
the parser can produce are generated: expression numbers are non-negative (``-3``
parses as ``Neg(3)``), and names are never keywords.
"""
from __future__ import annotations

from hypothesis import strategies as st

from stlc.syntax import ast

KEYWORDS = frozenset({
    "signal", "const", "spec", "not", "and", "or", "implies", "U", "until", "G", "always",
    "F", "eventually", "abs", "true", "false",
})

names = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,5}", fullmatch=True).filter(lambda s: s not in KEYWORDS)
magnitudes = st.one_of(
    st.floats(min_value=0.0, allow_nan=False),           # includes inf (printed 1e999)
    st.integers(min_value=0, max_value=10**6).map(float),
)
numbers = magnitudes.map(ast.Number)
bounds = st.one_of(
    st.floats(allow_nan=False).map(ast.Number),           # negative, fractional: checker's job
    st.integers(min_value=-5, max_value=1000).map(lambda i: ast.Number(float(i))),
    names.map(ast.Name),
)
intervals = st.builds(ast.Interval, bounds, bounds)
cmp_ops = st.sampled_from(["<=", "<", ">=", ">"])
arith_ops = st.sampled_from(["+", "-", "*", "/"])
bools = st.booleans().map(ast.BoolConst)


def _arith(children: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(
        st.builds(ast.Neg, children),
        st.builds(ast.Abs, children),
        st.builds(ast.BinOp, arith_ops, children, children),
    )


def _formula(children: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(
        st.builds(ast.Not, children),
        st.builds(ast.And, children, children),
        st.builds(ast.Or, children, children),
        st.builds(ast.Implies, children, children),
        st.builds(ast.Always, intervals, children),
        st.builds(ast.Eventually, intervals, children),
        st.builds(ast.Until, intervals, children, children),
    )


def _chain(operands: st.SearchStrategy) -> st.SearchStrategy:
    """``lo <= x <= hi`` as the parser builds it: And of two comparisons sharing x."""
    def build(lo: ast.Node, op1: str, mid: str, op2: str, hi: ast.Node) -> ast.Node:
        return ast.And(ast.Comparison(op1, lo, ast.Name(mid)), ast.Comparison(op2, ast.Name(mid), hi))
    return st.builds(build, operands, cmp_ops, names, cmp_ops, operands)


arithmetic = st.recursive(st.one_of(numbers, names.map(ast.Name)), _arith, max_leaves=8)
predicates = st.one_of(st.builds(ast.Comparison, cmp_ops, arithmetic, arithmetic), _chain(arithmetic), bools,
                       names.map(ast.Name))
typed_formulas = st.recursive(predicates, _formula, max_leaves=12)

any_nodes = st.recursive(
    st.one_of(numbers, names.map(ast.Name), bools),
    lambda c: st.one_of(_arith(c), _formula(c), st.builds(ast.Comparison, cmp_ops, c, c), _chain(c)),
    max_leaves=16,
)

statements = st.one_of(
    names.map(ast.SignalDecl),
    st.builds(ast.ConstDecl, names, arithmetic),
    st.builds(ast.FormulaDecl, names, typed_formulas),
    st.builds(ast.SpecDecl, st.one_of(typed_formulas, any_nodes)),
)
modules = st.lists(statements, max_size=6).map(lambda s: ast.Module(tuple(s)))
