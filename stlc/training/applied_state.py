"""Replay rows for a critic on the state at which an action is applied (``critic_input = "plant"``).

BPQL (Kim et al., NeurIPS 2023) learns the critic on the delay-free state space: the value of
applying u in the plant's own state s, under the behaviour of the delayed policy.  In stlc's
τd-MDP (sample time, constant delays) the actuator applies u_t = a_{t−D}, D = d_sc + d_ca, so
decision k's action acts on the plant at step k + D, and the reward that judges it is the one of
that step.  The row stored for decision k is therefore

    obs = ẑ_k,  act = a_k,  rew = r_{k+D},  next_obs = ẑ_{k+1},  done = terminated_{k+D},
    priv = s_{k+D},  next_priv = s_{k+D+1}

with s_t = [x_t normalised, f̂(x^τ_t)] (the τ-MDP state; :mod:`stlc.env.privileged` without its
delay entries).  The critic reads (priv, act), the target (next_priv, a' ~ π(·|next_obs)) — a'
is the next decision, the one applied at k + D + 1 — and the actor is trained on ẑ_k against
Q(s_{k+D}, ·).  Row k is complete once decision k + D has been taken, so rows come out D steps
late; the last D decisions of an episode act after its end and give no row.  All lanes step in
lock-step (the replay rings share one write position), so they must start and end episodes
together, as the τd-MDP's fixed-length episodes do.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stlc.errors import UsageError


class Row(NamedTuple):
    """One relabelled transition per lane, in :meth:`stlc.sac.buffer.ReplayBuffer.add`'s order."""

    obs: np.ndarray
    act: np.ndarray
    rew: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    priv: np.ndarray
    next_priv: np.ndarray


class AppliedStateRows:
    """Holds the last D decisions of each lane and emits the row of decision k at decision k + D.

    ``state_dim``: how many leading entries of the privileged vector are the plant's state and
    flags (the trailing delay entries are constant under fixed delays and are dropped).

    >>> rows = AppliedStateRows(n_lanes=1, delay=1, obs_dim=1, act_dim=1, state_dim=1)
    >>> z, s = np.zeros((1, 1)), np.zeros((1, 2))
    >>> rows.push(z, z, np.ones(1), z, np.zeros(1, bool), np.zeros(1, bool), s, s) is None
    True
    >>> rows.push(z, z, np.full(1, 2.0), z, np.zeros(1, bool), np.zeros(1, bool), s, s).rew
    array([2.])
    """

    def __init__(self, n_lanes: int, delay: int, obs_dim: int, act_dim: int, state_dim: int) -> None:
        if delay < 0:
            raise ValueError(f"AppliedStateRows: delay must be >= 0, got {delay}")
        self.delay, self.state_dim, slots = int(delay), int(state_dim), int(delay) + 1
        self._obs = np.zeros((slots, n_lanes, obs_dim), np.float32)
        self._act = np.zeros((slots, n_lanes, act_dim), np.float32)
        self._next_obs = np.zeros((slots, n_lanes, obs_dim), np.float32)
        self._taken = np.zeros(n_lanes, np.int64)   # decisions taken in each lane's current episode

    def push(self, obs: np.ndarray, act: np.ndarray, rew: np.ndarray, next_obs: np.ndarray,
             terminated: np.ndarray, truncated: np.ndarray, priv: np.ndarray,
             next_priv: np.ndarray) -> Row | None:
        """Record decision j of every lane (``priv``: the privileged vector before step j,
        ``next_priv`` after it); the row of decision j − D, or None while no lane has one."""
        j = self._taken
        slot = j % (self.delay + 1)
        lanes = np.arange(len(j))
        self._obs[slot, lanes], self._act[slot, lanes], self._next_obs[slot, lanes] = obs, act, next_obs
        ready = j >= self.delay
        ended = np.asarray(terminated, bool) | np.asarray(truncated, bool)
        self._taken = np.where(ended, 0, j + 1)
        if not ready.any():
            return None
        if not ready.all():
            raise UsageError("critic_input = \"plant\" needs every lane to start and end its episodes "
                             "together (fixed-length episodes, as the τd-MDP's); lanes drifted apart")
        old = (j - self.delay) % (self.delay + 1)
        k = self.state_dim
        return Row(self._obs[old, lanes].copy(), self._act[old, lanes].copy(), np.asarray(rew, np.float32),
                   self._next_obs[old, lanes].copy(), np.asarray(terminated, bool),
                   np.asarray(truncated, bool), np.asarray(priv)[:, :k].astype(np.float32),
                   np.asarray(next_priv)[:, :k].astype(np.float32))

    def clear(self) -> None:
        """Forget the pending decisions (a fresh start of every lane's episode, e.g. on resume)."""
        self._taken[:] = 0
