"""The paper's two-wheeled robot (Sec. V, Eq. (example)), one at a time and natively batched.

    x⁰' = x⁰ + Δ·u⁰·cos x²,  x¹' = x¹ + Δ·u⁰·sin x²,  x²' = x² + Δ·u¹,  plus Δ_w·w,  w ~ N(0, I)

with Δ = 0.1 and Δ_w = 0.01·I; x₀ is uniform on [0, 2.5]² × [−π/2, π/2].  The action bounds are
u ∈ [−1, 1]² (the paper's actor ends in tanh); an out-of-range input saturates (it is clipped), as a
real actuator would.  The heading is not wrapped (the paper's text); ``wrap_angle=True`` wraps it
to [−π, π) as the authors' code did.  The plant carries no reward (the spec supplies it through
:class:`~stlc.env.taud_mdp.TauDMDP`) and no time limit.

Noise is drawn in chunks of ``NOISE_CHUNK`` steps from each robot's own generator, so robot ``i``
of :class:`TwoWheeledRobotBatch` seeded with ``s + i`` reproduces :class:`TwoWheeledRobot` seeded
with ``s`` while the batch steps as arrays (a loop over robots runs only at reset and once per chunk).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

DT = 0.1
NOISE_STD = 0.01
INIT_LOW = np.array([0.0, 0.0, -np.pi / 2])
INIT_HIGH = np.array([2.5, 2.5, np.pi / 2])
NOISE_CHUNK = 256


def robot_spaces() -> tuple[spaces.Box, spaces.Box]:
    """Observation (x⁰, x¹, x² unbounded, float64) and action ([−1, 1]², float32) of one robot."""
    obs = spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float64)
    act = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return obs, act


def robot_dynamics(x: np.ndarray, u: np.ndarray, w: np.ndarray, *, dt: float = DT,
                   wrap_angle: bool = False) -> np.ndarray:
    """One step of Eq. (example) for states ``(..., 3)``, inputs ``(..., 2)``, scaled noise ``(..., 3)``.

    >>> robot_dynamics(np.zeros(3), np.array([1.0, 0.0]), np.zeros(3)).tolist()
    [0.1, 0.0, 0.0]
    """
    u = np.maximum(np.minimum(u, 1.0), -1.0)      # saturation (np.clip's Python layer is slower)
    heading = x[..., 2]
    speed = dt * u[..., 0]
    out: np.ndarray = x + w
    out[..., 0] += speed * np.cos(heading)
    out[..., 1] += speed * np.sin(heading)
    out[..., 2] += dt * u[..., 1]
    if wrap_angle:
        out[..., 2] = (out[..., 2] + np.pi) % (2 * np.pi) - np.pi
    return out


def _draw_initial(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(INIT_LOW, INIT_HIGH)


def _draw_noise(rng: np.random.Generator, noise_std: float) -> np.ndarray:
    return noise_std * rng.standard_normal((NOISE_CHUNK, 3))


def _initial_state(options: dict[str, Any] | None, drawn: np.ndarray) -> np.ndarray:
    """``options={"state": x0}`` pins the initial state (tests, demos); the draw still happens.
    Any other option is refused: a misspelt name would otherwise train on the default starts."""
    unknown = sorted(set(options or {}) - {"state"})
    if unknown:
        raise ValueError(f"unknown reset option(s) {', '.join(map(repr, unknown))}; the robot takes "
                         "only 'state' (its initial [x, y, θ])")
    if options and "state" in options:
        state = np.asarray(options["state"], dtype=np.float64)
        if state.shape != drawn.shape[-1:] and state.shape != drawn.shape:
            shapes = "(3,)" if drawn.ndim == 1 else f"(3,) or {drawn.shape}"
            raise ValueError(f"options['state'] must have shape {shapes}, got {state.shape}")
        given: np.ndarray = np.broadcast_to(state, drawn.shape).copy()
        return given
    return drawn


class TwoWheeledRobot(gymnasium.Env):
    """One robot as a gymnasium ``Env``; registered as ``stlc/TwoWheeledRobot-v0``.

    >>> env = TwoWheeledRobot()
    >>> x0, _ = env.reset(seed=0)
    >>> bool(np.all((x0 >= INIT_LOW) & (x0 <= INIT_HIGH)))
    True
    """

    # gymnasium.Env declares `metadata` an instance attribute, so ClassVar would contradict its stubs
    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012
    # what the robot declares to stlc (stlc.env.plant_interface)
    stlc_obs_scale = ([2.5, 2.5, 0.0], 1.0)
    """The paper normalises x⁰ − 2.5, x¹ − 2.5 (the centre of its 5 × 5 arena), the heading as it is."""
    stlc_arena = (0.0, 5.0, 0.0, 5.0)
    stlc_signal_ranges = ((0.0, 5.0), (0.0, 5.0), (-np.pi, np.pi))   # the 5 m arena, a wrapped heading
    stlc_env_options: ClassVar[dict[str, dict[str, Any]]] = {
        "": {"wrap_angle": True}, "authors": {"wrap_angle": True}, "paper": {}}
    """The heading wrapped to [−π, π) as the authors' code did, except under the paper preset."""

    @classmethod
    def stlc_batched(cls, n: int, **options: Any) -> TwoWheeledRobotBatch:
        """N robots as arrays: the lock-step vector env over them has no per-env Python loop."""
        return TwoWheeledRobotBatch(n, **options)

    def __init__(self, wrap_angle: bool = False, noise_std: float = NOISE_STD, dt: float = DT) -> None:
        self.observation_space, self.action_space = robot_spaces()
        self.wrap_angle, self.noise_std, self.dt = bool(wrap_angle), float(noise_std), float(dt)
        self._x = np.zeros(3)
        self._noise = np.zeros((NOISE_CHUNK, 3))
        self._k = 0

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._x = _initial_state(options, _draw_initial(self.np_random))
        self._noise, self._k = _draw_noise(self.np_random, self.noise_std), 0
        return self._x.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._k == NOISE_CHUNK:
            self._noise, self._k = _draw_noise(self.np_random, self.noise_std), 0
        u = np.asarray(action, dtype=np.float64)
        self._x = robot_dynamics(self._x, u, self._noise[self._k], dt=self.dt, wrap_angle=self.wrap_angle)
        self._k += 1
        return self._x.copy(), 0.0, False, False, {}


