"""Deliberately wrong evaluators, to show that the reference checks can fail.

:class:`ReferenceEvaluator` offers the ``CompiledSpec`` interface on top of the
reference; each entry of :data:`MUTANTS` plants one classic bug in it (an off-by-one
window, an until that also demands p at t', ``<`` read as ``<=``, satisfaction or
reward derived from ρ ≥ 0, the F flag at the earliest instead of the latest hit).
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from stlc.syntax.ast import Always, And, Comparison, Eventually, Implies, Node, Not, Or, Until, interval_bounds

from . import semantics as ref
from .strategies import Case, interval

Rewrite = Callable[[Node], Node]


class ReferenceEvaluator:
    """The CompiledSpec interface on top of the reference, optionally with a planted bug.

    ``rewrite`` alters the formula before evaluation (the bug lives in the semantics);
    ``sat``, ``flags`` and ``indicator`` replace the Boolean pass, Definition 2 and
    the reward's 1(·).
    """

    def __init__(self, case: Case, rewrite: Rewrite = lambda n: n, sat=ref.sat,
                 flags=ref.flags, indicator=None) -> None:
        self.case, self.frag = case, case.fragment
        self.formula = rewrite(case.formula)
        self.inner = rewrite(self.frag.inner) if self.frag else None
        self._sat, self._flags = sat, flags
        self._indicator = indicator or (lambda inner, window: sat(inner, window, 0))

    def _times(self, trace: list, all_times: bool) -> range:
        return range(len(trace) - self.case.horizon) if all_times else range(1)

    def robustness(self, batch: np.ndarray, all_times: bool = False) -> np.ndarray:
        out = np.array([[ref.rho(self.formula, tr, t) for t in self._times(tr, all_times)]
                        for tr in batch.tolist()])
        return out if all_times else out[:, 0]

    def satisfied(self, batch: np.ndarray, all_times: bool = False) -> np.ndarray:
        out = np.array([[self._sat(self.formula, tr, t) for t in self._times(tr, all_times)]
                        for tr in batch.tolist()], dtype=bool)
        return out if all_times else out[:, 0]

    def flags(self, batch: np.ndarray, raw: bool = False) -> np.ndarray:
        subs = self.frag.subformulas
        out = np.array([self._flags(subs, w) for w in batch.tolist()], dtype=float)
        out = out.reshape(len(batch), len(subs))
        return out if raw else np.where(out == -math.inf, -0.5, out - 0.5)

    def reward(self, batch: np.ndarray, beta: float = 100.0) -> np.ndarray:
        ind = np.array([1.0 if self._indicator(self.inner, w) else 0.0 for w in batch.tolist()])
        return -np.exp(-beta * ind) if self.frag.kind == "G" else np.exp(beta * (ind - 1.0))


def transform(node: Node, fn: Rewrite) -> Node:
    """Rebuild ``node`` bottom-up, applying ``fn`` to every formula node."""
    if isinstance(node, Not):
        node = Not(transform(node.operand, fn))
    elif isinstance(node, (And, Or, Implies)):
        node = type(node)(transform(node.left, fn), transform(node.right, fn))
    elif isinstance(node, (Always, Eventually)):
        node = type(node)(node.interval, transform(node.operand, fn))
    elif isinstance(node, Until):
        node = Until(node.interval, transform(node.left, fn), transform(node.right, fn))
    return fn(node)


def shrink_windows(node: Node) -> Node:
    """[a, b] read as [a, b−1]: the classic off-by-one of a sliding window."""
    if isinstance(node, (Always, Eventually, Until)):
        a, b = interval_bounds(node.interval)
        if b > a:
            if isinstance(node, Until):
                return Until(interval(a, b - 1), node.left, node.right)
            return type(node)(interval(a, b - 1), node.operand)
    return node


def lax_until(node: Node) -> Node:
    """p also demanded at t' (the inclusive until convention, not DESIGN.md's)."""
    if isinstance(node, Until):
        return Until(node.interval, node.left, And(node.right, node.left))
    return node


def ignore_strictness(node: Node) -> Node:
    """``<`` read as ``<=`` (only the Boolean semantics can tell)."""
    if isinstance(node, Comparison) and node.op in ("<", ">"):
        return Comparison(node.op + "=", node.left, node.right)
    return node


def flags_f_earliest(subs, window) -> list[float]:
    """The F flag taken at the first, not the last, l where ϕ holds."""
    out = ref.flags(subs, window)
    for i, phi in enumerate(subs):
        if isinstance(phi, Eventually):
            ts, te = interval_bounds(phi.interval)
            hits = [(j - ts + 1) / (te - ts + 1) for j in range(ts, te + 1)
                    if ref.sat(phi.operand, window, j)]
            out[i] = min(hits, default=-math.inf)
    return out


def _everywhere(fn: Rewrite) -> Rewrite:
    return lambda node: transform(node, fn)


MUTANTS: dict[str, tuple[dict, bool]] = {      # name: (evaluator options, checked on windows)
    "window off by one": (dict(rewrite=_everywhere(shrink_windows)), False),
    "until inclusive of t'": (dict(rewrite=_everywhere(lax_until)), False),
    "strict read as non-strict": (dict(rewrite=_everywhere(ignore_strictness)), False),
    "satisfied as rho >= 0": (dict(sat=lambda f, tr, t: ref.rho(f, tr, t) >= 0), False),
    "F flag at the earliest l": (dict(flags=flags_f_earliest), True),
    "reward from rho >= 0": (dict(indicator=lambda inner, w: ref.rho(inner, w, 0) >= 0), True),
}
