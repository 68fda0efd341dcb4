"""Network delays of the τd-MDP: their validation, their draws, and the actuator's delay line.

Time is *sample time* k, as in the paper's Definition 1: decision a_k is computed from x_k and
reaches the actuator at plant step k + d_sc + d_ca (Eq. (delayed_input)).  Only the total delay of
each decision moves the plant; the split into d_sc and d_ca matters for the bounds and for info.

Delays are drawn per episode (the paper: uncertain constants) or, with a :class:`DelayModel`,
per decision.  Per-decision delays can reorder packets; the actuator follows the *latest-packet*
rule: at step t it applies the newest decision that has arrived by t, ``u_t = a_j`` with
``j = max{k <= t : k + D_k <= t}``, and the idle action while none has.  A packet older than the
one being applied is discarded on arrival, so the input is held until a newer decision lands.
Sensor packets never reorder in sample time: the controller handles x_k at its k-th decision.

Definition 1 writes the applied input as a^d'[d − 1 − d_sc − d_ca]; when d_sc + d_ca = d that index
is −1, i.e. a^d[0] *before* the shift (the oldest action the agent observes), so the line keeps
d + 1 actions in flight, not d.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, Union

import numpy as np

DelayArg = Union[int, "tuple[int, int]"]
DELAY_CHUNK = 256
_SEED_KEY = 0x5D1A  # separates the delay stream from the plant's stream of the same seed


def _as_int(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an int, got {value!r}")
    return int(value)


def _as_range(name: str, value: object) -> tuple[int, int]:
    if isinstance(value, (tuple, list)) and len(value) == 2:
        lo, hi = _as_int(f"{name}[0]", value[0]), _as_int(f"{name}[1]", value[1])
    elif isinstance(value, (tuple, list)):
        raise ValueError(f"{name} must be an int or a (lo, hi) pair, got {value!r}")
    else:
        lo = hi = _as_int(name, value)
    if lo < 0:
        raise ValueError(f"{name} must be >= 0, got {lo}")
    if lo > hi:
        raise ValueError(f"{name} range is reversed: ({lo}, {hi}); write it as ({hi}, {lo})")
    return lo, hi


@dataclass(frozen=True)
class DelayBounds:
    """Validated true-delay ranges (inclusive) and the agent's known bounds; d = d_sc_max + d_ca_max."""

    d_sc: tuple[int, int]
    d_ca: tuple[int, int]
    d_sc_max: int
    d_ca_max: int

    @property
    def d(self) -> int:
        return self.d_sc_max + self.d_ca_max

    def check(self, d_sc: np.ndarray, d_ca: np.ndarray, what: str) -> None:
        """Refuse drawn delays outside [0, max] (a custom model is trusted only this far)."""
        for name, arr, bound in (("d_sc", d_sc, self.d_sc_max), ("d_ca", d_ca, self.d_ca_max)):
            if arr.size and (arr.min() < 0 or arr.max() > bound):
                bad = int(arr.max()) if arr.max() > bound else int(arr.min())
                raise ValueError(f"{what} gave {name} = {bad}, outside [0, {name}_max = {bound}]")


def validate_delays(d_sc: object, d_ca: object, d_sc_max: object, d_ca_max: object) -> DelayBounds:
    """Check the four delay arguments; messages name the argument and the offending value.

    >>> validate_delays(2, (0, 3), 2, 3).d
    5
    """
    sc_max, ca_max = _as_int("d_sc_max", d_sc_max), _as_int("d_ca_max", d_ca_max)
    for name, bound in (("d_sc_max", sc_max), ("d_ca_max", ca_max)):
        if bound < 0:
            raise ValueError(f"{name} must be >= 0, got {bound}")
    ranges = []
    for name, value, bound in (("d_sc", d_sc, sc_max), ("d_ca", d_ca, ca_max)):
        lo, hi = _as_range(name, value)
        if hi > bound:
            shown = hi if lo == hi else (lo, hi)
            raise ValueError(f"{name} = {shown} exceeds {name}_max = {bound}")
        ranges.append((lo, hi))
    return DelayBounds(ranges[0], ranges[1], sc_max, ca_max)


