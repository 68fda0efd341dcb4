"""Feasibility controllers of the benchmark's balance tasks: Pendulum-v1 (balance, swing-up), the
continuous cart-pole and MuJoCo's InvertedPendulum-v5, each a linear law (or energy pumping) on
the state predicted through the inputs in flight (see :mod:`controllers` for the protocol).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from controllers import lqr_gain

from stlc.env.bench_plants import cartpole_dynamics


class PendulumModel:
    """Pendulum-v1's equations (g = 10, m = l = 1, dt = 0.05) on its observation [cos θ, sin θ, θ̇]."""

    def reset(self, env: Any) -> None:
        pass

    def predict(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        theta, speed = math.atan2(x[1], x[0]), float(x[2])
        torque = float(np.clip(np.asarray(u).reshape(-1)[0], -2.0, 2.0))
        speed = float(np.clip(speed + (15.0 * math.sin(theta) + 3.0 * torque) * 0.05, -8.0, 8.0))
        theta += speed * 0.05
        return np.array([math.cos(theta), math.sin(theta), speed])


@dataclass
class PendulumBalance(PendulumModel):
    """The PD law of examples/paper_section5/pendulum_feasibility.py on the predicted state."""

    kp: float = 10.0
    kd: float = 2.0

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        theta = math.atan2(x[1], x[0])
        return np.array([np.clip(-(self.kp * theta + self.kd * x[2]), -2.0, 2.0)])


@dataclass
class PendulumSwingUp(PendulumBalance):
    """Energy pumping, u ∝ −E·θ̇ with E = θ̇²/2 + 15(cos θ − 1) (0 upright at rest, dE/dt = 3uθ̇),
    and the balancing PD law once the pendulum is near upright."""

    capture: float = 0.5
    pump: float = 1.0

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        theta, speed = math.atan2(x[1], x[0]), float(x[2])
        if abs(theta) < self.capture:
            return super().law(t, x)
        energy = 0.5 * speed**2 + 15.0 * (math.cos(theta) - 1.0)
        if abs(speed) < 0.1 and energy < -1.0:
            return np.array([2.0])            # at rest below: any push starts the swing
        return np.array([np.clip(-self.pump * energy * speed, -2.0, 2.0)])


@dataclass
class CartPoleLQR:
    """LQR on the continuous cart-pole's linearisation (force = 10·u), saturated at |u| = 1."""

    q: tuple[float, ...] = (1.0, 0.5, 10.0, 0.5)
    r: float = 0.1
    force_mag: float = 10.0
    gain: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.gain = lqr_gain(self.predict, 4, 1, self.q, self.r)

    def reset(self, env: Any) -> None:
        pass

    def predict(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return cartpole_dynamics(np.asarray(x, np.float64), self.force_mag * float(np.clip(u[0], -1, 1)))

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        return np.clip(-self.gain @ x, -1.0, 1.0)


@dataclass
class MujocoLQR:
    """InvertedPendulum-v5 predicted by MuJoCo itself (a second ``MjData`` of the env's model, set
    from the observation [qpos, qvel]), balanced by LQR on its finite-differenced linearisation."""

    q: tuple[float, ...] = (1.0, 10.0, 0.1, 0.1)
    r: float = 0.1
    gain: np.ndarray | None = None
    model: Any = None
    data: Any = None
    frame_skip: int = 2

    def reset(self, env: Any) -> None:
        import mujoco

        plant = env.unwrapped
        if self.model is not plant.model:
            self.model, self.data, self.frame_skip = plant.model, mujoco.MjData(plant.model), plant.frame_skip
            self.gain = lqr_gain(self.predict, 4, 1, self.q, self.r)

    def predict(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        import mujoco

        self.data.qpos[:], self.data.qvel[:] = x[:2], x[2:]
        self.data.ctrl[:] = np.clip(u, -3.0, 3.0)
        for _ in range(self.frame_skip):
            mujoco.mj_step(self.model, self.data)
        return np.concatenate([self.data.qpos, self.data.qvel])

    def law(self, t: int, x: np.ndarray) -> np.ndarray:
        assert self.gain is not None, "reset(env) first"
        return np.clip(-self.gain @ x, -3.0, 3.0)
