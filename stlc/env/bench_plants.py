"""Small plants of the benchmark of STL tasks under delays (``examples/benchmark/``).

Each is a plain gymnasium ``Env`` whose observation is its whole state (the spec's signals, in
order) and which never ends an episode itself: the spec's horizon does.  What each declares to
stlc goes through :mod:`stlc.env.plant_interface`; none of them carries a reward.

* :class:`Rover` — the point rover of ``docs/your-own-plant.md`` (``stlc/Rover-v0``);
* :class:`DoubleIntegrator` — a 2-D double integrator whose positions lie around 10–15 m and
  whose observation box is unbounded, so that stlc scales it from the spec (``stlc/DoubleIntegrator-v0``);
* :class:`ContinuousCartPole` — gymnasium's CartPole with a force in [−1, 1]·10 N instead of two
  discrete pushes, and without its 12° termination (``stlc/ContinuousCartPole-v0``).
"""
from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

Step = tuple[np.ndarray, float, bool, bool, dict[str, Any]]


def _no_options(options: dict[str, Any] | None, plant: str) -> None:
    """Refuse reset options: a misspelt one would otherwise train on the default starts."""
    if options:
        raise ValueError(f"{plant} takes no reset options, got {', '.join(map(repr, sorted(options)))}")


class Rover(gymnasium.Env):
    """A point rover on a 4 m × 4 m floor: x' = clip(x + speed·clip(u, −1, 1), 0, 4), started
    uniformly in [0.2, 1]² (the tutorial's plant, in the package so the benchmark can name it).

    >>> env = Rover()
    >>> env.reset(seed=0)[0].shape, env.step(np.ones(2))[0].shape
    ((2,), (2,))
    """

    stlc_arena = (0.0, 4.0, 0.0, 4.0)

    def __init__(self, speed: float = 0.3) -> None:
        self.speed = float(speed)
        self.observation_space = spaces.Box(0.0, 4.0, shape=(2,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
        self._x = np.zeros(2)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        _no_options(options, "Rover")
        self._x = self.np_random.uniform(0.2, 1.0, size=2)
        return self._x.copy(), {}

    def step(self, action: np.ndarray) -> Step:
        u = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self._x = np.clip(self._x + self.speed * u, 0.0, 4.0)
        return self._x.copy(), 0.0, False, False, {}


class DoubleIntegrator(gymnasium.Env):
    """A point mass in the plane, state [px, py, vx, vy]: p' = p + dt·v, v' = v + dt·clip(u, −1, 1),
    started at rest uniformly in [11.5, 13.5]².  Its observation box is unbounded on purpose: stlc
    must find its scaling from resets and the spec's thresholds, as for many real plants.

    >>> env = DoubleIntegrator()
    >>> x0 = env.reset(seed=0)[0]
    >>> env.step(np.array([1.0, 0.0]))[0][2:].tolist()
    [0.1, 0.0]
    """

    stlc_arena = (10.0, 15.0, 10.0, 15.0)

    def __init__(self, dt: float = 0.1, start_low: float = 11.5, start_high: float = 13.5) -> None:
        if not start_low < start_high:
            raise ValueError(f"start_low must be < start_high, got {start_low} and {start_high}")
        self.dt, self.start_low, self.start_high = float(dt), float(start_low), float(start_high)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
        self._x = np.zeros(4)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        _no_options(options, "DoubleIntegrator")
        self._x = np.concatenate([self.np_random.uniform(self.start_low, self.start_high, size=2),
                                  np.zeros(2)])
        return self._x.copy(), {}

    def step(self, action: np.ndarray) -> Step:
        u = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        p, v = self._x[:2], self._x[2:]
        self._x = np.concatenate([p + self.dt * v, v + self.dt * u])
        return self._x.copy(), 0.0, False, False, {}


def cartpole_dynamics(x: np.ndarray, force: float, dt: float = 0.02) -> np.ndarray:
    """One Euler step of gymnasium's CartPole (g = 9.8, cart 1 kg, pole 0.1 kg of half-length
    0.5 m), state [x, ẋ, θ, θ̇] with θ = 0 upright, ``force`` in newtons.

    >>> cartpole_dynamics(np.zeros(4), 10.0).round(6).tolist()
    [0.0, 0.195122, 0.0, -0.292683]
    """
    gravity, m_cart, m_pole, half = 9.8, 1.0, 0.1, 0.5
    total, pole_moment = m_cart + m_pole, m_pole * half
    pos, vel, theta, omega = x
    cos, sin = np.cos(theta), np.sin(theta)
    temp = (force + pole_moment * omega**2 * sin) / total
    alpha = (gravity * sin - cos * temp) / (half * (4.0 / 3.0 - m_pole * cos**2 / total))
    acc = temp - pole_moment * alpha * cos / total
    return np.array([pos + dt * vel, vel + dt * acc, theta + dt * omega, omega + dt * alpha])


class ContinuousCartPole(gymnasium.Env):
    """Gymnasium's CartPole-v1 dynamics with a continuous force ``force_mag·clip(u, −1, 1)`` and
    no termination (the spec decides), started uniformly in ±``init_range`` on every coordinate.

    >>> env = ContinuousCartPole()
    >>> bool(np.all(np.abs(env.reset(seed=0)[0]) <= 0.1))
    True
    """

    stlc_signal_ranges = ((-2.4, 2.4), (-3.0, 3.0), (-0.4, 0.4), (-3.0, 3.0))
    """Gymnasium's CartPole track (±2.4 m) and twice its 12° failure angle; speeds as a controller sees them."""
    stlc_arena = (-2.4, 2.4, -3.0, 3.0)
    """The (x, ẋ) phase plane."""

    def __init__(self, force_mag: float = 10.0, init_range: float = 0.1, dt: float = 0.02) -> None:
        self.force_mag, self.init_range, self.dt = float(force_mag), float(init_range), float(dt)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)
        self._x = np.zeros(4)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        _no_options(options, "ContinuousCartPole")
        self._x = self.np_random.uniform(-self.init_range, self.init_range, size=4)
        return self._x.copy(), {}

    def step(self, action: np.ndarray) -> Step:
        force = self.force_mag * float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1, 1))
        self._x = cartpole_dynamics(self._x, force, self.dt)
        return self._x.copy(), 0.0, False, False, {}
