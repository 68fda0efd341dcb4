"""The horizon length hrz of Ikemoto & Ushio, Sec. II, and the cap stlc puts on it.

hrz(φ) is how many steps past ``t`` a trace must reach to decide φ at ``t``; a trace
of ``hrz(Φ) + 1`` samples decides the spec.  Exactly the paper's recursion:

    hrz(ψ) = 0                           (predicates, true/false)
    hrz(¬φ) = hrz(φ)
    hrz(φ1 ∧ φ2) = hrz(φ1 ∨ φ2) = max(hrz φ1, hrz φ2)     (also ``implies``)
    hrz(G[ts,te] φ) = hrz(F[ts,te] φ) = te + hrz(φ)
    hrz(φ1 U[ts,te] φ2) = te + max(hrz φ1, hrz φ2)

The paper's separate line hrz(G[ts,te] ϕ) = te for a state formula ϕ is the same
rule, since hrz(ϕ) = 0.
"""
from __future__ import annotations

from stlc.check.walk import children
from stlc.syntax.ast import Always, And, Eventually, Implies, Node, Not, Or, Until, interval_bounds

#: Largest horizon (in steps) stlc accepts.  Every evaluator allocates O(horizon)
#: per trace, so a typo like ``G[0,1e12]`` is refused at check time, before any
#: array exists.  A million steps is hours of data at kHz sampling.
MAX_HORIZON = 1_000_000


def hrz(node: Node) -> int:
    """The paper's horizon of a *checked* formula (integer interval bounds).

    Iterative and linear in the number of distinct nodes, so deep or shared
    (DAG) formulas are fine.

    >>> from stlc.syntax.ast import Comparison, Interval, Number, SignalRef
    >>> p = Comparison("<=", SignalRef("x", 0), Number(1.0))
    >>> def iv(a, b): return Interval(Number(float(a)), Number(float(b)))
    >>> hrz(Always(iv(0, 900), Eventually(iv(0, 99), p)))
    999
    """
    done: dict[int, int] = {}
    stack: list[tuple[Node, bool]] = [(node, False)]
    while stack:
        n, expanded = stack.pop()
        if id(n) in done:
            continue
        kids = children(n) if type(n) in _FORMULA_NODES else ()  # predicates: hrz 0
        if kids and not expanded:
            stack.append((n, True))
            stack.extend((k, False) for k in kids)
            continue
        own = interval_bounds(n.interval)[1] if type(n) in _TEMPORAL else 0  # type: ignore[union-attr]
        done[id(n)] = own + max((done[id(k)] for k in kids), default=0)
    return done[id(node)]


_TEMPORAL = frozenset({Always, Eventually, Until})
_FORMULA_NODES = _TEMPORAL | {Not, And, Or, Implies}
