"""The ``unmet`` potential before the first window is complete: what that window will need.

The flags of the τd-MDP are of the sliding window x^τ, which before step τ − 1 is padded with
x_0.  Where the spec's outer interval is short (``Φ = F[0,0] φ``, a timed sequence whose one
window is the whole episode), nearly every step is in that padded phase, and there the flags
say nothing of the verdict: ``F[20,40] w1`` "holds" at step k only if w1 was seen 225 − k steps
before step 20, so until step 225 no sub-formula is ever met and the potential pulled toward all
ten waypoints at once, whatever the time (measured: the agent drove off at full input).

Here the potential reads, per sub-formula of a conjunction φ, the first window itself, whose
positions are the episode's time steps (latched as the episode runs):

- ``F[ts,te] ϕ``: met once ϕ held at some step in [ts, te]; pulled toward while it is *due* —
  unmet, still open (k ≤ te) and of the earliest deadline te among those, so a sequence pulls
  toward its next waypoint, a conjunction of equal deadlines toward all; −1 once closed, and
  while waiting behind an earlier one;
- ``G[ts,te] ϕ``: 0 before ts and once it held throughout; pulled (by ρ at x_k, as the flags'
  potential does) while it runs, a broken one too (−1 for good once broken, with the charge
  below: the rover solved 0 of 3 seeds at 40k).

Truth at x_k is read as ρ(x_k, ϕ) ≥ 0 (ties differ for strict predicates; shaping only).  After
step τ − 1, the flags are the windows' own and the potential is :mod:`stlc.env.shaping`'s.

A potential alone cannot carry such a task: its shaping telescopes, so once the critic has
learned V − Φ every action is worth the same until R_z is first seen, and R_z of a timed
ten-waypoint sequence is seen only when all eleven sub-formulae hold at the last step (never, in
80k steps; the actor then followed the critic's extrapolation off to the corner).  So the first
window also pays for progress, ``shaping_scale`` per F sub-formula as it is met: a reward
machine's credit for each step along the conjunction (Icarte et al. 2018, Camacho et al. 2019),
counted once per sub-formula and largest where all of φ holds.  Only the F are paid, and only
until a G breaks —
then φ cannot hold, as in a reward machine's sink state, and the rest of the episode pays
nothing.  Chosen on the rover (3 seeds × 40k) and the double integrator (1 seed), against
paying a G at the end of its interval (rover 0 of 3 seeds solved: staying clear of the
obstacles at the start was worth more than a first trip to the goal) and charging −1 for a
break (rover 0 of 3): this rule solves 2 of 3, as the flags' potential did, and sooner
(examples/benchmark/probes/first_window/).  The double integrator is not solved by any of them.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def decides_the_episode(tau: int, horizon: int) -> bool:
    """Whether the first window decides most of the episode: the outer interval's end Te = T − τ + 1
    is under τ − 1, so most steps are in that window, whose deadlines are absolute times."""
    return horizon - tau + 1 < tau - 1


def resolve_time_left(value: bool | str, tau: int, horizon: int) -> bool:
    """``time_left`` made definite: true or false as given, ``auto`` where the first window decides."""
    if isinstance(value, bool):
        return value
    if value == "auto":
        return decides_the_episode(tau, horizon)
    raise ValueError(f"time_left must be true, false or \"auto\", got {value!r}")


def applies(fragment_view: Any, inputs: Sequence[tuple[int, bool]], nodes: Sequence[tuple[str, list[int]]],
            horizon: int) -> bool:
    """Whether the first window decides most of the episode (:func:`decides_the_episode`) and φ is
    a plain conjunction of its sub-formulae (the one shape the rules above are sound for)."""
    plain = (all(j >= 0 and positive for j, positive in inputs)
             and sorted(j for j, _ in inputs) == list(range(len(fragment_view.kinds)))
             and all(kind == "and" for kind, _ in nodes))
    return plain and decides_the_episode(int(fragment_view.tau), int(horizon))


class FirstWindow:
    """Latches of the first window for N envs and the masks of the potential (module doc)."""

    def __init__(self, kinds: Sequence[str], bounds: Sequence[tuple[int, int]], operands: Sequence[Any],
                 tau: int) -> None:
        from stlc.compile.states import LinearStates

        self.is_f = np.array([k == "F" for k in kinds])
        self.ts = np.array([ts for ts, _ in bounds])
        self.te = np.array([te for _, te in bounds])
        self.last = int(tau) - 1                  # the step at which the first window is complete
        self.truth = LinearStates(list(operands))
        self.met = np.zeros((0, len(kinds)), dtype=bool)
        self.broken = self.met.copy()
        self.progress = np.zeros(0)               # the latest step's change of :meth:`count`, per env
        self._k = -1

    def active(self, k: int) -> bool:
        return k <= self.last

    def count(self, k: int) -> np.ndarray:
        """Per env: the F sub-formulae met (seen in their interval) by step k."""
        counted: np.ndarray = (self.met & self.is_f).sum(axis=1)
        return counted

    def masks(self, k: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(met, dead) per env and sub-formula at step k with newest states ``x`` (N, n)."""
        if k != self._k:
            if k == 0 or self.met.shape[0] != x.shape[0]:
                self.met = np.zeros((x.shape[0], len(self.is_f)), dtype=bool)
                self.broken = self.met.copy()
                before = np.zeros(x.shape[0], dtype=np.int64)
            else:
                before = self.count(k - 1)
            holds = self.truth(x) >= 0
            inside = (self.ts <= k) & (k <= self.te)
            self.met |= holds & (inside & self.is_f)
            self.broken |= ~holds & (inside & ~self.is_f)
            failed = self.broken.any(axis=1)           # a G broke: φ cannot hold, nothing more is paid
            self.progress = np.where(failed, 0.0, (self.count(k) - before).astype(np.float64))
            self._k = k
        pending = self.is_f & ~self.met & (k <= self.te)
        deadline = np.where(pending, self.te, np.iinfo(np.int64).max).min(axis=1, keepdims=True)
        due = pending & (self.te == deadline)
        is_g = ~self.is_f
        met = (self.is_f & self.met) | (is_g & ((k < self.ts) | ((k >= self.te) & ~self.broken)))
        dead = self.is_f & ~self.met & ~due
        return met, dead
