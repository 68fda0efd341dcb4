"""``CompiledSpec``: a checked spec turned into generated numpy (and lazily torch) programs.

Compilation lowers the formula once (:mod:`stlc.compile.plan`) and generates up
to four straight-line programs, run through :class:`stlc.compile.runtime.Evaluator`:

* ``rob``/``sat``: robustness and Boolean satisfaction of Φ over [0, R);
* ``flags`` (fragment only): per sub-formula φ_i = G/F[ts,te] ϕ_i, the Boolean
  "no event" signal on the window steps [ts, te] — ϕ_i for G (an event is a
  failure), ¬ϕ_i for F (an event is a satisfaction);
* ``reward`` (fragment only): x^τ ⊨ φ at t = 0.

**ρ = 0.**  ``satisfied`` is its own Boolean pass with exact comparisons, never
``ρ >= 0``: a strict predicate ``x < 1`` at ``x == 1`` has ρ = 0 yet is false, and
``not (x <= 1)`` at ``x == 1`` likewise.  Outside that measure-zero set,
``satisfied == (ρ > 0)`` wherever ρ ≠ 0.

**dtypes.**  Robustness runs in the input's float dtype (float32 stays float32);
the Boolean passes (satisfied, flags, reward) always compute arithmetic in
float64, so their comparisons match the float64 definition exactly.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from stlc.check.spec import CheckedSpec
from stlc.compile import runtime
from stlc.compile.numpy_backend import ROB, SAT, ProgramShape, compile_source, emit_numpy_program
from stlc.compile.plan import Plan, horizon, lower, predicate_checks
from stlc.compile.writer import Writer
from stlc.errors import TraceError
from stlc.syntax.ast import Always, interval_bounds
from stlc.syntax.printer import to_text


@dataclass(frozen=True)
class Job:
    """One program to generate: its plan, the roots' time ranges and the semantics."""

    name: str
    plan: Plan
    ranges: tuple[tuple[int, int], ...]
    symbolic: bool
    mode: str


@dataclass(frozen=True)
class FragmentView:
    """What flags, reward and the tracker need of a fragment spec."""

    kind: str
    tau: int
    kinds: tuple[str, ...]                  # "G"/"F" per sub-formula
    bounds: tuple[tuple[int, int], ...]     # (ts, te) per sub-formula
    flags_plan: Plan

    @property
    def spans(self) -> tuple[int, ...]:
        return tuple(te - ts + 1 for ts, te in self.bounds)


def plan_jobs(checked: CheckedSpec) -> tuple[list[Job], FragmentView | None]:
    """The programs a spec needs (and its fragment view, if any)."""
    main = lower([checked.formula])
    jobs = [Job("rob", main, ((0, 0),), True, ROB), Job("sat", main, ((0, 0),), True, SAT)]
    frag = checked.tau_d           # the spec's own fragment, or its exact unrolling
    if frag is None:
        return jobs, None
    subs = frag.subformulas
    kinds = tuple("G" if isinstance(s, Always) else "F" for s in subs)
    bounds = tuple(interval_bounds(s.interval) for s in subs)
    for s in subs:
        if horizon(s.operand) != 0:
            raise ValueError("a fragment sub-formula must be G/F over a state formula")
    flags_plan = lower([s.operand for s in subs], negate=[k == "F" for k in kinds])
    jobs.append(Job("flags", flags_plan, tuple((ts, te + 1) for ts, te in bounds), False, SAT))
    jobs.append(Job("reward", lower([frag.inner]), ((0, 1),), False, SAT))
    view = FragmentView(frag.kind, horizon(frag.inner) + 1, kinds, bounds, flags_plan)
    return jobs, view


def emit_programs(jobs: list[Job], backend: str) -> tuple[str, dict[str, ProgramShape]]:
    """Generated source of every job for 'numpy' or 'torch', and the numpy shapes."""
    w = Writer()
    shapes: dict[str, ProgramShape] = {}
    for job in jobs:
        if backend == "numpy":
            shapes[job.name] = emit_numpy_program(w, f"_np_{job.name}", job.plan, job.ranges,
                                                  job.symbolic, job.mode)
        else:
            from stlc.compile.torch_backend import emit_torch_program

            emit_torch_program(w, f"_t_{job.name}", job.plan, job.ranges, job.symbolic, job.mode)
    return w.source(), shapes


