"""From "an env id and a spec" to the batches of τd-MDP envs the trainer steps.

The robot of the paper has a natively batched plant, so its N episodes run in one
lock-step vector env; any other gymnasium env with Box spaces runs as N wrapped
copies stepped in turn.  Either way the trainer sees an :class:`EnvBatch`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from gymnasium import spaces

from stlc.errors import UsageError
from stlc.config import PRESETS, TrainConfig, preset
from stlc.training.env_batch import BatchFactory, EnvBatch, SerialEnvs

ROBOT_ID = "stlc/TwoWheeledRobot-v0"
ROBOT_SHIFT = (2.5, 2.5)  # the paper normalises x0 − 2.5, x1 − 2.5


@dataclass(frozen=True)
class EnvFactory:
    """A registered gymnasium env, wrapped in the τd-MDP for the spec at hand."""

    env_id: str = ROBOT_ID
    kwargs: dict[str, Any] = field(default_factory=dict)
    obs_scale: Any = None
    """Passed to TauDMDP; None picks the paper's for the robot and nothing otherwise."""

    def make_plant(self, options: dict[str, Any] | None = None) -> Any:
        """One plant; ``options`` (the config's ``env_options``) add to :attr:`kwargs`."""
        import gymnasium as gym

        import stlc.env  # noqa: F401  (registers stlc/TwoWheeledRobot-v0)

        kwargs = {**self.kwargs, **(options or {})}
        try:
            return gym.make(self.env_id, disable_env_checker=True, **kwargs)
        except gym.error.Error as exc:
            raise UsageError(f"--env {self.env_id}: {exc}") from None
        except TypeError as exc:  # an env option the env does not take
            raise UsageError(f"--env {self.env_id}: bad env_options {kwargs}: {exc}") from None

    def resolved_obs_scale(self, n_signals: int) -> Any:
        if self.obs_scale is not None or self.env_id != ROBOT_ID:
            return self.obs_scale
        return robot_obs_scale(n_signals)


def robot_obs_scale(n_signals: int) -> tuple[list[float], float]:
    """The paper's normalisation as TauDMDP's ``obs_scale = (shift, scale)``: (x − shift)/scale."""
    shift = [0.0] * n_signals
    shift[:2] = ROBOT_SHIFT
    return (shift, 1.0)


def plant_options(env_id: str, config: TrainConfig) -> dict[str, Any]:
    """The plant's keyword arguments: the config's ``env_options``, less the preset's own (or, with
    no preset, stlc's defaults' own) for any plant but the robot.  A preset's env options are the
    robot's (the authors' wrapped heading): on Pendulum-v1 ``wrap_angle`` would be an unknown
    keyword, and a user cannot remove a key that a preset put into a table that merges key by key.
    (So such a key, set by the user to the preset's value, is dropped too; config.toml keeps the
    resolved table as the preset gave it.)

    >>> from stlc.config import preset
    >>> plant_options("Pendulum-v1", preset("authors")), plant_options(ROBOT_ID, preset("authors"))
    ({}, {'wrap_angle': True})
    """
    options = dict(config.env_options)
    if env_id != ROBOT_ID:
        own = preset(config.preset) if config.preset in PRESETS else TrainConfig()  # its bases' too
        for key, value in own.env_options.items():
            if key in options and options[key] == value:
                del options[key]
    return options


def check_box_spaces(env: Any, env_id: str) -> None:
    """The τd-MDP needs Box observation (the signals) and Box action spaces."""
    for what, space in (("observation", env.observation_space), ("action", env.action_space)):
        if not isinstance(space, spaces.Box):
            raise UsageError(f"--env {env_id}: the {what} space must be a gymnasium Box, "
                             f"got {type(space).__name__}")


def shaping_of(config: TrainConfig) -> Any:
    """The τd-MDP's ``shaping`` argument for ``config.reward_shaping`` (None: the bare R_z)."""
    potential = config.shaping_potential()
    if potential is None:
        return None
    from stlc.env.shaping import RobustnessShaping

    return RobustnessShaping(config.gamma, config.shaping_scale, config.shaping_rho_scale, potential,
                             config.shaping_and)


