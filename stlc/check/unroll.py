"""Exact unrolling of bounded STL into the τd-MDP fragment ``Φ' = G/F[0,Te] φ'``.

The τd-MDP needs φ to be an and/or of sub-formulae G/F[ts,te] ϕ over state formulas.  In discrete
time every bounded operator is a finite min/max, so any bounded spec has such a form:

    G[a,b] ψ  = ⋀_{t=a..b} ψ@t        F[a,b] ψ = ⋁_{t=a..b} ψ@t        (ψ@t: ψ delayed by t)
    p U[a,b] q = ⋁_{t'=a..b} (q@t' ∧ G[0,t'−1] p)    (p strictly before q; G over [0,−1] is true)
    ϕ@t       = G[t,t] ϕ                               (a state formula at one step)

with negation pushed to the state formulas (¬G = F¬, ¬(p U q) its dual, a release).  Where the
sum collapses it is collapsed: G[a,b] G[c,d] ϕ = G[a+c,b+d] ϕ, G distributes over ∧ (F over ∨),
and a one-step leaf G[t,t] ϕ = F[t,t] ϕ joins either.  Each rewrite rearranges min and max of the
same numbers (negation is exact too), so ρ is *equal* in floating point, not just close, and the
Boolean semantics is the same, strict predicates and ρ = 0 included.

The spec's own outer ``G/F[lo,hi]`` is kept (shifted to start at 0) when there is one: its windows
are the τd-MDP's steps.  Otherwise the whole spec is decided on one window, ``G[0,0] φ'`` (a
top-level conjunction ``F[0,20] goal and G[0,20] safe``).  hrz(Φ') = hrz(Φ) always (hrz of an
until over-counts by a step or so; a ``G[h,h] true`` leaf pads φ' then), so the episode length
T = hrz(Φ) and the window τ = T − Te + 1 are those of Definition 1.

Sizes are counted before anything is built (a run of shifted copies is one record), so a spec
that would unroll into millions of sub-formulae is refused in a few steps, with its numbers.

    >>> from stlc.syntax.parser import parse
    >>> from stlc.check.checker import check
    >>> spec = check(parse("signal a, b\\nspec F[0,15] G[0,5] a >= 0 and G[0,20] b >= 0"))
    >>> frag = spec.require_fragment()
    >>> (frag.kind, frag.outer_end, frag.tau, frag.M)
    ('G', 0, 21, 17)
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from stlc.check.spec import CheckedSpec, Fragment
from stlc.syntax.ast import (
    Always,
    And,
    BoolConst,
    Eventually,
    Implies,
    Node,
    Not,
    Or,
    Until,
    interval_bounds,
    step_interval,
)

#: Most sub-formulae an unrolling may have: each is one input of the agent's networks.
MAX_UNROLLED_M = 512

Show = Callable[[Node], str]


# --------------------------------------------------------------------------- the unrolled form
@dataclass(frozen=True, eq=False)
class _Leaf:
    """G (``conj``) or F over [lo, hi] of a state formula (its polarity already applied)."""

    conj: bool
    lo: int
    hi: int
    body: Node

    size = 1

    @property
    def reach(self) -> int:
        return self.hi


@dataclass(frozen=True, eq=False)
class _Junction:
    """⋀ (``conj``) or ⋁ of parts (result, first shift, count): copies at shifts off..off+count−1."""

    conj: bool
    parts: tuple[tuple[_Result, int, int], ...]
    size: int
    reach: int
    mergeable: bool          # a top-level part (through same-op junctions) merges into a window


@dataclass(frozen=True, eq=False)
class _Opaque:
    """A part already beyond the limit: only its numbers are kept (the spec is refused anyway)."""

    size: int
    reach: int


_Result = _Leaf | _Junction | _Opaque


def _mergeable(x: _Result, conj: bool) -> bool:
    """Whether a ⋀ (conj) / ⋁ window over ``x`` folds into one leaf instead of copies of it."""
    if isinstance(x, _Leaf):
        return x.conj == conj or x.lo == x.hi
    return isinstance(x, _Junction) and x.conj == conj and x.mergeable


class _Unroller:
    """U(node, polarity) → the unrolled form at shift 0, memoised per shared node."""

    def __init__(self, formula: Node, limit: int) -> None:
        self.limit = limit
        self.temporal = _temporal_ids(formula)
        self.memo: dict[tuple[int, bool], _Result] = {}
        self.multiplier: tuple[int, Node | None] = (0, None)   # the widest expansion, for hints

    def junction(self, conj: bool, parts: list[tuple[_Result, int, int]]) -> _Result:
        size = sum(x.size * n for x, _, n in parts)
        reach = max(x.reach + off + n - 1 for x, off, n in parts)
        if size > self.limit:
            return _Opaque(size, reach)
        if len(parts) == 1 and parts[0][1:] == (0, 1):
            return parts[0][0]
        return _Junction(conj, tuple(parts), size, reach, any(_mergeable(x, conj) for x, _, _ in parts))

    def window(self, conj: bool, a: int, b: int, body: _Result, source: Node | None = None) -> _Result:
        """⋀/⋁ over t ∈ [a, b] of body@t, merging what merges (module docstring)."""
        tops = _tops(body, conj)
        if not any(_mergeable(x, conj) for x, _, _ in tops):
            self._note(body.size * (b - a + 1), source)
            return self.junction(conj, [(body, a, b - a + 1)])
        parts: list[tuple[_Result, int, int]] = []
        for x, off, n in tops:
            if _mergeable(x, conj):   # a run of n shifted copies of one leaf: one leaf over the union
                assert isinstance(x, _Leaf)
                parts.append((_Leaf(conj, x.lo + off + a, x.hi + off + n - 1 + b, x.body), 0, 1))
            else:
                self._note(x.size * n * (b - a + 1), source)
                parts.extend((x, off + i + a, b - a + 1) for i in range(n))
        return self.junction(conj, parts)

    def _note(self, size: int, source: Node | None) -> None:
        if source is not None and size > self.multiplier[0]:
            self.multiplier = (size, source)

    def __call__(self, node: Node, pos: bool = True) -> _Result:
        while isinstance(node, Not):
            node, pos = node.operand, not pos
        key = (id(node), pos)
        if key not in self.memo:
            self.memo[key] = self._unroll(node, pos)
        return self.memo[key]

    def _unroll(self, node: Node, pos: bool) -> _Result:
        if id(node) not in self.temporal:
            return _Leaf(True, 0, 0, node if pos else Not(node))
        if isinstance(node, (And, Or)):
            conj = isinstance(node, And) == pos
            return self.junction(conj, [(self(node.left, pos), 0, 1), (self(node.right, pos), 0, 1)])
        if isinstance(node, Implies):                        # ¬a ∨ b
            return self.junction(not pos, [(self(node.left, not pos), 0, 1), (self(node.right, pos), 0, 1)])
        if isinstance(node, (Always, Eventually)):
            a, b = interval_bounds(node.interval)
            return self.window(isinstance(node, Always) == pos, a, b, self(node.operand, pos), node)
        if isinstance(node, Until):
            return self._until(node, pos)
        raise TypeError(f"cannot unroll {type(node).__name__}")

    def _until(self, node: Until, pos: bool) -> _Result:
        """⋁_{t'} (q@t' ∧ G[0,t'−1] p); negated: ⋀_{t'} (¬q@t' ∨ F[0,t'−1] ¬p)."""
        a, b = interval_bounds(node.interval)
        q = self(node.right, pos)
        p = self(node.left, pos) if b >= 1 else None      # p U[0,0] q is q: p is never read
        if b - a + 1 > self.limit:                         # one q leaf per t' at least: too large
            size = q.size * (b - a + 1) + self._windows_size(pos, max(a, 1), b, p)
            self._note(size, node)
            return _Opaque(size, b + max(q.reach, p.reach - 1 if p else 0))
        arms: list[tuple[_Result, int, int]] = []
        for t in range(a, b + 1):
            arm: list[tuple[_Result, int, int]] = [(q, t, 1)]
            if t >= 1:
                assert p is not None
                arm.append((self.window(pos, 0, t - 1, p, node), 0, 1))
            arms.append((self.junction(pos, arm), 0, 1))
        self._note(sum(x.size for x, _, _ in arms), node)
        return self.junction(not pos, arms)


    def _windows_size(self, conj: bool, first: int, last: int, p: _Result | None) -> int:
        """Σ_{t'=first..last} size of the window over [0, t'−1] of p, without building them."""
        if p is None or first > last:
            return 0
        tops = _tops(p, conj)
        merged = sum(1 for x, _, _ in tops if _mergeable(x, conj))
        rest = sum(x.size * n for x, _, n in tops if not _mergeable(x, conj))
        count = last - first + 1
        return merged * count + rest * (first + last) * count // 2


def _tops(body: _Result, conj: bool) -> list[tuple[_Result, int, int]]:
    """The top-level parts of ``body`` under ⋀ (conj) / ⋁, through same-op junctions that merge."""
    out: list[tuple[_Result, int, int]] = []
    stack: list[tuple[_Result, int, int]] = [(body, 0, 1)]
    while stack:
        x, off, n = stack.pop()
        if isinstance(x, _Junction) and x.conj == conj and x.mergeable:
            subs = [(y, off + i + o, m) for i in range(n) for y, o, m in x.parts]
            stack.extend(reversed(subs))
        else:
            out.append((x, off, n))
    return out


def _temporal_ids(formula: Node) -> set[int]:
    """ids of the nodes with a temporal operator inside (one iterative pass over the DAG)."""
    from stlc.check.walk import children

    found: set[int] = set()
    done: set[int] = set()
    stack: list[tuple[Node, bool]] = [(formula, False)]
    while stack:
        node, ready = stack.pop()
        if id(node) in done:
            continue
        kids = children(node)
        if not ready:
            stack.append((node, True))
            stack.extend((k, False) for k in kids if id(k) not in done)
            continue
        done.add(id(node))
        if isinstance(node, (Always, Eventually, Until)) or any(id(k) in found for k in kids):
            found.add(id(node))
    return found


# --------------------------------------------------------------------------- back to the AST


def _materialize(x: _Result, off: int = 0) -> Node:
    """The formula of ``x`` shifted by ``off``: balanced and/or trees, leaves left to right."""
    if isinstance(x, _Leaf):
        cls = Always if x.conj else Eventually
        return cls(step_interval(x.lo + off, x.hi + off), x.body)
    assert isinstance(x, _Junction), "an unrolling beyond the limit is never built"
    items: list[tuple[_Result, int]] = []
    stack: list[tuple[_Result, int]] = [(x, off)]
    while stack:
        y, o = stack.pop()
        if isinstance(y, _Junction) and y.conj == x.conj:
            stack.extend(reversed([(z, o + s + i) for z, s, n in y.parts for i in range(n)]))
        else:
            items.append((y, o))
    return _balanced([_materialize(y, o) for y, o in items], And if x.conj else Or)


def _balanced(nodes: list[Node], cls: type) -> Node:
    while len(nodes) > 1:
        pairs = [cls(nodes[i], nodes[i + 1]) for i in range(0, len(nodes) - 1, 2)]
        nodes = pairs + ([nodes[-1]] if len(nodes) % 2 else [])
    return nodes[0]


# --------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class Candidate:
    """One way to unroll: Φ' = kind[0,Te] (inner), its size and horizon."""

    kind: Literal["G", "F"]
    outer_end: int
    inner: _Result
    how: str                 # "outer kept" / "whole spec on one window"

    @property
    def M(self) -> int:
        return self.inner.size

    @property
    def tau(self) -> int:
        return self.inner.reach + 1


