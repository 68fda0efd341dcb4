"""The torch backend: a scheduled plan becomes one straight-line torch function.

Unlike the numpy programs there are no buffers: each line makes a new tensor
(autograd needs them), on the input's device and in its dtype, and ``del``
releases it after its last reader.  Generated signature: ``prog(S, R, T)`` with
``S`` the (batch, time) signal views, ``R`` the root's step count when the
schedule is symbolic, ``T`` the smooth-mode temperature (None: exact).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from stlc.compile.numpy_backend import ROB, SAT
from stlc.compile.plan import SIGNAL, TEMPORAL, Op, Plan, predicate_checks
from stlc.compile.schedule import Schedule, schedule
from stlc.compile.writer import Writer, number

_ARITH = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
_WINDOW = {(ROB, "always"): "min", (ROB, "eventually"): "max",
           (SAT, "always"): "all", (SAT, "eventually"): "any"}


def emit_torch_program(w: Writer, name: str, plan: Plan, ranges: Sequence[tuple[int, int]],
                       symbolic: bool, mode: str) -> None:
    """Write ``def name(S, R, T)`` returning the roots (tensors or numbers)."""
    sched = schedule(plan, ranges, symbolic)
    uses = plan.uses()
    sides = predicate_checks(plan)[0]
    w.writeline(f"def {name}(S, R, T):")
    with w.indent():
        for s in plan.signals():
            if any(op.kind == SIGNAL and op.index == s and sched.start[i] is not None
                   for i, op in enumerate(plan.ops)):
                w.writeline(f"s{s} = S[{s}]")
        for i, op in enumerate(plan.ops):
            if sched.start[i] is None or op.kind == SIGNAL or op.is_const:
                continue
            _emit_op(w, i, op, plan, sched, mode)
            if i in sides:   # the NaN rule for predicate sides (plan.predicate_checks)
                w.writeline(f"_kt.finite(v{i}, {sides[i]}, {sched.start[i]})")
            dead = []
            for a in sorted(set(op.args)):
                uses[a] -= op.args.count(a)
                if uses[a] == 0 and not plan.ops[a].is_const and plan.ops[a].kind != SIGNAL:
                    dead.append(f"v{a}")
            if dead:
                w.writeline(f"del {', '.join(dead)}")
        roots = ", ".join(_ref(plan, r, mode) for r in plan.roots)
        w.writeline(f"return ({roots},)")
    w.writeline()


def _ref(plan: Plan, a: int, mode: str) -> str:
    op = plan.ops[a]
    if op.is_const:
        if mode == SAT and op.truth is not None:
            return "True" if op.truth else "False"
        return number(op.value)
    return f"s{op.index}" if op.kind == SIGNAL else f"v{a}"


def _emit_op(w: Writer, i: int, op: Op, plan: Plan, sched: Schedule, mode: str) -> None:
    s, e = sched.start[i], sched.end[i]
    assert s is not None and e is not None
    w.writeline(f"n{i} = {'R + ' if sched.symbolic else ''}{e - s}")

    def arg(a: int, t0: int, extra: str = "") -> str:
        ref = _ref(plan, a, mode)
        if plan.ops[a].is_const:
            return ref
        o = t0 - sched.start[a]  # type: ignore[operator]
        return f"{ref}[:, {o}:{o} + n{i}{extra}]"

    k = op.kind
    if k in TEMPORAL:
        width = op.hi - op.lo + 1
        src = arg(op.args[0], s + op.lo, f" + {width - 1}" if width > 1 else "")
        rhs = f"_kt.sliding({_WINDOW[(mode, k)]!r}, {src}, {width}, T)"
    elif k == "until":
        p = arg(op.args[0], s, f" + {op.hi - 1}" if op.hi > 1 else "")
        q = arg(op.args[1], s + op.lo, f" + {op.hi - op.lo}" if op.hi > op.lo else "")
        rhs = f"_kt.until({p}, {q}, {op.lo}, {op.hi}, n{i}, {mode == SAT}, T)"
    else:
        args = [arg(a, s) for a in op.args]
        rhs = _pointwise(op, args, mode)
    w.writeline(f"v{i} = {rhs}")


def _pointwise(op: Op, args: list[str], mode: str) -> str:
    k = op.kind
    if k in _ARITH:
        return f"{args[0]} {_ARITH[k]} {args[1]}"
    if k == "neg":
        return f"-{args[0]}"
    if k == "abs":
        return f"_kt.vabs({args[0]})"
    if k == "pred":
        left, right = args
        if mode == SAT:
            return f"{left} {op.cmp} {right}"
        return f"{right} - {left}" if op.cmp in ("<=", "<") else f"{left} - {right}"
    if mode == SAT:
        return {"not": f"_kt.lnot({args[0]})", "and": f"_kt.land({', '.join(args)})",
                "or": f"_kt.lor({', '.join(args)})"}[k]
    return {"not": f"-{args[0]}", "and": f"_kt.vmin({', '.join(args)}, T)",
            "or": f"_kt.vmax({', '.join(args)}, T)"}[k]


def compile_source(source: str, names: Sequence[str]) -> dict[str, Any]:
    """``exec`` generated torch program source with the torch kernels."""
    import math

    import torch

    from stlc.compile import kernels_torch

    scope: dict[str, object] = {"_torch": torch, "_kt": kernels_torch, "_INF": math.inf,
                                "_NINF": -math.inf}
    exec(compile(source, "<stlc torch program>", "exec"), scope)  # our own text, never user text
    return {n: scope[n] for n in names}
