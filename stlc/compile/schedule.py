"""Demand-driven time ranges: which time steps each op of a plan must produce.

The roots ask for ranges (robustness at t = 0 asks for [0, 1)); every op passes
the range it needs down to its operands (``G[a,b]`` at [s, e) needs [s+a, e+b)),
taking the hull where an op is shared.  So ``G[0,900] F[0,99] p`` at t = 0 computes
``F`` on [0, 901) and ``p`` on [0, 1000), and the outer ``G`` becomes a plain
reduction.  A trace of N steps gives each intermediate N − hrz(sub) valid steps at
most; with ``symbolic`` ranges every end is an offset added to the root's length R,
known at run time (``robustness(all_times=True)``).
"""
from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from stlc.compile.plan import SIGNAL, TEMPORAL, Op, Plan


@dataclass(frozen=True)
class Schedule:
    """Which time steps each op computes: ``[start[i], end[i] (+ R if symbolic))``.

    ``R`` is the number of time steps the root produces, known only at run time
    when ``symbolic`` (robustness over every defined t); ``start``/``end`` are
    None for ops no root needs and for constants, which have no time extent.
    """

    start: tuple[int | None, ...]
    end: tuple[int | None, ...]
    symbolic: bool


def child_windows(op: Op, s: int, e: int) -> Iterator[tuple[int, int, int]]:
    """(argument, first step, last step + 1) that ``op`` reads to produce [s, e)."""
    if op.kind in TEMPORAL:
        yield op.args[0], s + op.lo, e + op.hi
    elif op.kind == "until":
        yield op.args[0], s, e + op.hi - 1
        yield op.args[1], s + op.lo, e + op.hi
    else:
        for a in op.args:
            yield a, s, e


def schedule(plan: Plan, ranges: Sequence[tuple[int, int]], symbolic: bool) -> Schedule:
    """Propagate the roots' time ranges down the plan (hull where ops are shared).

    With ``symbolic`` every end is an offset to add to R (roots pass ``(0, 0)``).
    """
    n = len(plan.ops)
    start: list[int | None] = [None] * n
    end: list[int | None] = [None] * n

    def need(i: int, s: int, e: int) -> None:
        if plan.ops[i].is_const:
            return
        old_s, old_e = start[i], end[i]
        start[i] = s if old_s is None else min(old_s, s)
        end[i] = e if old_e is None else max(old_e, e)

    for r, (s, e) in zip(plan.roots, ranges):
        need(r, s, e)
    for i in range(n - 1, -1, -1):
        lo, hi = start[i], end[i]
        if lo is None or hi is None:
            continue
        if plan.ops[i].kind == SIGNAL:
            start[i] = 0  # signals are views of the whole trace
            continue
        for a, cs, ce in child_windows(plan.ops[i], lo, hi):
            need(a, cs, ce)
    return Schedule(tuple(start), tuple(end), symbolic)
