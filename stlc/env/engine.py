"""The τd-MDP transition for N envs in lock-step, shared by the single wrapper and the vector env.

One implementation serves both (the single wrapper is N = 1), so the two cannot drift apart.
Per agent step k, in this order (docs/DESIGN.md, "τd-MDP"):

1. ``act(a_k)``: clip a_k to the action bounds, post it on the delay line, return u_k;
2. the caller moves the plant x_k → x_{k+1} with u_k;
3. ``observe(x_{k+1})``: record it, update flags (O(M), the compiled FlagTracker) and z, and
   return R_z(z_{k+1}), the reward of the window *after* the transition.

After T = hrz(Φ) steps :meth:`outcome` gives ρ(x_{0:T}, Φ) and satisfaction of the true trajectory.
"""
from __future__ import annotations

import logging
import math
import numbers
import os
from typing import Any

import numpy as np
from gymnasium import spaces

from stlc.env.delays import DelayBounds, DelayLine, DelayModel, DelaySchedule, UniformStepDelays, validate_delays
from stlc.env.extended import ExtendedState, ObsScale, parse_obs_scale
from stlc.env.first_window import resolve_time_left
from stlc.errors import TraceError


def as_compiled_spec(spec: Any) -> Any:
    """A ``CompiledSpec`` as given, or one loaded from a path (``.stl``, or any ``PathLike``) or text."""
    if isinstance(spec, (str, os.PathLike)):
        from stlc.compile import api

        if isinstance(spec, os.PathLike) or api.names_a_spec_file(spec):
            return api.load(spec)
        return api.loads(spec)
    if not hasattr(spec, "flag_tracker"):
        raise TypeError(f"spec must be a CompiledSpec, a path to a .stl file or spec text, "
                        f"got {type(spec).__name__}")
    return spec


def _delays(d_sc: Any, d_ca: Any, d_sc_max: Any, d_ca_max: Any,
            delay_model: Any) -> tuple[DelayBounds, DelayModel | None]:
    """Per-episode delays (None/"episode"), uniform per decision ("step"), or a custom model
    (which then owns the delays: d_sc and d_ca must be None, its draws are checked against the maxima)."""
    if delay_model is None or delay_model == "episode" or delay_model == "step":
        if d_sc is None or d_ca is None:
            raise ValueError("d_sc and d_ca are required (an int or a (lo, hi) range) unless a "
                             "DelayModel object supplies the delays")
        bounds = validate_delays(d_sc, d_ca, d_sc_max, d_ca_max)
        return bounds, (UniformStepDelays(bounds.d_sc, bounds.d_ca) if delay_model == "step" else None)
    if isinstance(delay_model, str) or not hasattr(delay_model, "sample"):
        raise ValueError(f"delay_model must be None, 'episode', 'step' or a DelayModel, got {delay_model!r}")
    if d_sc is not None or d_ca is not None:
        raise ValueError("delay_model supplies the delays; pass d_sc=None and d_ca=None")
    return validate_delays((0, d_sc_max), (0, d_ca_max), d_sc_max, d_ca_max), delay_model


def _idle_action(idle_action: Any, space: spaces.Box) -> np.ndarray:
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    given = idle_action is not None
    idle = np.asarray(idle_action if given else np.zeros(space.shape), dtype=np.float64)
    if idle.shape != space.shape:
        raise ValueError(f"idle_action must have the action shape {space.shape}, got {idle.shape}")
    if not np.all(np.isfinite(idle)) or np.any(idle < low) or np.any(idle > high):
        what = f"idle_action {idle.tolist()}" if given else "the zero input (the default idle action)"
        raise ValueError(f"{what} is outside the action space [{low.tolist()}, {high.tolist()}]"
                         + ("" if given else "; pass idle_action="))
    return idle


