"""N episodes stepped together, with no autoreset: the trainer decides when to reset.

Gymnasium's vector envs reset finished sub-envs behind the caller's back (and 1.x
does it on the *next* step); the trainer needs the final observation of every
episode (time-outs are bootstrapped from it) and the seed of every reset (so that
a resumed run replays the same episodes).  :class:`EnvBatch` makes both explicit:
``step`` returns the final observation of a finished episode and leaves it
finished until ``reset(mask=...)`` is called with the seeds to use.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces


@dataclass
class StepResult:
    """One lock-step transition of N envs; ``success``/``robustness`` are set where done."""

    obs: np.ndarray            # (N, obs_dim), the final observation where done
    reward: np.ndarray         # (N,)
    terminated: np.ndarray     # (N,) bool
    truncated: np.ndarray      # (N,) bool
    success: np.ndarray        # (N,) bool, meaningful where done
    robustness: np.ndarray     # (N,) float, NaN where not reported
    spec_reward: np.ndarray | None = None
    """(N,) R_z itself where the envs shape ``reward`` (``info["spec_reward"]``); None: unshaped."""
    privileged: np.ndarray | None = None
    """(N, p) critic-only vectors of ``obs`` (``info["privileged"]``); None where not asked for."""
    applied: np.ndarray | None = None
    """(N,) the decision whose action was applied in this step (``info["applied_decision"]``,
    −1: idle); with ``privileged`` only."""

    @property
    def done(self) -> np.ndarray:
        done: np.ndarray = self.terminated | self.truncated
        return done


class EnvBatch(Protocol):
    """What the trainer and the evaluator need from N environments."""

    num_envs: int
    single_observation_space: spaces.Box
    single_action_space: spaces.Box

    def reset(self, seeds: Sequence[int], mask: np.ndarray | None = None) -> np.ndarray:
        """Reset the envs where ``mask`` (all if None) with ``seeds`` (one per masked env)."""
        ...

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> StepResult:
        """Step the envs where ``active`` (all if None); inactive rows return zeros."""
        ...

    def trajectories(self) -> list[np.ndarray] | None:
        """Each env's true plant states of its last episode, (k+1, n_x); None if unknown."""
        ...

    def privileged(self) -> np.ndarray | None:
        """(N, p) privileged vectors of the latest observations (after ``reset``/``step``), a copy;
        None unless the envs were built with ``privileged`` (``privileged_dim`` > 0)."""
        ...

    def close(self) -> None:
        ...


def _options(reset_options: Mapping[str, Any]) -> dict[str, Any]:
    """``reset``'s keyword for the options: a fresh dict per reset (an env may change what it is
    given), and no keyword at all where there are none, so that an env whose ``reset`` takes
    only ``seed`` still works."""
    return {"options": dict(reset_options)} if reset_options else {}


def _recorded_trajectory(env: Any) -> np.ndarray | None:
    """A τd-MDP's ``trajectory`` (the true plant states of its last episode); None for other envs."""
    traj = getattr(env, "trajectory", None)
    return traj if isinstance(traj, np.ndarray) else None


@dataclass
class SerialEnvs:
    """N independent gymnasium envs stepped one after the other (any Box env)."""

    envs: list[Any]
    reset_options: Mapping[str, Any] = field(default_factory=dict)
    """``options`` of every reset (the config's ``reset_options``); empty: none passed."""
    num_envs: int = field(init=False)

    def __post_init__(self) -> None:
        self.num_envs = len(self.envs)
        first = self.envs[0]
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self._obs_dim = int(np.prod(first.observation_space.shape))
        self.privileged_dim = int(getattr(first, "privileged_dim", 0))
        self.shaped = getattr(first, "shaping", None) is not None   # a τd-MDP whose reward is shaped
        self.plant_observation_space = (first.env.observation_space if type(first).__name__ == "TauDMDP"
                                        else None)   # the spec's signals' bounds (None: env given whole)
        self._priv = np.zeros((self.num_envs, self.privileged_dim), np.float32)

    def reset(self, seeds: Sequence[int], mask: np.ndarray | None = None) -> np.ndarray:
        index = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        if len(seeds) != len(index):
            raise ValueError(f"reset: {len(index)} envs to reset but {len(seeds)} seeds")
        out = np.zeros((len(index), self._obs_dim), dtype=np.float32)
        for row, (i, seed) in enumerate(zip(index, seeds)):
            obs, info = self.envs[i].reset(seed=int(seed), **_options(self.reset_options))
            out[row] = np.asarray(obs, dtype=np.float32).reshape(-1)
            if self.privileged_dim:
                self._priv[i] = info["privileged"]
        return out

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> StepResult:
        n = self.num_envs
        res = StepResult(np.zeros((n, self._obs_dim), np.float32), np.zeros(n, np.float64),
                         np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool),
                         np.full(n, np.nan))
        spec_reward = np.zeros(n)
        applied = np.full(n, -1, dtype=np.int64) if self.privileged_dim else None
        for i in range(n) if active is None else np.flatnonzero(active):
            obs, rew, term, trunc, info = self.envs[i].step(actions[i])
            res.obs[i] = np.asarray(obs, dtype=np.float32).reshape(-1)
            res.reward[i], res.terminated[i], res.truncated[i] = rew, term, trunc
            spec_reward[i] = info.get("spec_reward", rew)
            if "spec_reward" in info:
                res.spec_reward = spec_reward
            if self.privileged_dim:
                self._priv[i] = info["privileged"]
                applied[i] = info["applied_decision"]  # type: ignore[index]
            if term or trunc:
                res.success[i] = bool(info.get("is_success", False))
                res.robustness[i] = float(info.get("robustness", np.nan))
        if self.privileged_dim:
            res.privileged, res.applied = self._priv.copy(), applied
        return res

    def privileged(self) -> np.ndarray | None:
        return self._priv.copy() if self.privileged_dim else None

    def trajectories(self) -> list[np.ndarray] | None:
        out = []
        for env in self.envs:
            traj = _recorded_trajectory(env)
            if traj is None:
                return None
            out.append(traj)
        return out

    def close(self) -> None:
        for env in self.envs:
            env.close()


