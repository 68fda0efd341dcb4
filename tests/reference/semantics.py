"""The independent reference: Section II and IV of Ikemoto & Ushio, transcribed literally.

Every function here is a plain recursion on Python floats and lists, one time step at
a time, with no vectorisation, caching or cleverness, so that each line can be checked
against the paper (``shared/seeds/000_3926ff31299247db.txt``) and ``docs/DESIGN.md``
("Semantics") by eye.  The compiled evaluators are property-tested against it; it
must never import anything from ``stlc.compile``.

A *trace* is a sequence of states, a state a sequence of floats indexed by
``SignalRef.index``: ``trace[t][i]`` is signal ``i`` at time step ``t``.

    >>> from stlc.syntax.ast import Always, Comparison, Interval, Number, SignalRef
    >>> x = SignalRef("x", 0)
    >>> phi = Always(Interval(Number(0), Number(1)), Comparison("<=", x, Number(1.0)))
    >>> rho(phi, [[0.0], [0.5], [0.25]], 0)
    0.5
    >>> sat(phi, [[0.0], [0.5], [0.25]], 1), hrz(phi)
    (True, 1)
"""
from __future__ import annotations

import math
from collections.abc import Sequence

from stlc.syntax.ast import (
    Abs,
    Always,
    And,
    BinOp,
    BoolConst,
    Comparison,
    Eventually,
    Implies,
    Neg,
    Node,
    Not,
    Number,
    Or,
    SignalRef,
    Until,
    interval_bounds,
)

Trace = Sequence[Sequence[float]]
INF = math.inf


# --------------------------------------------------------------------------- h(x_t)
def value(expr: Node, trace: Trace, t: int) -> float:
    """The arithmetic term ``h(x_t)`` of a predicate (Sec. II, ψ := h(x) <= y), in float64.

    Evaluated in the order written, exactly as Python's IEEE doubles do it.
    """
    if isinstance(expr, SignalRef):
        return float(trace[t][expr.index])
    if isinstance(expr, Number):
        return float(expr.value)
    if isinstance(expr, Neg):
        return -value(expr.operand, trace, t)
    if isinstance(expr, Abs):
        return abs(value(expr.operand, trace, t))
    if isinstance(expr, BinOp):
        left, right = value(expr.left, trace, t), value(expr.right, trace, t)
        if expr.op == "+":
            return left + right
        if expr.op == "-":
            return left - right
        if expr.op == "*":
            return left * right
        if expr.op == "/":
            return left / right
        raise ValueError(f"unknown arithmetic operator {expr.op!r}")
    raise TypeError(f"not an arithmetic term: {expr!r}")


# --------------------------------------------------------------------------- quantitative
def rho(node: Node, trace: Trace, t: int) -> float:
    """ρ(x_{t:T}, node): the quantitative semantics of Sec. II, one clause per line.

    Predicates per DESIGN.md: ``l <= r`` / ``l < r`` give r − l (the paper's
    ρ(h(x) <= y) = y − h(x_t)); ``l >= r`` / ``l > r`` give l − r.  ¬ → −ρ, ∧ → min,
    ∨ → max, ``a implies b`` ≡ ¬a ∨ b, true/false → ±inf; G/F → min/max over
    t' ∈ [t+a, t+b].  Until (DESIGN.md): max over t' ∈ [t+a, t+b] of
    min(ρ(q, t'), min over t'' ∈ [t, t'−1] of ρ(p, t'')), an empty min being +inf.
    """
    if isinstance(node, Comparison):
        left, right = value(node.left, trace, t), value(node.right, trace, t)
        if node.op in ("<=", "<"):
            return right - left
        if node.op in (">=", ">"):
            return left - right
        raise ValueError(f"unknown comparison {node.op!r}")
    if isinstance(node, BoolConst):
        return INF if node.value else -INF
    if isinstance(node, Not):
        return -rho(node.operand, trace, t)
    if isinstance(node, And):
        return min(rho(node.left, trace, t), rho(node.right, trace, t))
    if isinstance(node, Or):
        return max(rho(node.left, trace, t), rho(node.right, trace, t))
    if isinstance(node, Implies):
        return max(-rho(node.left, trace, t), rho(node.right, trace, t))
    if isinstance(node, Always):
        a, b = interval_bounds(node.interval)
        return min(rho(node.operand, trace, s) for s in range(t + a, t + b + 1))
    if isinstance(node, Eventually):
        a, b = interval_bounds(node.interval)
        return max(rho(node.operand, trace, s) for s in range(t + a, t + b + 1))
    if isinstance(node, Until):
        a, b = interval_bounds(node.interval)
        best = -INF
        for s in range(t + a, t + b + 1):
            before = min((rho(node.left, trace, u) for u in range(t, s)), default=INF)
            best = max(best, min(rho(node.right, trace, s), before))
        return best
    raise TypeError(f"not a formula: {node!r}")


