"""The τd-MDP of Ikemoto & Ushio (Definition 1, Algorithm 1) as a gymnasium wrapper for any plant.

    >>> import gymnasium
    >>> text = ("signal cos_th, sin_th, omega\\n"
    ...         "spec G[0,20] (F[0,4] cos_th >= 0.9 and F[0,4] abs(omega) <= 1)")
    >>> env = TauDMDP(gymnasium.make("Pendulum-v1"), text,
    ...               d_sc=(0, 2), d_ca=(0, 3), d_sc_max=2, d_ca_max=3)
    >>> env.observation_space.shape     # ẑ: n_x + M + d·n_u = 3 + 2 + 5·1
    (10,)
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""
from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import error, spaces

from stlc.env.engine import TauDEngine
from stlc.env.extended import ObsScale
from stlc.env.privileged import applied_decision, privileged as privileged_vector, privileged_dim


def require_boxes(observation_space: Any, action_space: Any) -> tuple[spaces.Box, spaces.Box]:
    """The plant must expose its state and its input as flat ``Box`` spaces."""
    for name, space in (("observation", observation_space), ("action", action_space)):
        if not isinstance(space, spaces.Box):
            raise ValueError(f"the plant's {name} space must be a gymnasium.spaces.Box, "
                             f"got {type(space).__name__}")
        if len(space.shape) != 1:
            raise ValueError(f"the plant's {name} space must be 1-D, got shape {space.shape}")
    return observation_space, action_space


def episode_limit(env: Any) -> int | None:
    """The step count after which ``env`` truncates its episodes: the smallest TimeLimit in its
    wrapper chain (a registered env's ``max_episode_steps`` is one), None if it has none."""
    limits = []
    while env is not None:
        if isinstance(env, gymnasium.wrappers.TimeLimit):
            limits.append(int(env._max_episode_steps))
        env = getattr(env, "env", None) if isinstance(env, gymnasium.Wrapper) else None
    return min(limits) if limits else None


def failure_value(kind: str, beta: float, discount: float | None) -> float:
    """The reward a plant's own termination adds: Σ_{j≥1} γ^j R_z(unmet) = γ/(1 − γ)·R_z(unmet).

    A G-type spec pays R_z = −1 per unmet window and ≈ 0 per met one, so an episode that simply
    ends when the plant terminates (a pendulum past its angle limit, a robot that fell) earns
    more than one that stays up without yet meeting the spec: falling at once was the optimum,
    and the default learned exactly that on MuJoCo's InvertedPendulum (success 0.00, α → 1e−7).
    Counting the termination as the failures it stands for removes the escape; F-type specs pay
    ≈ 0 unmet, so nothing changes for them.  None (the paper): the episode just ends.
    """
    if discount is None:
        return 0.0
    if not 0 <= discount < 1:
        raise ValueError(f"failure_discount must be in [0, 1), got {discount}")
    from stlc.compile.runtime import reward_values

    return discount / (1.0 - discount) * reward_values(kind, beta)[1]


class TauDMDP(gymnasium.Wrapper, gymnasium.utils.RecordConstructorArgs):
    """Turn a plant (Box state = the spec's signals in order, Box input) into the τd-MDP for ``spec``.

    Agent step k observes z_k (or ẑ_k with ``preprocess``); the plant gets u_k = a_{k−d_sc−d_ca}
    (``idle_action``, zeros by default, before); the reward is R_z(z_{k+1}) and the episode is
    T = hrz(Φ) steps, ending ``truncated=True`` (``horizon_end="terminal"``: ``terminated=True``, the
    spec is decided there) with ``info["robustness"]`` = ρ(x_{0:T}, Φ) and
    ``info["is_success"]`` of the true plant trajectory; ``time_left`` appends (T − k)/T to the
    state.  ``d_sc``/``d_ca`` are ints or inclusive
    (lo, hi) ranges drawn per episode from a stream seeded by ``reset(seed=...)``; ``delay_model``
    ("step" or a :class:`~stlc.env.delays.DelayModel`) redraws them at every decision, with the
    latest-packet rule of :mod:`stlc.env.delays`.  The true delays are in ``info["d_sc"]`` and
    ``info["d_ca"]``: in the reset's info when they hold for the episode, in every step's info (those of
    the decision just sent) when they are redrawn per decision — none before the first decision.
    ``obs_scale=(shift, scale)`` normalises the
    observed state as (x − shift)/scale.  The plant's own reward is ignored; its own
    terminated/truncated end the episode early (then ``info["robustness"]`` is nan); with
    ``failure_discount`` γ the plant's own termination is a failure that lasts: its reward adds
    γ/(1 − γ)·R_z(unmet), what an unmet window earns forever (:func:`failure_value`).
    ``shaping`` (a :class:`~stlc.env.shaping.RobustnessShaping`, for training only) adds
    γΦ(z') − Φ(z) to the reward; ``info["spec_reward"]`` then holds R_z itself.  ``privileged``
    adds ``info["privileged"]`` (reset and step), the critic-only vector of :mod:`stlc.env.privileged`, and
    after a step ``info["applied_decision"]``, the step of the decision whose action was applied (−1: idle).
    ``spec_margin`` m > 0 gives the agent the flags and reward of the spec tightened by m (every
    predicate must hold with room m, :mod:`stlc.check.tighten`), ``spec_time_margin`` k > 0 those of
    the spec whose sub-formulae leave k steps of slack in time, while ``info["robustness"]`` and
    ``info["is_success"]`` still judge the spec as written.  ``spec_margin_mode = "bonus"`` keeps the
    spec beside its tightening: the flags of both in the state, half of each one's R_z as reward.
    """

    def __init__(self, env: gymnasium.Env, spec: Any, d_sc: Any, d_ca: Any, d_sc_max: int,
                 d_ca_max: int, preprocess: bool = True, past_actions: bool = True,
                 beta: float = 100.0, obs_scale: ObsScale = None, idle_action: Any = None,
                 delay_model: Any = None, shaping: Any = None, privileged: bool = False,
                 spec_margin: float = 0.0, spec_time_margin: int = 0,
                 spec_margin_mode: str = "replace", horizon_end: str = "truncate",
                 time_left: bool | str = False, signal_ranges: Any = None,
                 failure_discount: float | None = None) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(
            self, spec=spec, d_sc=d_sc, d_ca=d_ca, d_sc_max=d_sc_max, d_ca_max=d_ca_max,
            preprocess=preprocess, past_actions=past_actions, beta=beta, obs_scale=obs_scale,
            idle_action=idle_action, delay_model=delay_model,
            shaping=shaping, privileged=privileged,
            spec_margin=spec_margin, spec_time_margin=spec_time_margin,
            spec_margin_mode=spec_margin_mode, horizon_end=horizon_end,
            time_left=time_left, signal_ranges=signal_ranges,
            failure_discount=failure_discount)  # gymnasium re-makes it from these
        gymnasium.Wrapper.__init__(self, env)
        obs_space, act_space = require_boxes(env.observation_space, env.action_space)
        self.engine = TauDEngine(spec, 1, obs_space.shape[0], act_space, d_sc, d_ca, d_sc_max, d_ca_max,
                                 preprocess=preprocess, past_actions=past_actions, beta=beta,
                                 obs_scale=obs_scale, idle_action=idle_action, delay_model=delay_model,
                                 spec_margin=spec_margin, spec_time_margin=spec_time_margin,
                                 spec_margin_mode=spec_margin_mode, horizon_end=horizon_end,
                                 time_left=time_left, signal_ranges=signal_ranges)
        limit = episode_limit(env)
        if limit is not None and limit < self.engine.T:
            raise ValueError(
                f"the plant ends every episode after {limit} steps (its gymnasium TimeLimit), before "
                f"the spec's horizon T = {self.engine.T}: no episode could be judged; make the plant "
                f"with max_episode_steps ≥ {self.engine.T} (stlc train: --env-option "
                f"max_episode_steps={self.engine.T}) or shorten the spec's intervals")
        self.compiled_spec = self.engine.spec
        self.failure_value = failure_value(self.compiled_spec.kind, beta, failure_discount)
        self.observation_space = self.engine.observation_space
        self._per_step_delays = self.engine.delays.model is not None
        self.shaping = shaping
        self._potential = None if shaping is None else shaping.bind(self.engine)
        # a plant's failure is lasting: under the undiscounted shaping (γ 1) its cost of what the
        # window lacks goes on, so such a termination keeps Φ(z′) (the discounted sum of that cost
        # from there); the spec's horizon, which decides the episode, ends it (Φ(z′) = 0)
        self._failure_keeps_phi = (failure_discount is not None and shaping is not None
                                   and shaping.gamma == 1.0)
        self.privileged_dim = privileged_dim(self.engine) if privileged else 0
        self._over = True

    @property
    def trajectory(self) -> np.ndarray:
        """The true plant states x_0..x_k of this (or the last) episode, (k+1, n_x).

        A copy: ``info["robustness"]`` is computed from the record, which callers must not change.
        """
        states: np.ndarray = self.engine.recorded()[0].copy()
        return states

    def _obs(self) -> np.ndarray:
        obs: np.ndarray = self.engine.write(np.empty((1, self.engine.state.dim), dtype=np.float32))[0]
        return obs

    def _delays(self) -> dict[str, int]:
        return {key: int(value[0]) for key, value in self.engine.delay_info().items()}

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        x0, inner_info = self.env.reset(seed=seed, options=options)
        self.engine.seed([seed])        # None keeps the delay stream going (fresh on first reset)
        self.engine.begin(np.asarray(x0)[None])
        if self._potential is not None:
            self._potential.begin()
        self._over = False
        info = dict(inner_info)
        if not self._per_step_delays:
            info.update(self._delays())
        if self.privileged_dim:
            info["privileged"] = privileged_vector(self.engine)[0]
        return self._obs(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._over:
            raise error.ResetNeeded("the τd-MDP episode is over (or never started); call reset()")
        u = self.engine.act(action)[0].astype(self.env.action_space.dtype)
        x, _, terminated, truncated, inner_info = self.env.step(u)
        plant_ended = bool(terminated)
        spec_reward = self.engine.observe(np.asarray(x)[None])
        decided = self.engine.done
        terminated = bool(terminated) or (decided and self.engine.ends_terminal)
        truncated = (bool(truncated) or decided) and not terminated
        info = dict(inner_info)
        reward = float(spec_reward[0])
        if self._potential is not None:
            info["spec_reward"] = reward
            keeps_phi = plant_ended and self._failure_keeps_phi
            reward = self._potential.shape_one(reward, terminated and not keeps_phi)
        if plant_ended and self.failure_value:
            reward += self.failure_value
        if self._per_step_delays:
            info.update(self._delays())
        if self.privileged_dim:
            info["privileged"] = privileged_vector(self.engine)[0]
            info["applied_decision"] = int(applied_decision(self.engine)[0])
        if terminated or truncated:
            rho, success = self.engine.outcome()
            info["robustness"], info["is_success"] = float(rho[0]), bool(success[0])
            self._over = True
        return self._obs(), reward, bool(terminated), truncated, info