@dataclass(frozen=True)
class Unrolled:
    """The τd-MDP view of a spec outside the fragment as written, or why there is none."""

    fragment: Fragment | None
    candidates: tuple[Candidate, ...]
    limit: int
    multiplier: tuple[int, Node | None]


def unroll(formula: Node, horizon: int, limit: int = MAX_UNROLLED_M) -> Unrolled:
    """Φ' ≡ ``formula`` in the fragment with at most ``limit`` sub-formulae (module docstring).

    ``fragment`` is None when every candidate is larger; ``candidates`` carry the numbers.
    Raises RecursionError only for formulas nested thousands of levels around temporal operators.
    """
    u = _Unroller(formula, limit)
    kept = _keep_outer(u, formula)
    multiplier = u.multiplier                     # the hint names the widest expansion of the best
    whole = _one_window(u, formula)
    multiplier = multiplier if kept is not None else u.multiplier
    candidates = tuple(c for c in (kept, whole) if c is not None)
    for c in candidates:
        if limit >= c.M:
            return Unrolled(_fragment(c, horizon), candidates, limit, multiplier)
    return Unrolled(None, candidates, limit, multiplier)


def _keep_outer(u: _Unroller, formula: Node) -> Candidate | None:
    """G/F[lo,hi] ψ → G/F[0,hi−lo] ψ@lo; also ``G[a,b] p and G[a,b] q`` → G[a,b] (p ∧ q)."""
    node, pos = formula, True
    while isinstance(node, Not):
        node, pos = node.operand, not pos
    parts: list[Node] = [node]
    if isinstance(node, (And, Or)):
        from stlc.check.rewrite import flatten

        parts = flatten(node, type(node)) or []
        conj = isinstance(node, And) == pos
        head = parts[0] if parts else None
        same = isinstance(head, (Always, Eventually)) and all(
            isinstance(p, (Always, Eventually)) and (isinstance(p, Always) == pos) == conj
            and interval_bounds(p.interval) == interval_bounds(head.interval) for p in parts)
        if not same:
            return None
    first = parts[0]
    if not isinstance(first, (Always, Eventually)):
        return None
    conj = isinstance(first, Always) == pos
    lo, hi = interval_bounds(first.interval)
    inner = u.junction(conj, [(u(p.operand, pos), 0, 1) for p in parts])  # type: ignore[union-attr]
    shifted = u.junction(conj, [(inner, lo, 1)]) if lo else inner
    return Candidate("G" if conj else "F", hi - lo, shifted, "outer kept")


