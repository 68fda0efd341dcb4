"""The numpy backend: a scheduled plan becomes one straight-line Python function.

Each op is one line, a ufunc call writing into a preallocated flat buffer
(``out=``, no temporaries), or a call of :mod:`stlc.compile.kernels_numpy`.  Buffers
are reused as soon as their last reader has run (register allocation over the
topological order), so the working set of a chunk stays in cache.  The same
source text runs in-process (``exec``) and in emitted modules, so both give
identical results by construction.

Generated signature: ``prog(S, F, Bo, rows, L, R) -> tuple of root buffers``,
with ``S`` the flat signal views of one chunk, ``F``/``Bo`` the float and bool
buffer pools, ``L`` the row stride (trace length) and ``R`` the number of steps
the root computes when the schedule is symbolic.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from stlc.compile.plan import ARITH, SIGNAL, TEMPORAL, Op, Plan, predicate_checks
from stlc.compile.schedule import Schedule, schedule
from stlc.compile.writer import Writer, number

ROB, SAT = "rob", "sat"

_UFUNC = {
    "add": "add", "sub": "subtract", "mul": "multiply", "div": "divide",
    "neg": "negative", "abs": "absolute",
}
_ROB = {"not": "negative", "and": "minimum", "or": "maximum", "always": "minimum",
        "eventually": "maximum"}
_SAT = {"not": "logical_not", "and": "logical_and", "or": "logical_or",
        "always": "logical_and", "eventually": "logical_or",
        "<=": "less_equal", "<": "less", ">=": "greater_equal", ">": "greater"}


@dataclass(frozen=True)
class ProgramShape:
    """What the driver needs besides the function: pool sizes and root layout.

    ``roots[j] = (offset, span, symbolic)``: root j's values start at column
    ``offset`` of its buffer and span ``span`` (+ R when symbolic) steps.
    """

    n_float: int
    n_bool: int
    roots: tuple[tuple[int, int, bool], ...]


class _Registers:
    """Free lists of flat buffers per class ('f' float, 'b' bool)."""

    def __init__(self) -> None:
        self.free: dict[str, list[int]] = {"f": [], "b": []}
        self.count = {"f": 0, "b": 0}

    def take(self, cls: str) -> str:
        k = self.free[cls].pop() if self.free[cls] else self._new(cls)
        return f"{cls}{k}"

    def _new(self, cls: str) -> int:
        self.count[cls] += 1
        return self.count[cls] - 1

    def give(self, name: str) -> None:
        self.free[name[0]].append(int(name[1:]))


def _cls(op: Op, mode: str) -> str:
    return "f" if mode == ROB or op.kind in ARITH else "b"


def emit_numpy_program(w: Writer, name: str, plan: Plan, ranges: Sequence[tuple[int, int]],
                       symbolic: bool, mode: str) -> ProgramShape:
    """Write ``def name(S, F, Bo, rows, L, R)`` computing the plan's roots over ``ranges``."""
    sched = schedule(plan, ranges, symbolic)
    uses = plan.uses()
    regs = _Registers()
    names: dict[int, str] = {}
    body = Writer()
    ops = _OpWriter(body, plan, sched, names, regs, mode)
    sides = predicate_checks(plan)[0]
    with body.indent():
        for i, op in enumerate(plan.ops):
            if sched.start[i] is None or op.is_const:
                continue
            if op.kind == SIGNAL:
                names[i] = f"s{op.index}"
                continue
            names[i] = regs.take(_cls(op, mode))
            ops.write(i, op)
            if i in sides:   # the NaN rule for predicate sides (plan.predicate_checks)
                body.writeline(f"_k.finite({names[i]}[:m{i}], L, m{i} - K, {sides[i]}, {sched.start[i]})")
            for a in set(op.args):
                uses[a] -= op.args.count(a)
                if uses[a] == 0 and a in names and not names[a].startswith("s"):
                    regs.give(names[a])
        roots = ", ".join(_root_value(plan, r, names, mode) for r in plan.roots)
        body.writeline(f"return ({roots},)")
    w.writeline(f"def {name}(S, F, Bo, rows, L, R):")
    with w.indent():
        w.writeline("K = (rows - 1) * L")
        for s in plan.signals():
            if any(names.get(i) == f"s{s}" for i in names):
                w.writeline(f"s{s} = S[{s}]")
        for cls, pool in (("f", "F"), ("b", "Bo")):
            for k in range(regs.count[cls]):
                w.writeline(f"{cls}{k} = {pool}[{k}]")
    w.extend(body)
    w.writeline()
    layout = tuple(
        (s - sched.start[r] if not plan.ops[r].is_const else 0, e - s, symbolic)  # type: ignore[operator]
        for r, (s, e) in zip(plan.roots, ranges)
    )
    return ProgramShape(regs.count["f"], regs.count["b"], layout)


