"""Potential-based reward shaping from the spec's robustness (an option of the τd-MDP).

Ng, Harada & Russell (1999): adding F = γΦ(z') − Φ(z) to every reward leaves the optimal
policies of an MDP unchanged, whatever the potential Φ.  Its sum telescopes, though: once a critic
has learned V − Φ, every action is worth the same until the spec's reward is first seen.  With the
shaping's own ``gamma`` set to 1 (stlc's default, ``shaping_discount = "none"``) the difference
Φ(z') − Φ(z) adds (1 − γ)·Φ(z') ≤ 0 besides: a small, lasting cost of what the window lacks, zero
where it lacks nothing, so the optimum moves only toward the spec.  Two potentials:

``window`` (``reward_shaping = "robustness"``)

    Φ(z) = scale · clip(ρ(x^τ, φ) / rho_scale, −1, 1)

with ρ(x^τ, φ) the robustness of the inner formula φ (what R_z rewards) on the window x^τ of z:
dense where R_z is flat (−1 until both regions are seen inside one window), bounded, and 0 at a
termination (Φ of an absorbing state), while a truncation keeps Φ(z') (it bootstraps).

The guarantee is for the MDP over z.  With ``preprocess`` the agent sees ẑ, which keeps only
the newest state and the flags, not the whole window Φ reads: shaping then helps the learner
without the exact invariance.

``unmet`` (``reward_shaping = "unmet"``): the distance, at the newest state, to what the window
still lacks.  Per sub-formula φ_i = G/F[ts,te] ϕ_i (at the polarity φ needs it),

    v_i = 0                                   where φ_i holds on the window (its flag says so),
    v_i = clip(±ρ(x_k, ϕ_i) / rho_scale, −1, 0)   where it does not (+ for φ_i, − for ¬φ_i),

and Φ = scale · (the v_i combined as φ combines the φ_i, ∧ → min or sum (``conjunction``), ∨ → max).  A policy
that holds region 2 and has not found region 1 is pulled toward region 1 by its distance; once a region is
in the window it no longer pulls until its flag runs out.  Φ reads x_k and the flags only — the
Markov state of the preprocessed τ-MDP and exactly the plant critic's input
(``critic_input = "plant"``) — so the invariance holds for the MDP that critic learns.
Shaping is for learning only: stlc's evaluation never shapes.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from stlc.env import first_window


def inner_spec(spec: Any) -> Any:
    """The inner formula φ of a fragment spec Φ = G/F[0,T_e] φ, compiled once per spec."""
    from stlc.compile.parts import compiled_part

    return compiled_part(spec, spec.checked.require_fragment().inner)


POTENTIALS = ("window", "unmet")


@dataclass(frozen=True)
class RobustnessShaping:
    """The shaping of the module docstring: its γ (the learner's, or 1 for ``shaping_discount =
    "none"``), the scale of Φ and of ρ, which Φ."""

    gamma: float
    scale: float = 1.0
    rho_scale: float = 1.0
    potential: str = "window"
    conjunction: str = "min"

    def __post_init__(self) -> None:
        if not 0 <= self.gamma <= 1:
            raise ValueError(f"shaping gamma must be in [0, 1], got {self.gamma}")
        for name in ("scale", "rho_scale"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"shaping {name} must be a positive finite number, got {value}")
        if self.potential not in POTENTIALS:
            raise ValueError(f"shaping potential must be one of {', '.join(POTENTIALS)}, got {self.potential!r}")
        if self.conjunction not in ("min", "sum"):
            raise ValueError(f"shaping conjunction must be min or sum, got {self.conjunction!r}")

    def bind(self, engine: Any) -> Potential:
        return (WindowPotential if self.potential == "window" else UnmetPotential)(self, engine)


class Potential(ABC):
    """Φ of each of the engine's N envs, kept from one step to the next (subclasses say which Φ)."""

    def __init__(self, shaping: RobustnessShaping, engine: Any) -> None:
        self.shaping, self.engine = shaping, engine
        self.phi = np.zeros(engine.n)

    @abstractmethod
    def potential(self) -> np.ndarray:
        """Φ of the engine's current step, (N,)."""

    def begin(self) -> None:
        """Φ(z_0), after the engine's ``begin``."""
        self.phi = self.potential()

    def progress(self) -> np.ndarray | None:
        """A reward for the step just observed beyond γΦ(z') − Φ(z) (None: none; the first window's
        credit, :mod:`stlc.env.first_window`), read after :meth:`potential` of that step."""
        return None

    def shape(self, reward: np.ndarray, terminated: np.ndarray | None = None) -> np.ndarray:
        """r + γΦ(z') − Φ(z) (+ :meth:`progress`), after the engine's ``observe``; Φ(z') = 0
        where ``terminated``."""
        new = self.potential()
        if terminated is not None:
            new = np.where(terminated, 0.0, new)
        out: np.ndarray = reward + self.shaping.gamma * new - self.phi
        self.phi = new
        credit = self.progress()
        return out if credit is None else out + credit

    def shape_one(self, reward: float, terminated: bool) -> float:
        """:meth:`shape` of a single env in Python floats: the same IEEE operations in the same
        order, without the arrays a one-element step pays for (the τd-MDP's ``step``)."""
        value = float(self.potential()[0])     # also at a termination: the latches see the last state
        new = 0.0 if terminated else value
        out = reward + self.shaping.gamma * new - float(self.phi[0])
        self.phi[0] = new                      # Φ arrays are the potential's own copies: safe to reuse
        credit = self.progress()
        return out if credit is None else out + float(credit[0])


