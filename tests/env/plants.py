"""Tiny plants for the τd-MDP tests: their dynamics are known by heart, so every input is visible."""
from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces


class Integrator(gymnasium.Env):
    """x' = x + u, x_0 fixed (or ``options["state"]``); remembers every input it was given."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012  (gymnasium.Env: an instance attribute)

    def __init__(self, n: int = 1, bound: float = 100.0, x0: float = 0.0, end_after: int | None = None,
                 poison_at: int | None = None) -> None:
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64)
        self.action_space = spaces.Box(-bound, bound, shape=(n,), dtype=np.float64)
        self.x0, self.end_after, self.poison_at = float(x0), end_after, poison_at
        self.inputs: list[np.ndarray] = []
        self.x = np.zeros(n)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.x = np.full(self.observation_space.shape, self.x0)
        if options and "state" in options:
            self.x = np.asarray(options["state"], dtype=np.float64).copy()
        self.inputs = []
        return self.x.copy(), {}

    def step(self, action):
        u = np.asarray(action, dtype=np.float64)
        self.inputs.append(u.copy())
        self.x = self.x + u
        if self.poison_at is not None and len(self.inputs) == self.poison_at:
            self.x[0] = np.nan
        ended = self.end_after is not None and len(self.inputs) >= self.end_after
        return self.x.copy(), 0.0, ended, False, {}


class RecordStates(gymnasium.Wrapper):
    """Keeps the true plant trajectory x_0, x_1, ... as the plant reported it (an independent record)."""

    def reset(self, **kwargs):
        x, info = self.env.reset(**kwargs)
        self.states = [np.asarray(x, dtype=np.float64).copy()]
        return x, info

    def step(self, action):
        x, r, term, trunc, info = self.env.step(action)
        self.states.append(np.asarray(x, dtype=np.float64).copy())
        return x, r, term, trunc, info


def window(states: list[np.ndarray] | np.ndarray, j: int, tau: int) -> np.ndarray:
    """x^τ ending at x_j: x_{j−τ+1..j}, with x_0 standing in before time 0 (Definition 1)."""
    idx = np.clip(np.arange(j - tau + 1, j + 1), 0, None)
    return np.asarray(states)[idx]
