"""The controller side of the τd-MDP in numpy alone: the actor, and ẑ kept from plant samples.

Self-contained (imports only numpy): ``stlc export`` embeds this file verbatim next to
:mod:`stlc.env.extended` and a ``stlc compile`` module, so an exported controller runs exactly
this code.  The pieces that build ẑ are handed in, never rebuilt here: an
:class:`~stlc.env.extended.ExtendedState` (the τd-MDP's own ring buffers and ``obs_scale``) and
a flag source (the online ``FlagTracker`` in stlc, :class:`WindowFlags` in an exported module).

Decision k of the controller mirrors agent step k of the τd-MDP engine: the plant sample x_k
arrives, x_k and the previous (clipped) decision a_{k-1} enter z (Definition 1), the flags are
updated (Algorithm 1), and the actor maps ẑ_k to a_k.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np


class Actor:
    """The deterministic SAC actor: a ReLU MLP whose output is [mu, log_std]; a = tanh(mu) in the bounds.

    ``layers`` are (weight (out, in), bias (out,)) pairs as ``nn.Linear`` stores them; everything
    runs in float32, as the trainer's torch actor does.
    """

    def __init__(self, layers: Sequence[tuple[np.ndarray, np.ndarray]], low: Any, high: Any,
                 error: type = ValueError) -> None:
        self.weights = [np.ascontiguousarray(np.asarray(w, dtype=np.float32).T) for w, _ in layers]
        self.biases = [np.asarray(b, dtype=np.float32).reshape(-1) for _, b in layers]
        self.obs_dim = int(self.weights[0].shape[0])
        self.act_dim = int(self.weights[-1].shape[1]) // 2
        self.low = np.asarray(low, dtype=np.float64).reshape(self.act_dim)
        self.high = np.asarray(high, dtype=np.float64).reshape(self.act_dim)
        self._unit = bool(np.all(self.low == -1.0) and np.all(self.high == 1.0))
        self._scale = ((self.high - self.low) / 2).astype(np.float32)
        self._bias = ((self.high + self.low) / 2).astype(np.float32)
        self.error = error

    def __call__(self, obs: Any) -> np.ndarray:
        """Actions (act_dim,) for one observation (obs_dim,), or (N, act_dim) for a batch (N, obs_dim)."""
        x = np.asarray(obs, dtype=np.float32)
        single = x.ndim == 1
        if x.ndim not in (1, 2) or x.shape[-1] != self.obs_dim:
            raise self.error(f"observation must have shape ({self.obs_dim},) or (N, {self.obs_dim}), "
                             f"got {x.shape}")
        h = x[None] if single else x
        if h.size and not math.isfinite(float(np.add.reduce(h, axis=None, dtype=np.float64))):
            row, col = (int(v) for v in np.argwhere(~np.isfinite(h))[0])
            where = "" if single else f"row {row}, "
            raise self.error(f"observation is not finite at {where}component {col}: {h[row, col]}")
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            h = np.maximum(h @ w + b, np.float32(0.0))
        out = h @ self.weights[-1] + self.biases[-1]
        a = np.tanh(out[:, :self.act_dim])
        if not self._unit:
            a = self._bias + a * self._scale
        actions: np.ndarray = a[0] if single else a
        return actions


class WindowFlags:
    """f̂ of the newest τ raw plant states through a ``windows (1, τ, n) -> (1, M)`` function.

    The flag source of exported controllers (the function is the ``flags`` of a ``stlc compile``
    module): Definition 2 on the window itself, equal bit for bit to the online tracker.
    """

    def __init__(self, flags: Callable[[np.ndarray], np.ndarray], tau: int, n_x: int) -> None:
        self._flags, self.tau = flags, int(tau)
        self._buf = np.zeros((1, 2 * self.tau, n_x))   # each row twice: the window is one slice
        self._pos = self.tau - 1                        # newest row

    def reset(self, x0: np.ndarray) -> np.ndarray:
        """A window filled with x0 (Definition 1's z_0); x0 is (1, n)."""
        self._buf[0] = x0[0]
        self._pos = self.tau - 1
        return self._flags(self._buf[:, :self.tau])

    def update(self, x: np.ndarray) -> np.ndarray:
        """Append the newest state x (1, n) and return f̂ of the window, oldest row first."""
        self._pos = (self._pos + 1) % self.tau
        self._buf[0, self._pos] = self._buf[0, self._pos + self.tau] = x[0]
        return self._flags(self._buf[:, self._pos + 1:self._pos + 1 + self.tau])


class ControllerCore:
    """ẑ from plant samples and the actor's decisions: ``reset(x0)``, then ``step(x_k) -> a_k``.

    ``state`` is an ExtendedState for one env; ``flags`` has ``reset(x (1, n))`` and
    ``update(x (1, n))`` returning f̂ (1, M), or is None when the policy reads the raw window.
    """

    def __init__(self, actor: Actor, state: Any, flags: Any, signals: Sequence[str],
                 idle: np.ndarray, error: type = ValueError) -> None:
        self.actor, self.state, self.flags = actor, state, flags
        self.signals, self.error = tuple(signals), error
        self.idle = np.asarray(idle, dtype=np.float64).reshape(1, actor.act_dim)
        self._obs = np.empty((1, state.dim), dtype=np.float32)
        self._a = self.idle.copy()
        self._x0: np.ndarray | None = None
        self.k = -1

    def _sample(self, x: Any, what: str) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64)
        n = len(self.signals)
        if arr.shape not in ((n,), (1, n)):
            raise self.error(f"{what} must have shape ({n},) for signals {', '.join(self.signals)}, "
                             f"got {arr.shape}")
        arr = arr.reshape(1, n)
        if not math.isfinite(float(np.add.reduce(arr, axis=None))):
            j = int(np.argwhere(~np.isfinite(arr[0]))[0][0])
            raise self.error(f"{what} is not finite: signal {self.signals[j]!r} = {arr[0, j]}")
        return arr

    def reset(self, x0: Any) -> None:
        """Start an episode at plant state x0: z_0 = [x0 … x0, idle … idle] (Definition 1)."""
        x0 = self._sample(x0, "x0")
        flags = self.flags.reset(x0) if self.flags is not None else None
        self.state.reset(x0, flags, self.idle)
        self._x0, self._a[:] = x0.copy(), self.idle
        self.k = 0

    def observation(self) -> np.ndarray:
        """ẑ_k of the last decision (float32, as the trainer saw it)."""
        obs: np.ndarray = self._obs[0].copy()
        return obs

    def step(self, x: Any) -> np.ndarray:
        """Decision k: x is the k-th plant sample x_k (x_0, the state given to reset, at k = 0)."""
        if self._x0 is None:
            raise self.error("call reset(x0) before step(x)")
        x = self._sample(x, f"the plant sample at decision k = {self.k}")
        if self.k == 0:
            if not np.array_equal(x, self._x0):
                raise self.error(f"decision 0 acts on x0 (the state given to reset), "
                                 f"got {x[0].tolist()} instead of {self._x0[0].tolist()}")
        else:
            flags = self.flags.update(x) if self.flags is not None else None
            self.state.push(x, self._a, flags)
        self.state.write(self._obs)
        a = self.actor(self._obs[0])
        np.minimum(a, self.actor.high, out=self._a[0])    # a^d holds the clipped decision, as
        np.maximum(self._a[0], self.actor.low, out=self._a[0])  # the τd-MDP engine clips it
        self.k += 1
        return a