# --------------------------------------------------------------------------- Boolean
def sat(node: Node, trace: Trace, t: int) -> bool:
    """x_{t:T} ⊨ node: the Boolean semantics of Sec. II, computed by its own pass.

    Comparisons are exact (a strict predicate at l == r is *not* satisfied), never
    derived from ρ; until as in :func:`rho`: some t' ∈ [t+a, t+b] with q at t' and p
    at every t'' ∈ [t, t'−1].
    """
    if isinstance(node, Comparison):
        left, right = value(node.left, trace, t), value(node.right, trace, t)
        if node.op == "<=":
            return left <= right
        if node.op == "<":
            return left < right
        if node.op == ">=":
            return left >= right
        if node.op == ">":
            return left > right
        raise ValueError(f"unknown comparison {node.op!r}")
    if isinstance(node, BoolConst):
        return bool(node.value)
    if isinstance(node, Not):
        return not sat(node.operand, trace, t)
    if isinstance(node, And):
        return sat(node.left, trace, t) and sat(node.right, trace, t)
    if isinstance(node, Or):
        return sat(node.left, trace, t) or sat(node.right, trace, t)
    if isinstance(node, Implies):
        return (not sat(node.left, trace, t)) or sat(node.right, trace, t)
    if isinstance(node, Always):
        a, b = interval_bounds(node.interval)
        return all(sat(node.operand, trace, s) for s in range(t + a, t + b + 1))
    if isinstance(node, Eventually):
        a, b = interval_bounds(node.interval)
        return any(sat(node.operand, trace, s) for s in range(t + a, t + b + 1))
    if isinstance(node, Until):
        a, b = interval_bounds(node.interval)
        return any(
            sat(node.right, trace, s) and all(sat(node.left, trace, u) for u in range(t, s))
            for s in range(t + a, t + b + 1)
        )
    raise TypeError(f"not a formula: {node!r}")


# --------------------------------------------------------------------------- horizon
def hrz(node: Node) -> int:
    """hrz of Sec. II: 0 for predicates (and true/false), max over ∧ ∨ (and ⇒), same for ¬,
    b + hrz(inner) for G/F[a,b]; DESIGN.md: hrz(p U[a,b] q) = b + max(hrz p, hrz q).
    """
    if isinstance(node, (Comparison, BoolConst)):
        return 0
    if isinstance(node, Not):
        return hrz(node.operand)
    if isinstance(node, (And, Or, Implies)):
        return max(hrz(node.left), hrz(node.right))
    if isinstance(node, (Always, Eventually)):
        return interval_bounds(node.interval)[1] + hrz(node.operand)
    if isinstance(node, Until):
        return interval_bounds(node.interval)[1] + max(hrz(node.left), hrz(node.right))
    raise TypeError(f"not a formula: {node!r}")


def robustness_signal(node: Node, trace: Trace) -> list[float]:
    """ρ(x_{t:}, node) for every t ∈ [0, N−1−hrz(node)] (DESIGN.md, all_times=True)."""
    return [rho(node, trace, t) for t in range(len(trace) - hrz(node))]


def satisfaction_signal(node: Node, trace: Trace) -> list[bool]:
    """x_{t:} ⊨ node for every t where it is defined."""
    return [sat(node, trace, t) for t in range(len(trace) - hrz(node))]


# --------------------------------------------------------------------------- Sec. IV
def flags(subformulas: Sequence[Always | Eventually], window: Trace) -> list[float]:
    """The flag values f^i of Definition 2, Eqs. (G) and (F), with max ∅ = −inf.

    G[ts,te] ϕ: max{(te − l + 1)/(te − ts + 1) | l ∈ {ts..te}, ∀ l' ∈ {l..te}: x^τ[l'] ⊨ ϕ};
    F[ts,te] ϕ: max{(l − ts + 1)/(te − ts + 1) | l ∈ {ts..te}, x^τ[l] ⊨ ϕ}.
    """
    out = []
    for phi in subformulas:
        ts, te = interval_bounds(phi.interval)
        if isinstance(phi, Always):
            values = [(te - j + 1) / (te - ts + 1) for j in range(ts, te + 1)
                      if all(sat(phi.operand, window, k) for k in range(j, te + 1))]
        elif isinstance(phi, Eventually):
            values = [(j - ts + 1) / (te - ts + 1) for j in range(ts, te + 1)
                      if sat(phi.operand, window, j)]
        else:
            raise TypeError(f"not a sub-formula G/F: {phi!r}")
        out.append(max(values, default=-INF))
    return out


def flags_hat(subformulas: Sequence[Always | Eventually], window: Trace) -> list[float]:
    """The transformed flags f̂^i of Eq. (transformed): f − 1/2, or −1/2 when f = −inf."""
    return [f - 0.5 if f != -INF else -0.5 for f in flags(subformulas, window)]


def reward(kind: str, inner: Node, window: Trace, beta: float) -> float:
    """R_z of Definition 1, Eq. (reward_function), with DESIGN.md's two decisions.

    1(ρ(x^τ, φ) ≥ 0) is the Boolean x^τ ⊨ φ; G-type: −exp(−β·1), exactly the paper's;
    F-type: exp(β·(1 − 1)), the paper's exp(β·1) rescaled by e^{−β} (no overflow).
    """
    indicator = 1.0 if sat(inner, window, 0) else 0.0
    if kind == "G":
        return -math.exp(-beta * indicator)
    if kind == "F":
        return math.exp(beta * (indicator - 1.0))
    raise ValueError(f"kind must be 'G' or 'F', got {kind!r}")