def _is_real(value: object) -> bool:
    """A real number and not a bool (typed ``object``: typeshed does not make float a numbers.Real)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


HORIZON_ENDS = ("truncate", "terminal")
"""What the step that reaches the spec's horizon T is: ``truncate`` (the paper, the authors' code: a
time limit, bootstrapped as if the task went on) or ``terminal`` (the spec is decided there)."""


class TauDEngine:
    """Definition 1 for N envs: extended state, delays, flags, reward and the recorded trajectory."""

    def __init__(self, spec: Any, n_envs: int, n_x: int, action_space: spaces.Box,
                 d_sc: Any, d_ca: Any, d_sc_max: Any, d_ca_max: Any, *, preprocess: bool = True,
                 past_actions: bool = True, beta: float = 100.0, obs_scale: ObsScale = None,
                 idle_action: Any = None, delay_model: Any = None, spec_margin: float = 0.0,
                 spec_time_margin: int = 0, spec_margin_mode: str = "replace",
                 horizon_end: str = "truncate", time_left: bool | str = False,
                 signal_ranges: Any = None) -> None:
        self.spec = spec = as_compiled_spec(spec)
        fragment = spec.checked.require_fragment()          # SpecFragmentError: the checker's reasons
        if spec.checked.unrolled is not None:               # flags and R_z are of the exact unrolling
            from stlc.check.unroll import summary_line

            logging.getLogger("stlc.env").info("the τd-MDP's spec is %s", summary_line(spec.checked))
        self.signals: tuple[str, ...] = tuple(spec.signals)
        if n_x != len(self.signals):
            raise ValueError(f"the observation has {n_x} components but the spec declares "
                             f"{len(self.signals)} signals ({', '.join(self.signals)}); they must match, in order")
        bounds, model = _delays(d_sc, d_ca, d_sc_max, d_ca_max, delay_model)
        self.bounds = bounds
        if not _is_real(beta) or not 0 < float(beta) < math.inf:
            raise ValueError(f"beta must be a finite number > 0, got {beta!r}")
        self.beta, self.preprocess, self.n = float(beta), bool(preprocess), n_envs
        self.idle = _idle_action(idle_action, action_space)
        self.low, self.high = action_space.low.astype(np.float64), action_space.high.astype(np.float64)
        shift, inv_scale = parse_obs_scale(obs_scale, n_x)
        self.T, n_u = int(spec.horizon), int(action_space.shape[0])
        # The agent's flags and reward come from the spec tightened by the margins (stlc.check.tighten);
        # success and ρ in the outcome are judged on the spec as written.
        # "bonus": flags of the spec and of its tightening, the reward half of each one's R_z.  The
        # tightening is a strengthening (φ' ⇒ φ), so the agent's tracker of φ ∧ φ' holds when φ' does
        # and only the spec's own needs a tracker of its own.
        if _is_real(spec_margin) and spec_margin < 0:
            raise ValueError(f"spec_margin must be >= 0 (the room the agent learns to keep), got "
                             f"{spec_margin!r}; a negative one would loosen the spec it learns")
        # ``signal_ranges``: the agent's spec in units of each predicate's span (stlc.check.normalize),
        # so the margin and the shaping's saturation are fractions of it; verdicts and flags unchanged.
        units = spec.normalized(signal_ranges)
        self.agent_spec = units.tightened(spec_margin, spec_time_margin, spec_margin_mode)
        self.tracker = self.agent_spec.flag_tracker(n_envs)
        self._spec_tracker = (spec.flag_tracker(n_envs) if self.agent_spec is not units
                              and spec_margin_mode == "bonus" else None)
        M = int(self.agent_spec.M)          # the agent's flags: 2M with spec_margin_mode = "bonus"
        if horizon_end not in HORIZON_ENDS:
            raise ValueError(f"horizon_end must be one of {', '.join(HORIZON_ENDS)}, got {horizon_end!r}")
        self.horizon_end = horizon_end   # time_left "auto": TrainConfig's rule, for a wrapper without one
        self.time_left = resolve_time_left(time_left, int(fragment.tau), int(self.T))
        self.state = ExtendedState(n_envs, n_x, n_u, fragment.tau, bounds.d, M,
                                   preprocess=self.preprocess, past_actions=bool(past_actions),
                                   shift=shift, inv_scale=inv_scale,
                                   horizon=self.T if self.time_left else 0)
        self.delays = DelaySchedule(bounds, model, n_envs)
        self._per_step = model is not None
        self.line = DelayLine(n_envs, n_u, bounds.d, self.idle)
        self.trajectory = np.zeros((n_envs, self.T + 1, n_x))
        low, high = self.state.bounds(self.low, self.high)
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self._a = np.zeros((n_envs, n_u))
        self._flags = np.zeros((n_envs, M))
        self.k = 0
        self._begun = False

    @property
    def done(self) -> bool:
        return self.k >= self.T

    @property
    def ends_terminal(self) -> bool:
        """Whether the step that reaches T is a termination (the spec is decided: nothing after it
        is rewarded, so nothing is bootstrapped) rather than a time-limit truncation."""
        return self.horizon_end == "terminal"

    def recorded(self) -> np.ndarray:
        """A view of x_0..x_k, (N, k+1, n_x), since the last :meth:`begin` (no rows before one)."""
        return self.trajectory[:, : self.k + 1 if self._begun else 0]

    def seed(self, seeds: list[int | None]) -> None:
        self.delays.seed(seeds)

    def _check_state(self, given: Any, t: int) -> np.ndarray:
        x = np.asarray(given, dtype=np.float64)
        if x.shape != (self.n, len(self.signals)):
            raise ValueError(f"plant state at t = {t} has shape {x.shape}, expected {(self.n, len(self.signals))}")
        if not math.isfinite(np.add.reduce(x, axis=None)):   # one scalar test; details only on failure
            bad = np.argwhere(~np.isfinite(x))
            if len(bad):
                i, j = (int(v) for v in bad[0])
                env = f" (env {i})" if self.n > 1 else ""
                raise TraceError(f"plant state is not finite at time step t = {t}{env}: "
                                 f"signal '{self.signals[j]}' = {x[i, j]}")
        return x

    def begin(self, x0: Any) -> None:
        """z_0 from x_0; draws this episode's delays."""
        x0 = self._check_state(x0, 0)
        self.trajectory[:, 0] = x0
        flags = self.tracker.reset(x0)
        if self._spec_tracker is not None:
            self._spec_tracker.reset(x0)
        self.state.reset(x0, flags if self.preprocess else None, self.idle)
        self.delays.reset()
        self.line.reset(None if self._per_step else self.delays.total)
        self.k = 0
        self._begun = True

    def act(self, action: Any) -> np.ndarray:
        """Post a_k (clipped to the action bounds, so a^d stays in its Box) and return u_k."""
        a = np.asarray(action, dtype=np.float64)
        if a.size != self._a.size:
            want = self._a.shape[1:] if self.n == 1 else self._a.shape
            raise ValueError(f"action has shape {a.shape}, expected {want}")
        a = a.reshape(self._a.shape)
        if not math.isfinite(np.add.reduce(a, axis=None)):
            raise ValueError(f"action at step k = {self.k} is not finite: {a.tolist()}")
        np.minimum(a, self.high, out=self._a)             # np.clip's Python layer costs more than both
        np.maximum(self._a, self.low, out=self._a)
        return self.line.send(self.k, self._a, self.delays.advance() if self._per_step else None)

    def observe(self, x_next: Any) -> np.ndarray:
        """Record x_{k+1}, update z and the flags; return R_z(z_{k+1}) for each env."""
        x = self._check_state(x_next, self.k + 1)
        self.trajectory[:, self.k + 1] = x
        flags = self.tracker.update(x, out=self._flags)
        self.state.push(x, self._a, flags if self.preprocess else None)
        self.k += 1
        reward = np.asarray(self.tracker.reward(self.beta), dtype=np.float64)
        if self._spec_tracker is None:
            return reward
        self._spec_tracker.update(x)
        return 0.5 * (reward + np.asarray(self._spec_tracker.reward(self.beta), dtype=np.float64))

    def write(self, out: np.ndarray) -> np.ndarray:
        return self.state.write(out)

    def outcome(self) -> tuple[np.ndarray, np.ndarray]:
        """(ρ(x_{0:T}, Φ), x_{0:T} ⊨ Φ); (nan, False) if the plant ended before T (too short to judge)."""
        if self.k < self.T:
            return np.full(self.n, np.nan), np.zeros(self.n, dtype=bool)
        traj = self.trajectory
        rho = np.asarray(self.spec.robustness(traj), dtype=np.float64).reshape(self.n)
        return rho, np.asarray(self.spec.satisfied(traj), dtype=bool).reshape(self.n)

    def delay_info(self) -> dict[str, np.ndarray]:
        """The true delays (per episode, or of the decision just sent under a delay model)."""
        return {"d_sc": self.delays.d_sc.copy(), "d_ca": self.delays.d_ca.copy()}