class DelayModel(Protocol):
    """Per-decision delays: ``sample(rng, steps)`` returns an int array ``(steps, 2)`` of (d_sc, d_ca)."""

    def sample(self, rng: np.random.Generator, steps: int) -> np.ndarray: ...


@dataclass(frozen=True)
class UniformStepDelays:
    """d_sc and d_ca drawn independently and uniformly from inclusive ranges at every decision."""

    d_sc: tuple[int, int]
    d_ca: tuple[int, int]

    def sample(self, rng: np.random.Generator, steps: int) -> np.ndarray:
        out = np.empty((steps, 2), dtype=np.int64)
        out[:, 0] = rng.integers(self.d_sc[0], self.d_sc[1] + 1, size=steps)
        out[:, 1] = rng.integers(self.d_ca[0], self.d_ca[1] + 1, size=steps)
        return out


def delay_generator(seed: int | None) -> np.random.Generator:
    """The delay stream for an env seed: reproducible, and independent of the plant's own stream."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(_SEED_KEY,))))


class DelaySchedule:
    """The true delays of N envs, each from its own generator (so env i equals a single env seeded alike).

    Per-episode delays are drawn at :meth:`reset`; a :class:`DelayModel` is sampled in chunks of
    ``DELAY_CHUNK`` decisions, so the per-env loop runs once per chunk, not per step.
    """

    def __init__(self, bounds: DelayBounds, model: DelayModel | None, n_envs: int) -> None:
        self.bounds, self.model, self.n = bounds, model, n_envs
        self._rngs: list[np.random.Generator] | None = None
        self.d_sc = np.zeros(n_envs, dtype=np.int64)
        self.d_ca = np.zeros(n_envs, dtype=np.int64)
        self.total = np.zeros(n_envs, dtype=np.int64)
        self._chunk = np.zeros((n_envs, DELAY_CHUNK, 2), dtype=np.int64)
        self._k = 0

    def seed(self, seeds: Sequence[int | None]) -> None:
        """Re-seed the envs given a seed; an env with ``None`` keeps its stream (fresh if it has none)."""
        old = self._rngs
        self._rngs = [delay_generator(s) if s is not None or old is None else old[i]
                      for i, s in enumerate(seeds)]

    def reset(self) -> None:
        if self._rngs is None:
            self.seed([None] * self.n)
        assert self._rngs is not None
        if self.model is None:
            (sc_lo, sc_hi), (ca_lo, ca_hi) = self.bounds.d_sc, self.bounds.d_ca
            for i, rng in enumerate(self._rngs):
                self.d_sc[i] = rng.integers(sc_lo, sc_hi + 1)
                self.d_ca[i] = rng.integers(ca_lo, ca_hi + 1)
            np.add(self.d_sc, self.d_ca, out=self.total)
        else:
            self._refill()

    def _refill(self) -> None:
        assert self._rngs is not None and self.model is not None
        for i, rng in enumerate(self._rngs):
            self._chunk[i] = np.asarray(self.model.sample(rng, DELAY_CHUNK), dtype=np.int64)
        self.bounds.check(self._chunk[..., 0], self._chunk[..., 1], "delay_model")
        self._k = 0

    def advance(self) -> np.ndarray:
        """Total delays (N,) of the decision about to be sent (constant per episode without a model)."""
        if self.model is not None:
            if self._k == DELAY_CHUNK:
                self._refill()
            self.d_sc, self.d_ca = self._chunk[:, self._k, 0], self._chunk[:, self._k, 1]
            np.add(self.d_sc, self.d_ca, out=self.total)
            self._k += 1
        return self.total


class DelayLine:
    """Decisions in flight to the actuator, for N envs; ``send(k, a, delay)`` posts a_k and returns u_k.

    Constant delays (the paper's case, ``reset(constant=D)``) write a_k into the slot of its arrival
    step (k + D) mod (d + 1) and read slot k mod (d + 1): u_k = a_{k−D}, idle for k < D, in two array
    operations.  Per-decision delays keep a ring of the last d + 1 actions with their arrival
    times and apply the latest-packet rule; a decision older than k − d has always arrived and is
    dominated by a_{k−d}, so d + 1 slots suffice.  Both agree when the delays are constant.
    ``applied`` holds, after each ``send``, the step j of the decision whose action u_k is (u_k = a_j),
    −1 where u_k is the idle input (what a critic on the applied action needs to know).
    """

    def __init__(self, n_envs: int, n_u: int, d: int, idle: np.ndarray) -> None:
        self.slots = d + 1
        self.idle = np.asarray(idle, dtype=np.float64)
        self._acts = np.zeros((n_envs, self.slots, n_u))
        self._arrival = np.zeros((n_envs, self.slots), dtype=np.int64)
        # _age[s, j]: how many steps ago slot j was written when slot s holds the newest decision
        idx = np.arange(self.slots)
        self._age = (idx[:, None] - idx[None, :]) % self.slots
        self._rows = np.arange(n_envs)
        self._arrived = np.zeros((n_envs, self.slots), dtype=bool)
        self._key = np.zeros((n_envs, self.slots), dtype=np.int64)
        self._constant: np.ndarray | None = None
        self._same: int | None = None
        self.u = np.zeros((n_envs, n_u))
        self._k = -1                                     # the step of the latest send (−1: none yet)
        self._age_sent = np.zeros(n_envs, dtype=np.int64)   # per-step delays: age of the applied decision

    def reset(self, constant: np.ndarray | None = None) -> None:
        """Empty the line; ``constant`` (N,) fixes each env's total delay for the episode."""
        self.u[:] = self.idle
        self._k = -1
        if constant is None:
            self._constant = self._same = None
            self._arrival.fill(np.iinfo(np.int64).max)   # empty slots never arrive
            return
        self._constant = np.asarray(constant, dtype=np.int64).copy()
        self._same = int(self._constant[0]) if np.all(self._constant == self._constant[0]) else None
        self._acts[:] = self.idle                         # what an empty arrival slot delivers

    def send(self, k: int, a: np.ndarray, delay: np.ndarray | None = None) -> np.ndarray:
        if self._constant is not None:
            if self._same is not None:
                self._acts[:, (k + self._same) % self.slots] = a
            else:
                self._acts[self._rows, (k + self._constant) % self.slots] = a
            np.copyto(self.u, self._acts[:, k % self.slots])
            self._k = k
            return self.u
        assert delay is not None
        s = k % self.slots
        self._acts[:, s] = a
        np.add(delay, k, out=self._arrival[:, s])
        np.less_equal(self._arrival, k, out=self._arrived)
        self._key[:] = self.slots                                  # "not arrived" sorts last
        np.copyto(self._key, self._age[s], where=self._arrived)
        newest = self._key.argmin(axis=1)
        got = self._arrived[self._rows, newest]
        self.u[:] = self._acts[self._rows, newest]
        self.u[~got] = self.idle                                   # nothing arrived yet: idle input
        self._age_sent = self._key[self._rows, newest]             # slots (never arrived) where idle
        self._k = k
        return self.u

    @property
    def applied(self) -> np.ndarray:
        """(N,) the step j of the decision applied at the latest ``send`` (u_k = a_j), −1 for the idle
        input; derived on demand, so the per-step ``send`` pays nothing for it."""
        if self._k < 0:
            return np.full(len(self._rows), -1, dtype=np.int64)
        age = self._constant if self._constant is not None else self._age_sent
        j = self._k - age
        return np.where((j >= 0) & (age < self.slots), j, -1)
