"""Potential-based reward shaping from the robustness of the τ-window (an option of the τd-MDP).

Ng, Harada & Russell (1999): adding F = γΦ(z') − Φ(z) to every reward leaves the optimal
policies of an MDP unchanged, whatever the potential Φ.  Here

    Φ(z) = scale · clip(ρ(x^τ, φ) / rho_scale, −1, 1)

with ρ(x^τ, φ) the robustness of the inner formula φ (what R_z rewards) on the window x^τ of z:
dense where R_z is flat (−1 until both regions are seen inside one window), bounded, and 0 at a
termination (Φ of an absorbing state), while a truncation keeps Φ(z') (it bootstraps).

The guarantee is for the MDP over z.  With ``preprocess`` the agent sees ẑ, which keeps only
the newest state and the flags, not the whole window Φ reads: shaping then helps the learner
without the exact invariance.  Shaping is for learning only: stlc's evaluation never shapes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


def inner_spec(spec: Any) -> Any:
    """The inner formula φ of a fragment spec Φ = G/F[0,T_e] φ, compiled once per spec."""
    from stlc.compile.parts import compiled_part

    return compiled_part(spec, spec.checked.require_fragment().inner)


@dataclass(frozen=True)
class RobustnessShaping:
    """The shaping of the module docstring: γ (the learner's), the scale of Φ and of ρ."""

    gamma: float
    scale: float = 1.0
    rho_scale: float = 1.0

    def __post_init__(self) -> None:
        if not 0 <= self.gamma <= 1:
            raise ValueError(f"shaping gamma must be in [0, 1], got {self.gamma}")
        for name in ("scale", "rho_scale"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"shaping {name} must be a positive finite number, got {value}")

    def bind(self, engine: Any) -> "Potential":
        return Potential(self, engine)


class Potential:
    """Φ of each of the engine's N windows, kept from one step to the next."""

    def __init__(self, shaping: RobustnessShaping, engine: Any) -> None:
        self.shaping, self.engine = shaping, engine
        self.inner = inner_spec(engine.agent_spec)   # the spec the agent's reward is of (margins)
        self.tau = int(engine.spec.tau)
        self.phi = np.zeros(engine.n)

    def window(self) -> np.ndarray:
        """x^τ of the current step, (N, τ, n_x): the last τ states, x_0 repeated before the start."""
        k, traj = self.engine.k, self.engine.trajectory
        if k + 1 >= self.tau:
            return traj[:, k + 1 - self.tau:k + 1]
        pad = np.repeat(traj[:, :1], self.tau - k - 1, axis=1)
        return np.concatenate([pad, traj[:, :k + 1]], axis=1)

    def potential(self) -> np.ndarray:
        rho = np.asarray(self.inner.robustness(self.window()), dtype=np.float64).reshape(self.engine.n)
        s = self.shaping
        return s.scale * np.clip(rho / s.rho_scale, -1.0, 1.0)

    def begin(self) -> None:
        """Φ(z_0), after the engine's ``begin``."""
        self.phi = self.potential()

    def shape(self, reward: np.ndarray, terminated: np.ndarray | None = None) -> np.ndarray:
        """r + γΦ(z') − Φ(z), after the engine's ``observe``; Φ(z') = 0 where ``terminated``."""
        new = self.potential()
        if terminated is not None:
            new = np.where(terminated, 0.0, new)
        out = reward + self.shaping.gamma * new - self.phi
        self.phi = new
        return out
