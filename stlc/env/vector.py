"""N τd-MDPs in lock-step over a natively batched plant: a gymnasium ``VectorEnv`` with no per-env loop.

Every episode lasts exactly T = hrz(Φ) steps and a batched plant has no early ends, so all N
sub-envs end on the same step; autoreset follows gymnasium 1.x (``metadata["autoreset_mode"]``):

* ``NEXT_STEP`` (default): the ending step returns the final observations with ``truncated`` all
  True; the *next* ``step`` ignores its actions, resets every env and returns the first
  observations with reward 0 and terminated/truncated False.
* ``SAME_STEP``: the ending step resets at once and returns the first observations of the new
  episodes; the final ones are in ``info["final_obs"]`` (an object array) and the end-of-episode
  info in ``info["final_info"]``.
* ``DISABLED``: ``step`` after the end raises ``ResetNeeded``; call ``reset()``.

Infos use the vector convention (an array per key plus a ``_key`` mask), so env i matches
``TauDMDP`` on a single plant seeded with ``seed + i`` inside ``gymnasium.vector.SyncVectorEnv``.
``shaping`` (training only) adds γΦ(z') − Φ(z) as in ``TauDMDP``; ``info["spec_reward"]`` holds R_z.
``privileged``: ``info["privileged"]`` (N, p) of the returned observations (:mod:`stlc.env.privileged`),
and after a step ``info["applied_decision"]`` (N,), the decision whose action was applied (−1: idle).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
from gymnasium import error, spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from stlc.env.engine import TauDEngine
from stlc.env.extended import ObsScale
from stlc.env.privileged import applied_decision, privileged as privileged_vector, privileged_dim
from stlc.env.taud_mdp import require_boxes


class BatchedPlant(Protocol):
    """N plants stepped as arrays; the spaces describe one plant."""

    num_envs: int
    observation_space: spaces.Space[Any]
    action_space: spaces.Space[Any]

    def reset(self, seed: int | Sequence[int | None] | None = None) -> np.ndarray: ...

    def step(self, u: np.ndarray) -> np.ndarray: ...


def _masked(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    info: dict[str, np.ndarray] = {}
    for key, value in values.items():
        info[key], info[f"_{key}"] = value, np.ones(value.shape[0], dtype=bool)
    return info


class TauDMDPVectorEnv(VectorEnv):
    """:class:`~stlc.env.taud_mdp.TauDMDP` for a :class:`BatchedPlant`, all envs stepped together.

    ``copy=False`` returns the internal observation buffer, overwritten by the next call.

    A :class:`BatchedPlant` is N plants as arrays; here N points in the plane moved by their
    velocity inputs:

    >>> from gymnasium import spaces
    >>> class Points:
    ...     observation_space = spaces.Box(-np.inf, np.inf, (2,))
    ...     action_space = spaces.Box(-1.0, 1.0, (2,))
    ...     def __init__(self, num_envs):
    ...         self.num_envs, self.x = num_envs, np.zeros((num_envs, 2))
    ...     def reset(self, seed=None):
    ...         self.x[:] = 0.0                     # seed: one per plant (unused here)
    ...         return self.x.copy()
    ...     def step(self, u):
    ...         self.x += 0.1 * u
    ...         return self.x.copy()
    >>> text = "signal x, y\\nspec G[0,20] (F[0,4] x >= 1 and F[0,4] y >= 1)"
    >>> envs = TauDMDPVectorEnv(Points(16), text, d_sc=2, d_ca=3, d_sc_max=2, d_ca_max=3)
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, info["d_sc"][:3].tolist()    # ẑ: n_x + M + d·n_u = 2 + 2 + 5·2
    ((16, 14), [2, 2, 2])
    """

    def __init__(self, plant: BatchedPlant, spec: Any, d_sc: Any, d_ca: Any, d_sc_max: int,
                 d_ca_max: int, preprocess: bool = True, past_actions: bool = True,
                 beta: float = 100.0, obs_scale: ObsScale = None, idle_action: Any = None,
                 delay_model: Any = None, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 copy: bool = True, shaping: Any = None, privileged: bool = False,
                 spec_margin: float = 0.0, spec_time_margin: int = 0,
                 spec_margin_mode: str = "replace", horizon_end: str = "truncate",
                 time_left: bool | str = False, signal_ranges: Any = None) -> None:
        obs_space, act_space = require_boxes(plant.observation_space, plant.action_space)
        self.plant, self.num_envs, self.copy = plant, int(plant.num_envs), bool(copy)
        self.engine = TauDEngine(spec, self.num_envs, obs_space.shape[0], act_space,
                                 d_sc, d_ca, d_sc_max, d_ca_max, preprocess=preprocess,
                                 past_actions=past_actions, beta=beta, obs_scale=obs_scale,
                                 idle_action=idle_action, delay_model=delay_model,
                                 spec_margin=spec_margin, spec_time_margin=spec_time_margin,
                                 spec_margin_mode=spec_margin_mode, horizon_end=horizon_end,
                                 time_left=time_left, signal_ranges=signal_ranges)
        self.compiled_spec = self.engine.spec
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {"autoreset_mode": self.autoreset_mode}
        self.single_observation_space = self.engine.observation_space
        self.single_action_space = act_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(act_space, self.num_envs)
        self._per_step_delays = self.engine.delays.model is not None
        self.shaping = shaping
        self._potential = None if shaping is None else shaping.bind(self.engine)
        self.privileged_dim = privileged_dim(self.engine) if privileged else 0
        self._obs = np.zeros((self.num_envs, self.engine.state.dim), dtype=np.float32)
        self._needs_reset = True
        self._started = False

    @property
    def trajectory(self) -> np.ndarray:
        """The true plant states x_0..x_k of every env's current (or last) episode, (N, k+1, n_x).

        A copy (whatever ``copy`` says): the robustness in the final info is computed from the record.
        """
        states: np.ndarray = self.engine.recorded().copy()
        return states

    def _out(self) -> np.ndarray:
        return self._obs.copy() if self.copy else self._obs

    def _seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed list must have num_envs = {self.num_envs} entries, got {len(seeds)}")
        return seeds

    def _begin(self, seed: int | Sequence[int | None] | None,
               options: dict[str, Any] | None = None) -> dict[str, Any]:
        if options and "reset_mask" in options:
            raise ValueError("TauDMDPVectorEnv resets all its envs together (every episode lasts T steps); "
                             "options['reset_mask'] is not supported")
        seeds = self._seeds(seed)
        x0 = self.plant.reset(seed=seeds, **({"options": options} if options else {}))
        self.engine.seed(seeds)
        self.engine.begin(x0)
        if self._potential is not None:
            self._potential.begin()
        self.engine.write(self._obs)
        self._needs_reset, self._started = False, True
        info = {} if self._per_step_delays else _masked(self.engine.delay_info())
        if self.privileged_dim:
            info.update(_masked({"privileged": privileged_vector(self.engine)}))
        return info

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        info = self._begin(seed, options)
        return self._out(), info

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        n = self.num_envs
        if self._needs_reset:
            if self.autoreset_mode is not AutoresetMode.NEXT_STEP or not self._started:
                raise error.ResetNeeded("the episodes are over (or never started); call reset()")
            info = self._begin(None)
            if self._potential is not None:
                info.update(_masked({"spec_reward": np.zeros(n)}))
            return self._out(), np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), info
        u = self.engine.act(actions)
        reward = spec_reward = self.engine.observe(self.plant.step(u))
        done = self.engine.done
        terminal = done and self.engine.ends_terminal
        if self._potential is not None:
            reward = self._potential.shape(spec_reward, np.full(n, terminal) if terminal else None)
        self.engine.write(self._obs)
        info = _masked(self.engine.delay_info()) if self._per_step_delays else {}
        if self.privileged_dim:
            info.update(_masked({"privileged": privileged_vector(self.engine),
                                 "applied_decision": applied_decision(self.engine)}))
        if done:
            rho, success = self.engine.outcome()
            info.update(_masked({"robustness": rho, "is_success": success}))
            self._needs_reset = True
            if self.autoreset_mode is AutoresetMode.SAME_STEP:
                final_obs = np.empty(n, dtype=object)
                for i, row in enumerate(self._obs.copy()):   # only at the episode's end
                    final_obs[i] = row
                info = {"final_obs": final_obs, "_final_obs": np.ones(n, dtype=bool),
                        "final_info": info, "_final_info": np.ones(n, dtype=bool)}
                info.update(self._begin(None))
        if self._potential is not None:
            info.update(_masked({"spec_reward": spec_reward}))
        return (self._out(), reward, np.full(n, terminal), np.full(n, done and not terminal), info)
