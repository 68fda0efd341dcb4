"""``Controller``: a trained policy for live use, keeping ẑ from the plant samples that arrive.

It is built from the τd-MDP's own pieces (:class:`~stlc.env.extended.ExtendedState` with the
run's ``obs_scale``, the spec's online :class:`~stlc.compile.tracker.FlagTracker`), so the
observation it hands the actor is the one the trainer's env built, bit for bit.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from stlc.env.extended import ExtendedState, parse_obs_scale
from stlc.errors import TraceError
from stlc.policy.core import Actor, ControllerCore


class Controller:
    """``reset(x0)``, then ``a_k = step(x_k)`` at every decision k (x_k: the k-th plant sample).

    Under network delays x_k arrives d_sc steps late and a_k is applied d_ca steps later; the
    controller needs neither delay, only the bounds it was trained with (ẑ holds the last
    d = d_sc_max + d_ca_max decisions).  ``horizon`` T > 0: the policy also reads the fraction
    of the episode left, (T − k)/T, which is 0 from decision T on (a run with ``time_left``).

    >>> # ctrl = stlc.load_policy("runs/robot").controller(); ctrl.reset(x0); a = ctrl.step(x0)
    """

    def __init__(self, actor: Actor, spec: Any, *, d: int, preprocess: bool, past_actions: bool,
                 obs_scale: Any, idle: Any = None, horizon: int = 0) -> None:
        fragment = spec.checked.require_fragment()
        n_x = len(spec.signals)
        shift, inv_scale = parse_obs_scale(obs_scale, n_x)
        state = ExtendedState(1, n_x, actor.act_dim, fragment.tau, d, fragment.M,
                              preprocess=preprocess, past_actions=past_actions,
                              shift=shift, inv_scale=inv_scale, horizon=horizon)
        if state.dim != actor.obs_dim:
            time = " + 1 (time left)" if state.t_width else ""
            raise ValueError(f"the actor reads {actor.obs_dim} inputs but this τd-MDP's ẑ has "
                             f"{state.dim} (n_x + M + d·n_u{' + 1' if time else ''} = {n_x} + "
                             f"{fragment.M} + {state.d}·{actor.act_dim}{time})")
        flags = spec.flag_tracker(1) if preprocess else None
        idle = np.zeros(actor.act_dim) if idle is None else np.asarray(idle, dtype=np.float64)
        self._core = ControllerCore(actor, state, flags, spec.signals, idle, TraceError)

    @property
    def k(self) -> int:
        """Decisions taken since :meth:`reset` (−1 before the first reset)."""
        return self._core.k

    def reset(self, x0: Any) -> None:
        """Start an episode at x0 (the first sample); the next :meth:`step` gets x0 again."""
        self._core.reset(x0)

    def step(self, x_observed: Any) -> np.ndarray:
        """The decision a_k for the k-th plant sample x_k (float32, within the action bounds)."""
        return self._core.step(x_observed)

    def observation(self) -> np.ndarray:
        """ẑ_k of the last decision, as the trainer's τd-MDP would have shown it."""
        return self._core.observation()
