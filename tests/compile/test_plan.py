"""Lowering: negation normal form, sharing, exact simplifications, depth, demand-driven ranges."""
from __future__ import annotations

import numpy as np

from stlc.check.spec import CheckedSpec
from stlc.compile.compiled import CompiledSpec
from stlc.compile.plan import horizon, lower
from stlc.compile.schedule import schedule
from stlc.syntax.ast import (
    Always,
    And,
    BinOp,
    BoolConst,
    Comparison,
    Eventually,
    Implies,
    Interval,
    Module,
    Not,
    Number,
    Or,
    SignalRef,
    Until,
)

x, y = SignalRef("x", 0), SignalRef("y", 1)


def num(v: float) -> Number:
    return Number(float(v), repr(float(v)))


def iv(a: int, b: int) -> Interval:
    return Interval(num(a), num(b))


def kinds(node, **kw) -> list[str]:
    return [op.kind for op in lower([node], **kw).ops]


def test_double_negation_and_negated_comparisons_cost_nothing():
    p = Comparison("<=", x, num(1))
    assert kinds(Not(Not(p))) == kinds(p) == ["signal", "const", "pred"]
    flipped = lower([Not(p)]).ops[-1]
    assert (flipped.kind, flipped.cmp) == ("pred", ">")


def test_de_morgan_and_duality_of_temporal_operators():
    p, q = Comparison("<=", x, num(1)), Comparison(">", y, num(0))
    ops = lower([Not(And(Always(iv(0, 3), p), q))]).ops
    assert [o.kind for o in ops if o.kind not in ("signal", "const")] == ["pred", "eventually", "pred", "or"]
    assert [o.kind for o in lower([Implies(p, q)]).ops][-1] == "or"


def test_shared_subformulas_are_computed_once():
    band = And(Comparison("<=", num(3.75), x), Comparison("<=", x, num(5)))
    r1 = And(band, Comparison("<=", y, num(5)))
    r2 = And(And(Comparison("<=", num(3.75), x), Comparison("<=", x, num(5))), Comparison("<=", y, num(2)))
    ops = lower([And(Eventually(iv(0, 9), r1), Eventually(iv(0, 9), r2))]).ops
    assert sum(o.kind == "pred" for o in ops) == 4            # the x band appears once
    assert len(set(ops)) == len(ops)


def root(node):
    plan = lower([node])
    return plan.ops[plan.roots[0]]


def test_constant_simplifications_are_exact():
    p = Comparison("<=", x, num(1))
    assert root(And(p, BoolConst(True))) == root(p)
    assert root(Or(p, BoolConst(True))).truth is True
    assert root(Until(iv(0, 4), BoolConst(True), p)).kind == "eventually"
    assert root(Until(iv(2, 4), p, BoolConst(True))).kind == "always"
    assert root(Until(iv(0, 4), p, BoolConst(True))).truth is True
    assert root(Until(iv(0, 4), BoolConst(False), p)).kind == "pred"
    assert root(Always(iv(0, 0), p)) == root(p)
    nested = root(Always(iv(1, 2), Always(iv(3, 5), p)))
    assert (nested.kind, nested.lo, nested.hi) == ("always", 4, 7)
    assert lower([BinOp("*", num(2), num(3))]).ops[-1].value == 6.0


def test_thousands_of_nested_nots_and_a_deep_chain_lower_iteratively():
    node = Comparison("<", x, num(0))
    for _ in range(10_001):
        node = Not(node)
    assert lower([node]).ops[-1].cmp == ">="
    chain = Comparison("<=", x, num(0))
    for i in range(5_000):
        chain = And(chain, Comparison("<=", x, num(i + 1)))
    assert horizon(chain) == 0 and len(lower([chain]).ops) > 5_000


def test_a_dag_of_shared_references_costs_its_size():
    node = Eventually(iv(0, 1), Comparison(">", x, num(0)))
    for _ in range(60):                                        # 2**60 nodes unfolded
        node = And(node, node)
    assert len(lower([node]).ops) < 10 and horizon(node) == 1


def test_demand_driven_ranges():
    p = Comparison("<=", x, num(1))
    plan = lower([Always(iv(0, 900), Eventually(iv(0, 99), p))])
    s = schedule(plan, [(0, 1)], symbolic=False)             # only t = 0 is needed
    assert [(s.start[i], s.end[i]) for i, o in enumerate(plan.ops) if o.kind == "eventually"] == [(0, 901)]
    assert [(s.start[i], s.end[i]) for i, o in enumerate(plan.ops) if o.kind == "pred"] == [(0, 1000)]
    u = lower([Until(iv(2, 5), p, Comparison(">", y, num(0)))])
    su = schedule(u, [(0, 0)], symbolic=True)
    ends = {u.ops[i].cmp: (su.start[i], su.end[i]) for i, o in enumerate(u.ops) if o.kind == "pred"}
    assert ends == {"<=": (0, 4), ">": (2, 5)}                # p on [t, t+b-1], q on [t+a, t+b]


def test_root_reduction_and_deep_spec_compile_and_agree():
    """G[0,w] at t = 0 becomes a reduction; a 3,000-deep spec compiles and runs."""
    node = Comparison("<=", x, num(0.5))
    for i in range(3_000):
        node = Not(node) if i % 3 else Or(node, Comparison(">=", x, num(i)))
    phi = Always(iv(0, 7), node)
    spec = CompiledSpec(CheckedSpec(Module(()), ("x",), {}, phi, 7, None))
    traces = np.random.default_rng(0).random((3, 12, 1))
    all_t = spec.robustness(traces, all_times=True)
    assert all_t.shape == (3, 5)
    np.testing.assert_array_equal(spec.robustness(traces), all_t[:, 0])