class WindowPotential(Potential):
    """Φ = scale · clip(ρ(x^τ, φ)/rho_scale, −1, 1) on the τ-window."""

    def __init__(self, shaping: RobustnessShaping, engine: Any) -> None:
        super().__init__(shaping, engine)
        self.inner = inner_spec(engine.agent_spec)   # the spec the agent's reward is of (margins)
        self.tau = int(engine.spec.tau)

    def window(self) -> np.ndarray:
        """x^τ of the current step, (N, τ, n_x): the last τ states, x_0 repeated before the start."""
        k, traj = self.engine.k, self.engine.trajectory
        if k + 1 >= self.tau:
            recent: np.ndarray = traj[:, k + 1 - self.tau:k + 1]
            return recent
        pad = np.repeat(traj[:, :1], self.tau - k - 1, axis=1)
        return np.concatenate([pad, traj[:, :k + 1]], axis=1)

    def potential(self) -> np.ndarray:
        rho = np.asarray(self.inner.robustness(self.window()), dtype=np.float64).reshape(self.engine.n)
        s = self.shaping
        phi: np.ndarray = s.scale * np.clip(rho / s.rho_scale, -1.0, 1.0)
        return phi


class UnmetPotential(Potential):
    """Φ of the ``unmet`` potential (module docstring) from the newest state and the flags."""

    def __init__(self, shaping: RobustnessShaping, engine: Any) -> None:
        from stlc.compile.pull import UnmetProgram
        from stlc.compile.tracker import combination

        super().__init__(shaping, engine)
        spec = engine.agent_spec                      # the spec the agent's flags are of (margins)
        fragment = spec.checked.require_fragment()
        subs = fragment.subformulas
        inputs, gates = combination(fragment.inner, fragment.subformulas, 1)
        self.nodes, self.output = gates.nodes, gates.outputs[0]
        # per input of φ's combination, fixed: its sub-formula (constants read column 0), the sign
        # of ρ it needs, the polarity that counts as met, and the constants' values (true 0, false −1)
        self._sub = np.array([max(j, 0) for j, _ in inputs], dtype=np.intp)
        self._sign = np.array([1.0 if pos else -1.0 for _, pos in inputs])
        self._pos = np.array([pos for _, pos in inputs])
        self._const = np.array([j < 0 for j, _ in inputs])
        self._const_value = np.array([0.0 if j == -2 else -1.0 for j, _ in inputs])
        # where the first window decides most of the episode, its latches instead of the flags there
        self.first = None
        if first_window.applies(spec.fragment, inputs, self.nodes, spec.horizon):
            view = spec.fragment
            self.first = first_window.FirstWindow(view.kinds, view.bounds, [sub.operand for sub in subs],
                                                  view.tau)
        # the fast path: ρ, clipping, the flags' mask and φ's combination as one program
        self.program = UnmetProgram(inputs, self.nodes, self.output, [sub.operand for sub in subs],
                                    shaping.conjunction, shaping.rho_scale, dead_mask=self.first is not None)
        # the usual case, φ's live inputs are φ_1..φ_M in order, all positive: the flags as they are
        self._plain_inputs = (bool(self.program.live_positive.all())
                              and np.array_equal(self.program.live_subs, np.arange(len(subs))))

    def rho_plain(self) -> np.ndarray:
        """ρ(x_k, ϕ_i), (N, M), one compiled part each (the reference side of the fast path)."""
        from stlc.compile.parts import compiled_part

        engine = self.engine
        if not hasattr(self, "parts"):                # compiled on first use: the plain path is for tests
            spec = engine.agent_spec
            self.parts = [compiled_part(spec, sub.operand) for sub in spec.checked.require_fragment().subformulas]
        x = engine.trajectory[:, engine.k][:, None, :]                       # (N, 1, n): x_k
        return np.stack([np.asarray(c.robustness(x), dtype=np.float64).reshape(engine.n)
                         for c in self.parts], axis=1)

    def leaves_plain(self) -> np.ndarray:
        """v_i per input of φ's combination, (N, inputs), straight from the definition (module
        docstring), one compiled part per ϕ_i: the reference :meth:`potential`'s program is tested against."""
        rho = self.rho_plain()
        met, dead = self._first_masks()
        if met is None:
            met = self.engine.tracker.held()[:, self._sub] == self._pos
        pull = np.clip(self._sign * rho[:, self._sub] / self.shaping.rho_scale, -1.0, 0.0)
        leaves = np.where(self._const, self._const_value, np.where(met, 0.0, pull))
        return leaves if dead is None else np.where(dead, -1.0, leaves)

    def progress(self) -> np.ndarray | None:
        first, k = self.first, self.engine.k
        if first is None or not first.active(k):
            return None
        return self.shaping.scale * first.progress

    def _first_masks(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(met, dead) of the first window (:mod:`stlc.env.first_window`) while it applies, per
        input (which are then φ_1..φ_M in order); else (None, None): the flags decide."""
        engine = self.engine
        if self.first is None or not self.first.active(engine.k):
            return None, None
        met, dead = self.first.masks(engine.k, engine.trajectory[:, engine.k])
        return met[:, self._sub], dead[:, self._sub]

    def potential(self) -> np.ndarray:
        engine, program = self.engine, self.program
        met, dead = self._first_masks()
        if met is None:
            held = engine.tracker.held()
            met = held if self._plain_inputs else held[:, program.live_subs] == program.live_positive
        phi = program(engine.trajectory[:, engine.k], met, dead)
        if self.shaping.scale != 1.0:
            phi = self.shaping.scale * phi
        return phi

    def potential_plain(self) -> np.ndarray:
        """Φ node by node, children before parents: what :meth:`potential` computes by levels."""
        values = list(self.leaves_plain().T)
        conj = np.minimum if self.shaping.conjunction == "min" else np.add
        for kind, kids in self.nodes:                 # children come before their parents
            values.append((conj if kind == "and" else np.maximum).reduce([values[c] for c in kids]))
        phi: np.ndarray = self.shaping.scale * values[self.output]
        return phi
