"""Why evaluation episodes fail: the first window that breaks the spec, and by how much.

An episode of a G-type fragment spec Φ = G[0,Te] φ fails at the first t whose window x_{t:t+τ}
breaks φ; there every sub-formula φ_i that does not hold is to blame, and −ρ(x_{t:}, φ_i) is how
far it missed, in the spec's own units.  Misses of a few millimetres are near misses (room in
space, ``spec_margin``, would have saved them); a miss the size of the task (a region never
approached in that window) is lateness (``spec_time_margin``).  An F-type spec F[0,Te] φ fails
when no window holds φ: the window nearest to holding it (largest ρ(φ)) is the one reported.

    >>> import numpy as np, stlc
    >>> spec = stlc.loads("signal x\\nspec G[0,4] (F[0,1] x >= 1)")
    >>> path = np.array([[1.0], [0.0], [0.75], [0.5], [1.0], [1.0]])
    >>> report = explain_failures(spec, [path], [False])
    >>> [(m.t, m.subformula, round(m.by, 3)) for m in report.misses]
    [(1, 0, 0.25)]
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from stlc.syntax.ast import Eventually


@dataclass(frozen=True)
class Miss:
    """Episode ``episode``'s first failing window starts at ``t``; sub-formula ``subformula``
    (0-based φ_i) does not hold there, and ``by`` = −ρ(x_{t:}, φ_i) ≥ 0 is how far it missed.
    For φ_i = F[ts,te] ϕ, ``late`` is how many steps after t + te ϕ next held (None: not again in
    the path, or φ_i is a G)."""

    episode: int
    t: int
    subformula: int
    by: float
    late: int | None = None


@dataclass(frozen=True)
class FailureReport:
    """The misses of every failing episode that ran to the horizon (``failed`` of them), and the
    number of episodes whose plant ended early (nothing to judge them by)."""

    subformulas: tuple[str, ...]
    failed: int
    misses: tuple[Miss, ...]
    ended_early: int = 0

    def lines(self) -> list[str]:
        """One line per sub-formula to blame: in how many failing episodes, and by how much."""
        out = [f"{self.ended_early} episode(s) ended before the spec's horizon (the plant ended "
               "them): counted as failures, the spec cannot be judged on a path cut short — a plant "
               "that stops at its goal can never satisfy a spec that runs past it"
               ] if self.ended_early else []
        if not self.failed:
            return out
        out.append(f"why {self.failed} episode(s) failed (the first window that breaks the spec):")
        for i, text in enumerate(self.subformulas):
            by = np.array([m.by for m in self.misses if m.subformula == i])
            if len(by):
                late = np.array([m.late for m in self.misses if m.subformula == i and m.late is not None])
                when = (f"; held again {late.min()} – {late.max()} steps late (median {np.median(late):g})"
                        if len(late) else "")
                out.append(f"  φ_{i + 1} = {text}: {len(by)} of {self.failed}, missed by "
                           f"{by.min():.3g} – {by.max():.3g} (median {np.median(by):.3g}){when}")
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"failed": self.failed, "ended_early": self.ended_early,
                "subformulas": list(self.subformulas), "misses": [asdict(m) for m in self.misses]}


def explain_failures(spec: Any, paths: Sequence[np.ndarray], success: Sequence[bool]) -> FailureReport:
    """The :class:`FailureReport` of the failing ones among ``paths`` (x_{0:T}, (T+1, n_x) each)."""
    from stlc.compile.parts import compiled_part
    from stlc.syntax.printer import to_text

    frag = spec.checked.require_fragment()
    inner = compiled_part(spec, frag.inner)
    parts = [compiled_part(spec, sub) for sub in frag.subformulas]
    bodies = [compiled_part(spec, sub.operand) if isinstance(sub, Eventually) else None
              for sub in frag.subformulas]
    misses: list[Miss] = []
    failed = early = 0
    for j, (path, ok) in enumerate(zip(paths, success)):
        if ok:
            continue
        if len(path) < spec.horizon + 1:               # the plant ended early: nothing to judge
            early += 1
            continue
        failed += 1
        starts = slice(0, frag.outer_end + 1)
        if frag.kind == "G":
            holds = np.asarray(inner.satisfied(path, all_times=True))[starts]
            t = int(np.argmin(holds))                 # the first window that breaks φ
        else:
            t = int(np.argmax(np.asarray(inner.robustness(path, all_times=True))[starts]))
        for i, (part, body) in enumerate(zip(parts, bodies)):
            window = path[t:t + part.horizon + 1]
            if not bool(part.satisfied(window)):
                late = None if body is None else _late(body, path, t + part.horizon)
                misses.append(Miss(j, t, i, max(-float(part.robustness(window)), 0.0), late))
    return FailureReport(tuple(to_text(s) for s in frag.subformulas), failed, tuple(misses), early)


def _late(body: Any, path: np.ndarray, end: int) -> int | None:
    """Steps after ``end`` until the state formula ``body`` next holds on ``path`` (None: never)."""
    if end + 1 >= len(path):
        return None
    after = np.flatnonzero(np.asarray(body.satisfied(path[end + 1:], all_times=True)))
    return int(after[0]) + 1 if after.size else None
