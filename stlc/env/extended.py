"""The extended state z = [x^τ, a^d] of Definition 1, kept in ring buffers for N envs at once.

Each ring stores every entry twice (at p and p + length), so the window, oldest first, is always
the contiguous slice ``[p + 1, p + 1 + length)``: one write per step and one copy into the
observation, never a shift of the whole window (no ``np.roll``).  Observed states are normalised
here (``obs_scale``); the spec always sees the raw plant state.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Union

import numpy as np

ObsScale = Union[None, "tuple[Sequence[float] | float, Sequence[float] | float]"]


def parse_obs_scale(obs_scale: ObsScale, n_x: int) -> tuple[np.ndarray, np.ndarray]:
    """``(shift, scale)`` meaning (x − shift)/scale, each a scalar or one value per signal.

    Returns (shift, 1/scale).  The paper's robot uses ``obs_scale=([2.5, 2.5, 0.0], 1.0)``.
    """
    if obs_scale is None:
        return np.zeros(n_x), np.ones(n_x)
    if not isinstance(obs_scale, (tuple, list)) or len(obs_scale) != 2:
        raise ValueError(f"obs_scale must be a (shift, scale) pair, got {obs_scale!r}")
    parts = []
    for name, value in zip(("shift", "scale"), obs_scale):
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != n_x):
            raise ValueError(f"obs_scale {name} must be a scalar or have {n_x} entries (one per signal), "
                             f"got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"obs_scale {name} must be finite, got {arr.tolist()}")
        parts.append(np.broadcast_to(arr, (n_x,)).copy())
    shift, scale = parts
    if np.any(scale == 0):
        raise ValueError(f"obs_scale scale must be nonzero, got {scale.tolist()}")
    return shift, 1.0 / scale


class _Ring:
    """A doubled ring of ``length`` rows per env; :meth:`window` is a view, oldest row first."""

    def __init__(self, n_envs: int, length: int, width: int) -> None:
        self.length = length
        self.buf = np.zeros((n_envs, 2 * length, width))
        self.pos = length - 1  # newest entry

    def fill(self, row: np.ndarray) -> None:
        self.buf[:] = row[:, None, :]
        self.pos = self.length - 1

    def push(self, row: np.ndarray) -> None:
        if self.length == 1:                 # ẑ keeps only the newest state: one write
            self.buf[:, 1] = row
            return
        self.pos = (self.pos + 1) % self.length
        self.buf[:, self.pos] = row
        self.buf[:, self.pos + self.length] = row

    def window(self) -> np.ndarray:
        return self.buf[:, self.pos + 1:self.pos + 1 + self.length]


class ExtendedState:
    """z (or ẑ = [x^τ[τ−1], f̂, a^d] with ``preprocess``) of N envs; ``write(out)`` fills observations.

    Layout, as Table I: ``[x^τ[0] … x^τ[τ−1], a^d[0] … a^d[d−1]]`` (τ·n_x + d·n_u) or
    ``[x^τ[τ−1], f̂¹ … f̂ᴹ, a^d]`` (n_x + M + d·n_u); ``past_actions=False`` drops a^d.
    ``horizon`` T > 0 appends one entry, the fraction of the episode left, (T − k)/T at step k:
    the value of a window depends on how many steps remain to fix it, which the τd-MDP's state
    does not otherwise hold (docs/DESIGN.md, "The spec's horizon").
    """

    def __init__(self, n_envs: int, n_x: int, n_u: int, tau: int, d: int, n_flags: int, *,
                 preprocess: bool, past_actions: bool, shift: np.ndarray, inv_scale: np.ndarray,
                 horizon: int = 0) -> None:
        self.preprocess, self.n_x, self.n_u = preprocess, n_x, n_u
        self.d = d if past_actions else 0
        self.x_width = n_x if preprocess else tau * n_x
        self.f_width = n_flags if preprocess else 0
        self.horizon = int(horizon)
        self.t_width = 1 if self.horizon > 0 else 0
        self.dim = self.x_width + self.f_width + self.d * n_u + self.t_width
        self.k = 0
        self.shift, self.inv_scale = shift, inv_scale
        self._unit = bool(np.all(inv_scale == 1.0))
        self._identity = self._unit and bool(np.all(shift == 0.0))
        self._x = _Ring(n_envs, 1 if preprocess else tau, n_x)
        self._a = _Ring(n_envs, self.d, n_u) if self.d else None
        self._scaled = np.zeros((n_envs, n_x))
        self._flags: np.ndarray | None = None

    def bounds(self, action_low: np.ndarray, action_high: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States unbounded, flags in [−1/2, 1/2], past actions within the action bounds, time left in [0, 1]."""
        low = np.concatenate([np.full(self.x_width, -np.inf), np.full(self.f_width, -0.5),
                              np.tile(action_low, self.d), np.zeros(self.t_width)])
        high = np.concatenate([np.full(self.x_width, np.inf), np.full(self.f_width, 0.5),
                               np.tile(action_high, self.d), np.ones(self.t_width)])
        return low, high

    def _scale(self, x: np.ndarray) -> np.ndarray:
        if self._identity:
            return x
        np.subtract(x, self.shift, out=self._scaled)
        if not self._unit:
            np.multiply(self._scaled, self.inv_scale, out=self._scaled)
        return self._scaled

    def reset(self, x0: np.ndarray, flags: np.ndarray | None, idle: np.ndarray) -> None:
        """z_0: x^τ filled with x_0, a^d with the idle action (zeros by default, as Definition 1)."""
        self._x.fill(self._scale(x0))
        if self._a is not None:
            self._a.fill(np.broadcast_to(idle, (x0.shape[0], self.n_u)))
        self._flags = flags
        self.k = 0

    def push(self, x: np.ndarray, a: np.ndarray, flags: np.ndarray | None) -> None:
        """Definition 1's update: drop the oldest state and action, append x' and a."""
        self._x.push(self._scale(x))
        if self._a is not None:
            self._a.push(a)
        self._flags = flags
        self.k += 1

    def write(self, out: np.ndarray) -> np.ndarray:
        n = out.shape[0]
        out[:, :self.x_width] = self._x.window().reshape(n, self.x_width)
        if self.f_width:
            assert self._flags is not None
            out[:, self.x_width:self.x_width + self.f_width] = self._flags
        if self._a is not None:
            start = self.x_width + self.f_width
            out[:, start:start + self.d * self.n_u] = self._a.window().reshape(n, self.d * self.n_u)
        if self.t_width:
            out[:, -1] = max(self.horizon - self.k, 0) / self.horizon
        return out

    def time_left(self) -> float:
        """(T − k)/T, the entry :meth:`write` appends with a horizon (1.0 without one)."""
        return max(self.horizon - self.k, 0) / self.horizon if self.horizon > 0 else 1.0