class TwoWheeledRobotBatch:
    """N robots stepped as arrays: ``reset(seed) -> x (N, 3)``, ``step(u (N, 2)) -> x (N, 3)``.

    This is the batched-plant protocol :class:`~stlc.env.vector.TauDMDPVectorEnv` consumes;
    ``observation_space``/``action_space`` describe one robot.  ``seed`` follows gymnasium's
    vector convention: an int ``s`` seeds robot ``i`` with ``s + i``; a list seeds each robot.

    >>> plant = TwoWheeledRobotBatch(4)
    >>> plant.reset(seed=0).shape, plant.step(np.zeros((4, 2))).shape
    ((4, 3), (4, 3))
    """

    def __init__(self, num_envs: int, wrap_angle: bool = False, noise_std: float = NOISE_STD,
                 dt: float = DT) -> None:
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        self.num_envs = int(num_envs)
        self.observation_space, self.action_space = robot_spaces()
        self.wrap_angle, self.noise_std, self.dt = bool(wrap_angle), float(noise_std), float(dt)
        self._rngs: list[np.random.Generator] | None = None
        self._x = np.zeros((self.num_envs, 3))
        self._noise = np.zeros((self.num_envs, NOISE_CHUNK, 3))
        self._k = 0

    def _seed(self, seed: int | Sequence[int | None] | None) -> None:
        if seed is None and self._rngs is not None:
            return
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds: list[int | None] = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have num_envs = {self.num_envs} entries, got {len(seeds)}")
        old = self._rngs
        self._rngs = [seeding.np_random(s)[0] if s is not None or old is None else old[i]
                      for i, s in enumerate(seeds)]

    def _refill(self) -> None:
        assert self._rngs is not None
        for i, rng in enumerate(self._rngs):
            self._noise[i] = _draw_noise(rng, self.noise_std)
        self._k = 0

    def reset(self, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> np.ndarray:
        self._seed(seed)
        assert self._rngs is not None
        drawn = np.empty((self.num_envs, 3))
        for i, rng in enumerate(self._rngs):
            drawn[i] = _draw_initial(rng)
            self._noise[i] = _draw_noise(rng, self.noise_std)
        self._x, self._k = _initial_state(options, drawn), 0
        x: np.ndarray = self._x.copy()
        return x

    def step(self, u: np.ndarray) -> np.ndarray:
        if self._k == NOISE_CHUNK:
            self._refill()
        self._x = robot_dynamics(self._x, np.asarray(u, dtype=np.float64), self._noise[:, self._k],
                                 dt=self.dt, wrap_angle=self.wrap_angle)
        self._k += 1
        return self._x
