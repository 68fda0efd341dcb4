"""From "a plant and a spec" to the batches of τd-MDP envs the trainer steps.

A plant that declares a natively batched form (``stlc_batched``, :mod:`stlc.env.plant_interface`;
the paper's robot does) runs its N episodes in one lock-step vector env; any other gymnasium env
with Box spaces runs as N wrapped copies stepped in turn.  Either way the trainer sees an
:class:`EnvBatch`.  Nothing here knows any plant by name.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces

from stlc import DEFAULT_ENV
from stlc.config import PRESET_BASES, TrainConfig
from stlc.env.plant_interface import batched_form, declared_env_options, declared_obs_scale
from stlc.errors import PlantError, UsageError
from stlc.training import plant_source
from stlc.training.env_batch import BatchFactory, EnvBatch, SerialEnvs
from stlc.training.obs_scaling import resolve_obs_scale


@dataclass(frozen=True)
class EnvFactory:
    """A plant named as ``--env`` names it (:mod:`stlc.training.plant_source`), or built by a
    zero-argument Python callable (``make``), wrapped in the τd-MDP for the spec at hand."""

    env_id: str = DEFAULT_ENV
    kwargs: dict[str, Any] = field(default_factory=dict)
    """Plant keyword arguments under the config's ``env_options``."""
    obs_scale: Any = None
    """A TauDMDP ``(shift, scale)`` that overrides the config's ``obs_scale``; None: the config's."""
    make: Callable[[], Any] | None = None
    """Builds the plant itself (then ``env_id`` is only its label and the env options are unused)."""

    def env_options(self, config: TrainConfig) -> dict[str, Any]:
        """What the plant is built with: its own options for the config's preset, then
        :attr:`kwargs`, then the config's ``env_options`` on top."""
        if self.make is not None:
            return dict(config.env_options)
        own = declared_env_options(plant_source.plant_class(self.env_id), config.preset, PRESET_BASES)
        return {**own, **self.kwargs, **config.env_options}

    def resolved(self, config: TrainConfig) -> TrainConfig:
        """``config`` with the env options the plant gets (what config.toml keeps)."""
        options = self.env_options(config)
        return config if options == dict(config.env_options) else config.replace(env_options=options)

    def make_plant(self, options: dict[str, Any] | None = None) -> Any:
        """One plant; ``options`` (see :meth:`env_options`) add to :attr:`kwargs`."""
        if self.make is not None:
            try:
                return self.make()
            except Exception as exc:   # a user's callable may raise anything
                raise UsageError(f"env {self.env_id}: building the plant failed: "
                                 f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None
        return plant_source.make_plant(self.env_id, {**self.kwargs, **(options or {})})

    def resolved_obs_scale(self, spec: Any, config: TrainConfig, plant: Any) -> tuple[Any, str]:
        """The τd-MDP's ``obs_scale`` for ``plant`` (one of this factory's) and where it came from."""
        if self.obs_scale is not None:
            return self.obs_scale, "given (EnvFactory.obs_scale)"
        declared = declared_obs_scale(type(getattr(plant, "unwrapped", plant)))
        return resolve_obs_scale(config.obs_scale, declared, plant.observation_space, spec)


def env_factory(env: Any = None) -> EnvFactory:
    """What ``--env`` or ``stlc.train(env=...)`` names, as an :class:`EnvFactory`.

    A string is an id in one of :data:`~stlc.training.plant_source.FORMS`; None, the default plant.
    A ``gymnasium.Env`` subclass importable as ``module:ClassName`` is that string.  A
    ``gymnasium.Env`` instance is deep-copied for every env the run needs (training and
    evaluation alike), and any other zero-argument callable is called for each; such a plant
    cannot be rebuilt from its run folder (``stlc eval`` says so), only passed again.

        >>> env_factory("Pendulum-v1").env_id, env_factory(None).env_id == DEFAULT_ENV
        ('Pendulum-v1', True)
    """
    import copy

    import gymnasium

    if env is None or isinstance(env, str):
        return EnvFactory(DEFAULT_ENV if env is None else env)
    if isinstance(env, EnvFactory):
        return env
    if isinstance(env, type) and issubclass(env, gymnasium.Env):
        name = f"{env.__module__}:{env.__qualname__}"
        if env.__module__ != "__main__" and "." not in env.__qualname__:
            return EnvFactory(name)
        return EnvFactory(f"{plant_source.PYTHON}{name}", make=env)
    if isinstance(env, gymnasium.Env):
        cls = type(env.unwrapped)
        original = copy.deepcopy(env)   # copies of the plant as given, whatever it does later
        return EnvFactory(f"{plant_source.PYTHON}a {cls.__module__}.{cls.__qualname__} instance",
                          make=lambda: copy.deepcopy(original))
    if callable(env):
        name = getattr(env, "__qualname__", type(env).__qualname__)
        return EnvFactory(f"{plant_source.PYTHON}{getattr(env, '__module__', '?')}.{name}()", make=env)
    raise UsageError(f"env must be an env id string, a gymnasium.Env (class or instance) or a "
                     f"zero-argument callable returning one, got {type(env).__name__}")


def check_box_spaces(env: Any, env_id: str) -> None:
    """The τd-MDP needs Box observation (the signals) and Box action spaces."""
    for what, space in (("observation", env.observation_space), ("action", env.action_space)):
        if not isinstance(space, spaces.Box):
            raise PlantError(env_id, f"the {what} space must be a gymnasium Box, "
                             f"got {type(space).__name__}")


def shaping_of(config: TrainConfig) -> Any:
    """The τd-MDP's ``shaping`` argument for ``config.reward_shaping`` (None: the bare R_z)."""
    potential = config.shaping_potential()
    if potential is None:
        return None
    from stlc.env.shaping import RobustnessShaping

    return RobustnessShaping(config.shaping_gamma(), config.shaping_scale, config.shaping_rho_scale, potential,
                             config.shaping_and)


def for_evaluation(config: TrainConfig) -> TrainConfig:
    """The config of the evaluation envs: the spec's own reward whatever training shapes, and no
    privileged vectors (the actor alone is evaluated)."""
    if config.reward_shaping == "none" and not config.wants_privileged():
        return config
    return config.replace(reward_shaping="none", critic_privileged=False, critic_input="observation")


def wrap(plant: Any, spec: Any, config: TrainConfig, obs_scale: Any) -> Any:
    """The τd-MDP of Definition 1 around one plant, with the config's delays, β and shaping."""
    from stlc.env.engine import as_compiled_spec
    from stlc.env.taud_mdp import TauDMDP

    compiled = as_compiled_spec(spec)   # a spec given as a path or text, compiled once
    delays = config.delays()
    return TauDMDP(plant, compiled, delays["d_sc"], delays["d_ca"], config.d_sc_max, config.d_ca_max,
                   delay_model=delays["delay_model"],
                   preprocess=config.preprocess, past_actions=config.past_actions,
                   beta=config.beta, obs_scale=obs_scale, shaping=shaping_of(config),
                   privileged=config.wants_privileged(), spec_margin=config.spec_margin,
                   spec_time_margin=config.spec_time_margin, spec_margin_mode=config.spec_margin_mode,
                   horizon_end=config.horizon_end_for(int(compiled.horizon)), time_left=config.time_left_for(compiled),
                   signal_ranges=config.signal_ranges(), failure_discount=config.failure_discount())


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
    options = factory.env_options(config)
    probe = factory.make_plant(options)        # its class, spaces and scaling, before any batch
    try:
        check_box_spaces(probe, factory.env_id)
        scale = factory.resolved_obs_scale(spec, config, probe)[0]
        batched = batched_form(type(probe.unwrapped)) if factory.make is None else None
    finally:
        probe.close()
    if batched is not None:
        built = plant_source.built_options(factory.env_id, {**factory.kwargs, **options})
        return lambda n: _batched_vector(n, batched, factory.env_id, spec, config, scale, built)

    def build(n: int) -> EnvBatch:
        plants = [factory.make_plant(options) for _ in range(n)]
        return SerialEnvs([wrap(p, spec, config, scale) for p in plants], config.reset_options)

    return build


def _batched_vector(n: int, batched: Callable[..., Any], env_id: str, spec: Any, config: TrainConfig,
                    scale: Any, options: dict[str, Any]) -> EnvBatch:
    """The lock-step vector env over the plant's batched form (no per-env Python loop); the
    batched form takes the same options as the plant."""
    from stlc.training.env_batch import VectorEnvs

    try:
        return VectorEnvs.of_plant(lambda: batched(n, **options), spec, config, scale,
                                   shaping=shaping_of(config), privileged=config.wants_privileged())
    except TypeError as exc:
        raise PlantError(env_id, f"bad env_options {options}: {exc}") from None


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


