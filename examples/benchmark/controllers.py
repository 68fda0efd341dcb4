"""Hand-written and model-predictive controllers, one per benchmark task: evidence that each spec
is satisfiable under its delays, before any learning.

Every controller is a model of its plant (``predict``, one step) and a law for the state the
plant will be in when the input takes effect (``law(t, x̂_t)``); :mod:`feasibility` rolls the
latest sample forward through the inputs already in flight, which a controller that knows its
delays has (the τd-MDP's past actions).  The models are the plants' own equations, noise-free.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from stlc.env.robot import robot_dynamics

Box = tuple[float, float, float, float]          # xmin, xmax, ymin, ymax


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def lqr_gain(step: Callable[[np.ndarray, np.ndarray], np.ndarray], n_x: int, n_u: int,
             q: Sequence[float], r: float, eps: float = 1e-5) -> np.ndarray:
    """The discrete LQR gain K (u = −Kx) of ``step`` linearised at the origin by central
    differences, from the Riccati recursion iterated to its fixed point (no scipy needed)."""
    zero_x, zero_u = np.zeros(n_x), np.zeros(n_u)
    a = np.stack([(step(zero_x + e, zero_u) - step(zero_x - e, zero_u)) / (2 * eps)
                  for e in eps * np.eye(n_x)], axis=1)
    b = np.stack([(step(zero_x, zero_u + e) - step(zero_x, zero_u - e)) / (2 * eps)
                  for e in eps * np.eye(n_u)], axis=1)
    qm, rm, p = np.diag(q), r * np.eye(n_u), np.diag(q)
    for _ in range(5000):
        k = np.linalg.solve(rm + b.T @ p @ b, b.T @ p @ a)
        p_next = qm + a.T @ p @ (a - b @ k)
        if np.allclose(p_next, p, rtol=1e-10, atol=1e-10):
            break
        p = p_next
    return k


def drive_to(x: np.ndarray, goal: np.ndarray, turn_gain: float = 5.0) -> np.ndarray:
    """The robot's input towards ``goal``, forwards or backwards, whichever faces it better
    (turning is slow: 0.1 rad a step), slowing down over the last step's length."""
    dx, dy = goal[0] - x[0], goal[1] - x[1]
    dist = math.hypot(dx, dy)
    error = wrap_angle(math.atan2(dy, dx) - x[2])
    sign = 1.0
    if abs(error) > math.pi / 2:
        error, sign = wrap_angle(error - math.pi), -1.0
    speed = sign * min(dist / 0.1, 1.0) * max(math.cos(error), 0.0) ** 2
    return np.array([speed, float(np.clip(turn_gain * error, -1.0, 1.0))])


def inside(x: np.ndarray, box: Box, margin: float = 0.0) -> bool:
    return box[0] + margin <= x[0] <= box[1] - margin and box[2] + margin <= x[1] <= box[3] - margin


def aim(x: np.ndarray, box: Box, margin: float) -> np.ndarray:
    """The point of ``box`` shrunk by ``margin`` nearest to ``x``: enter it by the shortest way."""
    return np.array([np.clip(x[0], box[0] + margin, box[1] - margin),
                     np.clip(x[1], box[2] + margin, box[3] - margin)])


class RobotModel:
    """The two-wheeled robot's equations without noise (headings wrapped, as stlc's default)."""

    def reset(self, env: Any) -> None:
        pass

    def predict(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return robot_dynamics(np.array(x, dtype=np.float64), np.asarray(u, np.float64), np.zeros(3),
                              wrap_angle=True)


@dataclass
class RobotVisit(RobotModel):
    """G(F region1 ∧ F region2): shuttle between the regions, nearer first, switching target as
    soon as the predicted robot is well inside the current one."""

    regions: list[Box]
    margin: float = 0.25
    target: int | None = None

    def reset(self, env: Any) -> None:
        self.target = None

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        if self.target is None:
            self.target = int(np.argmin([np.hypot(*(aim(x, b, self.margin) - x[:2])) for b in self.regions]))
        if inside(x, self.regions[self.target], self.margin):
            self.target = (self.target + 1) % len(self.regions)
        return drive_to(x, aim(x, self.regions[self.target], self.margin))


@dataclass
class RobotStay(RobotModel):
    """F(G region1 ∨ G region2): drive to the nearer region's centre and stop there."""

    regions: list[Box]
    goal: np.ndarray | None = None

    def reset(self, env: Any) -> None:
        self.goal = None

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        if self.goal is None:
            centres = [np.array([(b[0] + b[1]) / 2, (b[2] + b[3]) / 2]) for b in self.regions]
            self.goal = min(centres, key=lambda c: float(np.hypot(*(c - x[:2]))))
        if np.hypot(*(self.goal - x[:2])) < 0.05:
            return np.zeros(2)
        return drive_to(x, self.goal)


@dataclass
class RoverWaypoints:
    """Reach-avoid on the rover: below the box to a waypoint past it, then up into the goal."""

    waypoints: list[tuple[float, float]]
    speed: float = 0.3
    index: int = 0

    def reset(self, env: Any) -> None:
        self.index = 0

    def predict(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.clip(x + self.speed * np.clip(u, -1, 1), 0.0, 4.0)

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        goal = np.asarray(self.waypoints[self.index])
        if np.abs(goal - x).max() < 0.05 and self.index + 1 < len(self.waypoints):
            self.index += 1
            goal = np.asarray(self.waypoints[self.index])
        return np.clip((goal - x) / self.speed, -1.0, 1.0)


@dataclass
class TimedWaypoints:
    """A timed sequence on the double integrator: go to waypoint j's centre (speed held under
    ``v_max`` by a velocity loop), wait there for its window to open, then move on."""

    centres: list[tuple[float, float]]
    opens: list[int]
    half: float
    dt: float = 0.1
    v_max: float = 0.9
    index: int = 0

    def reset(self, env: Any) -> None:
        self.index = 0

    def predict(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        u = np.clip(u, -1, 1)
        return np.concatenate([x[:2] + self.dt * x[2:], x[2:] + self.dt * u])

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        centre = np.asarray(self.centres[self.index])
        if (np.abs(x[:2] - centre).max() <= self.half - 0.05 and t >= self.opens[self.index]
                and self.index + 1 < len(self.centres)):
            self.index += 1
            centre = np.asarray(self.centres[self.index])
        v_goal = np.clip(1.5 * (centre - x[:2]), -self.v_max, self.v_max)
        return np.clip(4.0 * (v_goal - x[2:]), -1.0, 1.0)