class VectorEnvs:
    """A lock-step :class:`~stlc.env.vector.TauDMDPVectorEnv` seen as an :class:`EnvBatch`.

    Its episodes all last T steps and end together, so resets and steps are whole-batch;
    autoreset is disabled (the trainer resets, with its own seeds).
    """

    def __init__(self, vec: Any, reset_options: Mapping[str, Any] | None = None) -> None:
        self.vec = vec
        self.reset_options = dict(reset_options or {})
        self.num_envs = int(vec.num_envs)
        self.single_observation_space = vec.single_observation_space
        self.single_action_space = vec.single_action_space
        self.privileged_dim = int(getattr(vec, "privileged_dim", 0))
        self.shaped = getattr(vec, "shaping", None) is not None
        self.plant_observation_space = getattr(getattr(vec, "plant", None), "observation_space", None)
        self._priv: np.ndarray | None = None

    @classmethod
    def of_plant(cls, make_batched: Callable[[], Any], spec: Any, config: Any, obs_scale: Any,
                 shaping: Any = None, privileged: bool = False) -> VectorEnvs:
        """Over the batched plant ``make_batched()`` builds (a plant's ``stlc_batched(n, ...)``)."""
        from stlc.env.engine import as_compiled_spec
        from stlc.env.vector import TauDMDPVectorEnv

        delays, spec = config.delays(), as_compiled_spec(spec)
        vec = TauDMDPVectorEnv(make_batched(), spec, delays["d_sc"],
                               delays["d_ca"], config.d_sc_max, config.d_ca_max,
                               delay_model=delays["delay_model"], preprocess=config.preprocess,
                               past_actions=config.past_actions, beta=config.beta,
                               obs_scale=obs_scale, autoreset_mode="Disabled", shaping=shaping,
                               privileged=privileged, spec_margin=config.spec_margin,
                               spec_time_margin=config.spec_time_margin,
                               spec_margin_mode=config.spec_margin_mode,
                               horizon_end=config.horizon_end_for(spec.horizon), time_left=config.time_left_for(spec),
                               signal_ranges=config.signal_ranges())
        return cls(vec, config.reset_options)

    def reset(self, seeds: Sequence[int], mask: np.ndarray | None = None) -> np.ndarray:
        if mask is not None and not np.all(mask):
            raise ValueError("a lock-step vector env resets all its envs at once")
        obs, info = self.vec.reset(seed=[int(s) for s in seeds], **_options(self.reset_options))
        self._priv = info.get("privileged")
        return np.asarray(obs, dtype=np.float32)

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> StepResult:
        obs, rew, term, trunc, info = self.vec.step(actions)
        n = self.num_envs
        success = np.asarray(info.get("is_success", np.zeros(n, bool)), dtype=bool)
        rho = np.asarray(info.get("robustness", np.full(n, np.nan)), dtype=np.float64)
        spec_reward = info.get("spec_reward")
        self._priv = info.get("privileged")
        return StepResult(np.asarray(obs, dtype=np.float32), np.asarray(rew, dtype=np.float64),
                          np.asarray(term, dtype=bool), np.asarray(trunc, dtype=bool), success, rho,
                          None if spec_reward is None else np.asarray(spec_reward, dtype=np.float64),
                          self.privileged(),
                          None if "applied_decision" not in info else np.asarray(info["applied_decision"], np.int64))

    def privileged(self) -> np.ndarray | None:
        return None if self._priv is None else np.array(self._priv, dtype=np.float32)

    def trajectories(self) -> list[np.ndarray] | None:
        traj = _recorded_trajectory(self.vec)
        return None if traj is None else list(traj)

    def close(self) -> None:
        self.vec.close()


BatchFactory = Callable[[int], EnvBatch]


def serial_factory(make_env: Callable[[], Any]) -> BatchFactory:
    """A batch factory from a single-env factory (the generic, non-vectorised path)."""

    def make(n: int) -> EnvBatch:
        return SerialEnvs([make_env() for _ in range(n)])

    return make


def episode_seed(seed: int, stream: int, episode: int) -> int:
    """The reset seed of ``episode`` of ``stream`` for a run seed: a pure function.

    Reseeding every reset from (seed, episode) makes the env state at an episode
    boundary independent of history, so a checkpoint needs no env RNG state.
    """
    return int(np.random.SeedSequence([seed, stream, episode]).generate_state(1)[0])


TRAIN_STREAM, EVAL_STREAM, ACTION_STREAM = 1, 2, 3