class CompiledSpec:
    """Vectorised evaluators of one spec (see DESIGN.md, "Shared API").

    >>> from stlc.check.spec import CheckedSpec
    >>> from stlc.syntax.ast import Always, Comparison, Interval, Module, Number, SignalRef
    >>> phi = Always(Interval(Number(0), Number(2)), Comparison("<=", SignalRef("x", 0), Number(1.0)))
    >>> spec = CompiledSpec(CheckedSpec(Module(()), ("x",), {}, phi, 2, None))
    >>> float(spec.robustness([[0.0], [0.5], [0.25]]))
    0.5
    """

    def __init__(self, checked: CheckedSpec) -> None:
        own = horizon(checked.formula)
        if own != checked.horizon:
            raise ValueError(f"checker horizon {checked.horizon} differs from hrz = {own}")
        self.checked = checked
        self._tightened: dict[tuple[float, int], CompiledSpec] = {}
        self._bonus: dict[tuple[float, int], CompiledSpec] = {}
        self._normalized: dict[tuple[tuple[float, float], ...], CompiledSpec] = {}
        self.signals: tuple[str, ...] = tuple(checked.signals)
        self.horizon: int = int(checked.horizon)
        self.jobs, self.fragment = plan_jobs(checked)
        self.numpy_source, shapes = emit_programs(self.jobs, "numpy")
        self._torch_source: str | None = None
        fns = compile_source(self.numpy_source, [f"_np_{j.name}" for j in self.jobs])
        programs = {j.name: runtime.Program(fns[f"_np_{j.name}"], shapes[j.name].n_float,
                                            shapes[j.name].n_bool, shapes[j.name].roots,
                                            checks=predicate_checks(j.plan)[1])
                    for j in self.jobs}
        self.shapes = shapes
        frag = self.fragment
        self.kind: str | None = frag.kind if frag else None
        self.tau: int | None = frag.tau if frag else None
        self.subformulas: tuple[str, ...] | None = (
            tuple(to_text(s) for s in checked.tau_d.subformulas) if checked.tau_d else None)
        self._eval = runtime.Evaluator(
            self.signals, self.horizon, programs, TraceError, self.kind, self.tau,
            frag.kinds if frag else (), frag.spans if frag else (), self._load_torch)

    @property
    def torch_source(self) -> str:
        """The generated torch programs (source text; no torch import needed)."""
        if self._torch_source is None:
            self._torch_source = emit_programs(self.jobs, "torch")[0]
        return self._torch_source

    def _load_torch(self) -> tuple[Any, dict[str, Any]]:
        from stlc.compile import kernels_torch
        from stlc.compile.torch_backend import compile_source as compile_torch

        fns = compile_torch(self.torch_source, [f"_t_{j.name}" for j in self.jobs])
        return kernels_torch, {j.name: fns[f"_t_{j.name}"] for j in self.jobs}

    @property
    def M(self) -> int | None:
        """Number of sub-formulas φ_1..φ_M (fragment specs)."""
        return len(self.subformulas) if self.subformulas is not None else None

    def robustness(self, traces: Any, all_times: bool = False, temperature: float | None = None) -> Any:
        """ρ(x_{0:}, Φ) per trace ((batch,) or a scalar), or with ``all_times`` the signal
        ρ(x_{t:}, Φ) for t ∈ [0, N−1−horizon].  ``temperature`` T > 0 (torch only) replaces every
        min/max by T·log-sum-exp, differentiable everywhere: an approximation, not a bound — each
        min over n values moves by up to T·log n (down for min, up for max), so over a long
        window the sign of ρ can differ from the exact one; T → 0 gives the exact value back."""
        return self._eval.robustness(traces, all_times, temperature)

    def satisfied(self, traces: Any, all_times: bool = False) -> Any:
        """x ⊨ Φ by the Boolean semantics; strict predicates fail at ρ = 0 (module doc)."""
        return self._eval.satisfied(traces, all_times)

    def flags(self, windows: Any, raw: bool = False) -> Any:
        """f̂ of Definition 2 / Eq. (transformed) on (batch, τ, signal) windows -> (batch, M)."""
        self.checked.require_fragment()
        return self._eval.flags(windows, raw)

    def reward(self, windows: Any, beta: float = 100.0) -> Any:
        """R_z per window: G-type ``-exp(-beta·1(x^τ ⊨ φ))``, F-type ``exp(beta·(1(·) - 1))``."""
        self.checked.require_fragment()
        return self._eval.reward(windows, beta)

    def tightened(self, margin: float = 0.0, time_margin: int = 0, mode: str = "replace") -> CompiledSpec:
        """This spec with every predicate asked to hold with room ``margin`` (ρ' = ρ − margin) and,
        for a fragment spec, every sub-formula with ``time_margin`` steps of slack
        (:mod:`stlc.check.tighten`); compiled once per pair, and (0, 0) gives this spec back.
        ``mode = "bonus"``: the fragment spec outer(φ ∧ φ') instead, whose flags are those of the spec
        and of its tightening (``spec_margin_mode``).  A negative ``margin`` loosens the spec
        (ρ' = ρ + |margin|); the τd-MDP's ``spec_margin`` refuses one."""
        from stlc.check.tighten import check_margin, check_steps, tighten, tighten_time, with_room_bonus

        if mode not in ("replace", "bonus"):
            raise ValueError(f"the margin mode must be 'replace' or 'bonus', got {mode!r}")
        key = (check_margin(margin), check_steps(time_margin))
        if key == (0, 0):
            return self
        if key not in self._tightened:
            # in time first: an interval too short for the slack is then named as written
            self._tightened[key] = CompiledSpec(tighten(tighten_time(self.checked, key[1]), key[0]))
        if mode == "replace":
            return self._tightened[key]
        if key not in self._bonus:
            self._bonus[key] = CompiledSpec(with_room_bonus(self.checked, self._tightened[key].checked))
        return self._bonus[key]

    def normalized(self, signal_ranges: Any) -> CompiledSpec:
        """This spec with each predicate divided by the span of its robustness over the box of
        ``signal_ranges`` ((lo, hi) per signal; :mod:`stlc.check.normalize`): the same verdicts and
        flags, robustness in units of each predicate's span.  None gives this spec back."""
        if signal_ranges is None:
            return self
        key = tuple((float(lo), float(hi)) for lo, hi in signal_ranges)
        if len(key) != len(self.signals):
            raise ValueError(f"spec_units needs one (low, high) range per signal ({len(self.signals)}: "
                             f"{', '.join(self.signals)}), got {len(key)}")
        if key not in self._normalized:
            from stlc.check.normalize import normalize

            self._normalized[key] = CompiledSpec(normalize(self.checked, lambda p: self.predicate_span(p, key)))
        return self._normalized[key]

    def predicate_span(self, predicate: Any, signal_ranges: Any) -> float:
        """max − min of one of this spec's predicates' robustness over the box of ``signal_ranges``
        ((lo, hi) per signal; :mod:`stlc.compile.predicate_range`); nan where it reads no signal."""
        from stlc.compile.predicate_range import predicate_range
        from stlc.syntax.ast import SignalRef
        from stlc.syntax.walk import iter_nodes

        low = np.array([float(r[0]) for r in signal_ranges])
        high = np.array([float(r[1]) for r in signal_ranges])
        used = sorted({n.index for n in iter_nodes(predicate) if isinstance(n, SignalRef)})
        c = self.checked
        alone = CompiledSpec(CheckedSpec(c.module, c.signals, c.constants, predicate, 0, None))
        return predicate_range(alone, used, low, high)

    def flag_tracker(self, batch_size: int, dtype: Any = np.float64) -> Any:
        """An online :class:`~stlc.compile.tracker.FlagTracker` for ``batch_size`` streams."""
        from stlc.compile.tracker import FlagTracker

        return FlagTracker(self, batch_size, dtype=dtype)

    def __reduce__(self) -> tuple[Any, tuple[CheckedSpec]]:
        """Pickled as its checked spec, compiled again on load: the generated programs, and torch's
        kernels once a tensor was seen, are code, not data (Ray and multiprocessing pickle specs)."""
        return (CompiledSpec, (self.checked,))

    def __copy__(self) -> CompiledSpec:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> CompiledSpec:
        """Itself, as for ``re.Pattern``: an immutable value whose caches only memoise (gymnasium
        deep-copies a wrapper's arguments)."""
        return self

    def __repr__(self) -> str:
        extra = f", kind={self.kind!r}, tau={self.tau}, M={self.M}" if self.kind else ""
        return f"CompiledSpec(signals={self.signals}, horizon={self.horizon}{extra})"