def for_evaluation(config: TrainConfig) -> TrainConfig:
    """The config of the evaluation envs: the spec's own reward whatever training shapes, and no
    privileged vectors (the actor alone is evaluated)."""
    if config.reward_shaping == "none" and not config.wants_privileged():
        return config
    return config.replace(reward_shaping="none", critic_privileged=False, critic_input="observation")


def wrap(plant: Any, spec: Any, config: TrainConfig, obs_scale: Any) -> Any:
    """The τd-MDP of Definition 1 around one plant, with the config's delays, β and shaping."""
    from stlc.env.taud_mdp import TauDMDP

    delays = config.delays()
    return TauDMDP(plant, spec, delays["d_sc"], delays["d_ca"], config.d_sc_max, config.d_ca_max,
                   delay_model=delays["delay_model"],
                   preprocess=config.preprocess, past_actions=config.past_actions,
                   beta=config.beta, obs_scale=obs_scale, shaping=shaping_of(config),
                   privileged=config.wants_privileged(), spec_margin=config.spec_margin,
                   spec_time_margin=config.spec_time_margin, spec_margin_mode=config.spec_margin_mode)


def batch_factory(env_factory: Any, spec: Any, config: TrainConfig) -> BatchFactory:
    """Normalise what ``train`` accepts into ``n -> EnvBatch``.

    ``env_factory`` is an :class:`EnvFactory`, or a zero-argument callable returning a
    gymnasium env: a plant wrapped here in the τd-MDP when ``spec`` is given, or an
    env used as it is when ``spec`` is None (it must then report ``is_success``).
    """
    if isinstance(env_factory, EnvFactory):
        return _registered(env_factory, spec, config)
    make: Callable[[], Any] = env_factory

    def build(n: int) -> EnvBatch:
        envs = [make() for _ in range(n)]
        if config.reward_shaping not in ("none", "auto") and (spec is None or any(_is_taud(e) for e in envs)):
            raise UsageError(f"reward_shaping = {config.reward_shaping!r} needs a plant and a spec, so that "
                             "stlc builds the τd-MDP; the env factory gave a ready-made env")
        if spec is not None:
            envs = [e if _is_taud(e) else wrap(e, spec, config, None) for e in envs]
        return SerialEnvs(envs, config.reset_options)

    return build


def _is_taud(env: Any) -> bool:
    return type(env).__name__ == "TauDMDP"


def _registered(factory: EnvFactory, spec: Any, config: TrainConfig) -> BatchFactory:
    if spec is None:
        raise UsageError("an EnvFactory needs a spec to build the τd-MDP")
    scale = factory.resolved_obs_scale(len(spec.signals))
    if factory.env_id == ROBOT_ID:
        options = {**factory.kwargs, **plant_options(factory.env_id, config)}
        return lambda n: _robot_vector(n, spec, config, scale, options)

    def build(n: int) -> EnvBatch:
        plants = [factory.make_plant(plant_options(factory.env_id, config)) for _ in range(n)]
        check_box_spaces(plants[0], factory.env_id)
        return SerialEnvs([wrap(p, spec, config, scale) for p in plants], config.reset_options)

    return build


def _robot_vector(n: int, spec: Any, config: TrainConfig, scale: Any,
                  options: dict[str, Any]) -> EnvBatch:
    """The lock-step vector env over the batched robot (no per-env Python loop); the batched
    robot takes the same options as the registered one."""
    from stlc.training.env_batch import VectorEnvs

    try:
        return VectorEnvs.robot(n, spec, config, scale, options, shaping=shaping_of(config),
                                privileged=config.wants_privileged())
    except TypeError as exc:
        raise UsageError(f"--env {ROBOT_ID}: bad env_options {options}: {exc}") from None


def describe_space(space: spaces.Box) -> dict[str, Any]:
    """A JSON-safe description of a Box (non-finite bounds as strings) for run.json/meta."""
    def bounds(a: np.ndarray) -> list[Any]:
        return [float(v) if np.isfinite(v) else str(float(v)) for v in np.asarray(a).ravel()]

    return {"type": "Box", "shape": list(space.shape), "dtype": str(space.dtype),
            "low": bounds(space.low), "high": bounds(space.high)}


def seed_list(seeds: Sequence[int]) -> list[int]:
    out = [int(s) for s in seeds]
    if not out or len(set(out)) != len(out) or min(out) < 0:
        raise UsageError(f"seeds must be distinct non-negative integers, got {out}")
    return out
