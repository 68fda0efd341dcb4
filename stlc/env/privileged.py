"""What the simulator knows at a decision, for an asymmetric (privileged) critic.

Asymmetric actor-critic (Pinto et al. 2018): in simulation the critic may read what the
deployed controller never sees, while the actor keeps the agent's observation.  The vector
of decision k is

    p_k = [(x_k − shift)/scale,  f̂(x^τ_k),  (T − k)/T,  d_sc/d_sc_max,  d_ca/d_ca_max]

the plant's state (normalised as the observation), the flags of its window, the fraction of the
episode left (only where the agent's state holds it too: ``time_left``) and the true
delays (per episode; under per-step delays those of the latest decision, 0 before the first;
0 where a bound is 0), a function of the episode alone, so a resumed run sees the same vectors.
stlc's τd-MDP runs in sample time — the plant steps once per decision and the agent's x_k *is*
the plant's state at step k — so x_k and f̂ repeat what ẑ holds (the raw window z lacks f̂);
the information the agent lacks is the delays, which vary only under ``delay_model`` episode/step.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from stlc.env.engine import TauDEngine

DELAY_ENTRIES = 2
"""The trailing entries of p_k that are the delays (d_sc, d_ca); the ones before are the plant's state and flags."""


def applied_decision(engine: TauDEngine) -> np.ndarray:
    """(N,) the step j of the decision whose action the actuator applied in the latest step
    (u_k = a_j; −1: the idle input), a copy: which decision a critic on the applied action must
    credit (``info["applied_decision"]``, with the privileged vector)."""
    return engine.line.applied


def privileged_dim(engine: TauDEngine) -> int:
    """n_x + M (+ 1 with the time left) + 2."""
    return len(engine.signals) + int(engine.tracker.M) + engine.state.t_width + 2


def privileged(engine: TauDEngine) -> np.ndarray:
    """p_k of each of the engine's N envs at its current step, (N, privileged_dim) float32."""
    state, bounds = engine.state, engine.bounds
    x = (engine.trajectory[:, engine.k] - state.shift) * state.inv_scale
    delays = engine.delay_info()
    d_sc = delays["d_sc"] / max(bounds.d_sc_max, 1)
    d_ca = delays["d_ca"] / max(bounds.d_ca_max, 1)
    if engine.delays.model is not None and engine.k == 0:   # no decision yet (the schedule still
        d_sc, d_ca = np.zeros_like(d_sc), np.zeros_like(d_ca)  # holds the last episode's): zeros
    parts = [x, engine.tracker.flags()]
    if engine.state.t_width:
        parts.append(np.full((engine.n, 1), engine.state.time_left()))
    return np.concatenate([*parts, d_sc[:, None], d_ca[:, None]], axis=1).astype(np.float32)
