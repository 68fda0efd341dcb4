"""The envs of the benchmark's SB3 baselines (baselines.py), built on stlc's τd-MDP; no SB3 here.

``sb3_taud`` trains on the τd-MDP exactly as stlc builds it (``Task.make_env``'s wrapper, with
the spec's reward R_z, no shaping).  ``sb3_delayed`` trains on the same delayed loop seen as a
delay-unaware wrapper (STLGym-style) would show it: :class:`NewestSample` keeps only the plant
sample x_k that decision k has, and :class:`RobustnessReward` pays the robustness of the spec's
inner formula on the current window.  :class:`TrainingResets` starts every training episode where
stlc's training starts it, so both methods see stlc's initial states.
"""
from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

RHO_SCALE = 1.0
"""ρ that saturates sb3_delayed's reward, in units of each predicate's span (``spec_units``): a
predicate's robustness over the signals' box lies within ± its span, so the reward is clipped only
outside the box (where the spec's thresholds and the resets set it, as for the double integrator)."""


class TrainingResets(gymnasium.Wrapper, gymnasium.utils.RecordConstructorArgs):
    """Episode n of seed s starts where stlc's training starts it (reset seed
    ``episode_seed(s, TRAIN_STREAM, n)``, the task's reset options), whatever SB3 asks."""

    def __init__(self, env: gymnasium.Env, seed: int, options: dict[str, Any]) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self, seed=seed, options=options)
        super().__init__(env)
        self.seed, self.options, self.episode = seed, dict(options) or None, 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        from stlc.training.env_batch import TRAIN_STREAM, episode_seed

        self.episode += 1
        return self.env.reset(seed=episode_seed(self.seed, TRAIN_STREAM, self.episode - 1),
                              options=dict(self.options) if self.options else None)


class NewestSample(gymnasium.ObservationWrapper, gymnasium.utils.RecordConstructorArgs):
    """Only x_k of the preprocessed τd-MDP's ẑ_k = [x_k, flags, …]: its first n_x entries."""

    def __init__(self, env: gymnasium.Env) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self)
        super().__init__(env)
        self.n_x = len(env.get_wrapper_attr("engine").signals)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (self.n_x,), np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return observation[: self.n_x].copy()


class RobustnessReward(gymnasium.Wrapper, gymnasium.utils.RecordConstructorArgs):
    """STLGym's dense reward: clip(ρ(x^τ, φ)/scale, −1, 1) on the last τ plant states (x_0
    repeated before the start), φ the spec's inner formula as written in ``units`` (the spec in
    the margins' units); R_z is kept as ``info["spec_reward"]``."""

    def __init__(self, env: gymnasium.Env, units: Any, scale: float = RHO_SCALE) -> None:
        from stlc.env.shaping import inner_spec

        gymnasium.utils.RecordConstructorArgs.__init__(self, units=units, scale=scale)
        super().__init__(env)
        self.engine = env.get_wrapper_attr("engine")
        self.inner, self.tau, self.scale = inner_spec(units), int(self.engine.spec.tau), scale

    def step(self, action: Any) -> Any:
        obs, spec_reward, terminated, truncated, info = self.env.step(action)
        k, traj = self.engine.k, self.engine.trajectory
        window = traj[:, max(k + 1 - self.tau, 0):k + 1]
        if k + 1 < self.tau:
            window = np.concatenate([np.repeat(traj[:, :1], self.tau - k - 1, axis=1), window], axis=1)
        rho = float(np.asarray(self.inner.robustness(window), dtype=np.float64).reshape(-1)[0])
        return obs, float(np.clip(rho / self.scale, -1.0, 1.0)), terminated, truncated, \
            {**info, "spec_reward": spec_reward}


def training_env(env_id: str, method: str, seed: int, spec: Any, config: Any) -> gymnasium.Env:
    """The τd-MDP stlc builds for ``config`` (as ``Task.make_env``), reset as stlc's training resets."""
    from stlc.training.envs import EnvFactory, wrap

    factory = EnvFactory(env_id)
    plant = factory.make_plant(factory.env_options(config))
    env = wrap(plant, spec, config, factory.resolved_obs_scale(spec, config, plant)[0])
    if method == "sb3_delayed":
        env = NewestSample(RobustnessReward(env, env.engine.spec.normalized(config.signal_ranges())))
    return TrainingResets(env, seed, dict(config.reset_options))