def _one_window(u: _Unroller, formula: Node) -> Candidate:
    return Candidate("G", 0, u(formula), "whole spec on one window")


def _fragment(c: Candidate, horizon: int) -> Fragment:
    from stlc.check.fragment import fragment_of

    inner = _materialize(c.inner)
    pad = horizon - c.outer_end - c.inner.reach
    assert pad >= 0, "an unrolling never reaches beyond hrz"
    if pad:                                          # hrz over-counts an until: keep T = hrz(Φ)
        inner = And(inner, Always(step_interval(pad + c.inner.reach, pad + c.inner.reach),
                                  BoolConst(True)))
    outer = (Always if c.kind == "G" else Eventually)(step_interval(0, c.outer_end), inner)
    view = fragment_of(outer)
    assert isinstance(view, Fragment), "an unrolling is in the fragment"
    return view


def summary_line(checked: CheckedSpec) -> str:
    """What the τd-MDP trains on for a spec unrolled by the checker (``stlc check``/``train``/``sweep``)."""
    frag = checked.unrolled
    assert frag is not None, "the spec is not unrolled"
    return (f"outside the τd-MDP fragment as written; unrolled exactly into Φ' = "
            f"{frag.kind}[0,{frag.outer_end}] φ' with M = {frag.M}, τ = {frag.tau}, T = {checked.horizon}")


def refusal_text(result: Unrolled, show: Show) -> tuple[str, str]:
    """(message, hint) for a spec whose unrolling is beyond the limit."""
    numbers = "; ".join(f"{c.how}: Φ' = {c.kind}[0,{c.outer_end}] φ' with M = {c.M:,}, τ = {c.tau:,}"
                        for c in result.candidates)
    message = (f"unrolled exactly into the τd-MDP fragment the spec needs more than "
               f"{result.limit} sub-formulae ({numbers})")
    size, node = result.multiplier
    where = ""
    if node is not None:
        lo, hi = interval_bounds(node.interval)  # type: ignore[union-attr]
        copies = "one arm per step of its interval" if isinstance(node, Until) else "shifted copies of its operand"
        where = f"`{show(node)}` expands into {size:,} of them ({hi - lo + 1} {copies}); "
    from stlc.check.fragment import GENERAL

    hint = (f"{where}M grows with the product of nested intervals: shorten them until M ≤ "
            f"{result.limit}, or write the spec with fewer nested operators; {GENERAL}")
    return message, hint