def _root_value(plan: Plan, r: int, names: dict[int, str], mode: str) -> str:
    return _literal(plan.ops[r], mode) if plan.ops[r].is_const else names[r]


def _literal(op: Op, mode: str) -> str:
    if mode == SAT and op.truth is not None:
        return "True" if op.truth else "False"
    return number(op.value)


class _OpWriter:
    """Writes one op as two lines: its flat extent ``m{i}``, then one call."""

    def __init__(self, w: Writer, plan: Plan, sched: Schedule, names: dict[int, str],
                 regs: _Registers, mode: str) -> None:
        self.w, self.plan, self.sched, self.names, self.regs, self.mode = w, plan, sched, names, regs, mode

    def ref(self, a: int) -> str:
        op = self.plan.ops[a]
        return _literal(op, self.mode) if op.is_const else self.names[a]

    def offset(self, a: int, t0: int) -> str:
        """Where step ``t0`` sits in argument ``a``'s buffer."""
        return "0" if self.plan.ops[a].is_const else str(t0 - self.sched.start[a])  # type: ignore[operator]

    def arg(self, a: int, t0: int, i: int) -> str:
        if self.plan.ops[a].is_const:
            return self.ref(a)
        o = self.offset(a, t0)
        return f"{self.names[a]}[{o}:{o} + m{i}]" if o != "0" else f"{self.names[a]}[:m{i}]"

    def write(self, i: int, op: Op) -> None:
        s, e = self.sched.start[i], self.sched.end[i]
        assert s is not None and e is not None
        self.w.writeline(f"m{i} = K + {'R + ' if self.sched.symbolic else ''}{e - s}")
        if op.kind in TEMPORAL:
            self.window(i, op, s)
        elif op.kind == "until":
            self.until(i, op, s)
        else:
            self.w.writeline(self.pointwise(i, op, s))

    def pointwise(self, i: int, op: Op, s: int) -> str:
        out = f"out={self.names[i]}[:m{i}]"
        args = [self.arg(a, s, i) for a in op.args]
        if op.kind == "pred" and self.mode == SAT:
            return f"_np.{_SAT[op.cmp]}({args[0]}, {args[1]}, {out})"
        if op.kind == "pred":  # robustness: r - l for <= and <, l - r for >= and >
            first, second = (args[1], args[0]) if op.cmp in ("<=", "<") else (args[0], args[1])
            return f"_np.subtract({first}, {second}, {out})"
        ufunc = _UFUNC[op.kind] if op.kind in ARITH else (_ROB if self.mode == ROB else _SAT)[op.kind]
        return f"_np.{ufunc}({', '.join(args)}, {out})"

    def window(self, i: int, op: Op, s: int) -> None:
        out, (a,) = self.names[i], op.args
        ufunc = (_ROB if self.mode == ROB else _SAT)[op.kind]
        t1, t2 = self.regs.take(out[0]), self.regs.take(out[0])
        self.w.writeline(f"_k.sliding(_np.{ufunc}, {out}, {self.ref(a)}, {self.offset(a, s + op.lo)}, "
                         f"m{i}, {op.hi - op.lo + 1}, {t1}, {t2}, L)")
        self.regs.give(t1)
        self.regs.give(t2)

    def until(self, i: int, op: Op, s: int) -> None:
        out, (p, q) = self.names[i], op.args
        lo, hi = ("minimum", "maximum") if self.mode == ROB else ("logical_and", "logical_or")
        scratch = [self.regs.take(out[0]) for _ in range(5)]
        self.w.writeline(f"_k.until(_np.{lo}, _np.{hi}, {out}, {self.ref(p)}, {self.offset(p, s)}, "
                         f"{self.ref(q)}, {self.offset(q, s + op.lo)}, m{i}, {op.lo}, {op.hi}, "
                         f"({', '.join(scratch)}), L)")
        for t in scratch:
            self.regs.give(t)


def compile_source(source: str, names: Sequence[str]) -> dict[str, Any]:
    """``exec`` generated program source with the numpy kernels; return the functions."""
    import math

    import numpy as np

    from stlc.compile import kernels_numpy

    scope: dict[str, object] = {"_np": np, "_k": kernels_numpy, "_INF": math.inf, "_NINF": -math.inf}
    exec(compile(source, "<stlc numpy program>", "exec"), scope)  # our own text, never user text
    return {n: scope[n] for n in names}


