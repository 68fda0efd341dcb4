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
together, as the τd-MDP's fixed-length episodes do.  :class:`AppliedInputRows` does the same for
delays that change, from the decision the τd-MDP reports as applied at each step.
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


def _lanes_drifted() -> UsageError:
    return UsageError("critic_input = \"plant\" (also what \"auto\" picks for a τd-MDP that stlc builds) "
                      "needs every lane to start and end its episodes together (fixed-length episodes, "
                      "as the τd-MDP's); lanes drifted apart: the plant ended some episodes early\n"
                      "hint: set critic_input = \"observation\", or train one seed per process "
                      "(stlc sweep)")


class AppliedStateRows:
    """Holds the last D decisions of each lane and emits the row of decision k at decision k + D.

    ``state_dim``: how many leading entries of the privileged vector are the plant's state and
    flags (the trailing delay entries are constant under fixed delays and are dropped).

    >>> rows = AppliedStateRows(n_lanes=1, delay=1, obs_dim=1, act_dim=1, state_dim=1)
    >>> z, s = np.zeros((1, 1)), np.zeros((1, 2))
    >>> rows.push(z, z, np.ones(1), z, np.zeros(1, bool), np.zeros(1, bool), s, s)
    []
    >>> rows.push(z, z, np.full(1, 2.0), z, np.zeros(1, bool), np.zeros(1, bool), s, s)[0].rew
    array([2.], dtype=float32)
    """

    def __init__(self, n_lanes: int, delay: int, obs_dim: int, act_dim: int, state_dim: int) -> None:
        if delay < 0:
            raise ValueError(f"AppliedStateRows: delay must be >= 0, got {delay}")
        self.delay, self.state_dim, slots = int(delay), int(state_dim), int(delay) + 1
        self._obs = np.zeros((slots, n_lanes, obs_dim), np.float32)
        self._act = np.zeros((slots, n_lanes, act_dim), np.float32)
        self._next_obs = np.zeros((slots, n_lanes, obs_dim), np.float32)
        self._lanes = np.arange(n_lanes)
        self._taken = np.zeros(n_lanes, np.int64)   # decisions taken in each lane's current episode

    def push(self, obs: np.ndarray, act: np.ndarray, rew: np.ndarray, next_obs: np.ndarray,
             terminated: np.ndarray, truncated: np.ndarray, priv: np.ndarray,
             next_priv: np.ndarray, applied: np.ndarray | None = None) -> list[Row]:
        """Record decision j of every lane (``priv``: the privileged vector before step j,
        ``next_priv`` after it); the row of decision j − D, none while no lane has one.
        ``applied`` (the decision the τd-MDP reports as applied) is j − D here and not needed."""
        j, lanes = self._taken, self._lanes
        slot = j % (self.delay + 1)
        self._obs[slot, lanes], self._act[slot, lanes], self._next_obs[slot, lanes] = obs, act, next_obs
        ready = j >= self.delay
        ended = np.asarray(terminated, bool) | np.asarray(truncated, bool)
        self._taken = np.where(ended, 0, j + 1)
        if not ready.any():
            return []
        if not ready.all():
            raise _lanes_drifted()
        old = (j - self.delay) % (self.delay + 1)
        k = self.state_dim
        return [Row(self._obs[old, lanes].copy(), self._act[old, lanes].copy(), np.asarray(rew, np.float32),
                    self._next_obs[old, lanes].copy(), np.asarray(terminated, bool),
                    np.asarray(truncated, bool), np.asarray(priv)[:, :k].astype(np.float32),
                    np.asarray(next_priv)[:, :k].astype(np.float32))]

    def clear(self) -> None:
        """Forget the pending decisions (a fresh start of every lane's episode, e.g. on resume)."""
        self._taken[:] = 0


class AppliedInputRows:
    """The same rows for delays that change (``delay_model`` episode or step): keyed by the
    decision the actuator actually applies.

    With per-step delays and the newest-packet rule, u_t = a_{j(t)} for the decision j(t) the
    τd-MDP reports (``info["applied_decision"]``; −1 while nothing has arrived), which may hold over
    several steps or skip a decision.  The row of plant step t is

        obs = ẑ_{j(t)},  act = a_{j(t)},  rew = r_t,  next_obs = ẑ_{j(t+1)},  priv = s_t,  next_priv = s_{t+1}

    — the critic learns Q(s_t, u_t) and the target draws a' at the decision applied next, as BPQL's
    β-critic; it is complete one step later, when j(t+1) is known.  At an episode's last step
    j(t+1) does not exist and ẑ_{j(t)+1} stands in (exact for constant delays, where these rows equal
    :class:`AppliedStateRows`').  Steps whose input is idle give no row, and as the lanes share the
    replay rings a step gives a row only when every lane applies some decision (one lane per trial
    in a sweep: nothing is lost).  Decisions older than t − d are never applied, so d + 2 are kept.
    """

    def __init__(self, n_lanes: int, d: int, obs_dim: int, act_dim: int, state_dim: int) -> None:
        self.slots, self.state_dim = int(d) + 2, int(state_dim)
        self._obs = np.zeros((self.slots, n_lanes, obs_dim), np.float32)
        self._act = np.zeros((self.slots, n_lanes, act_dim), np.float32)
        self._next_obs = np.zeros((self.slots, n_lanes, obs_dim), np.float32)
        self._lanes = np.arange(n_lanes)
        self._t = 0
        self._pending: tuple[np.ndarray, ...] | None = None   # step t's (j, rew, term, trunc, priv, next_priv)

    def push(self, obs: np.ndarray, act: np.ndarray, rew: np.ndarray, next_obs: np.ndarray,
             terminated: np.ndarray, truncated: np.ndarray, priv: np.ndarray, next_priv: np.ndarray,
             applied: np.ndarray) -> list[Row]:
        """Record decision t and plant step t (``applied``: j(t) per lane); the rows now complete."""
        slot = self._t % self.slots
        self._obs[slot], self._act[slot], self._next_obs[slot] = obs, act, next_obs
        applied = np.asarray(applied, np.int64)
        live = self._t - applied[applied >= 0]
        if live.size and (live.min() < 0 or live.max() > self.slots - 2):
            raise ValueError(f"applied decisions {applied.tolist()} at step {self._t} are outside "
                             f"[t − d, t] (d = {self.slots - 2})")
        if self._pending is not None and (applied < self._pending[0]).any():
            raise ValueError(f"applied decisions {applied.tolist()} at step {self._t} are older than the "
                             f"last step's {self._pending[0].tolist()} (the newest-packet rule never goes back)")
        rows = []
        if self._pending is not None:   # step t − 1's row: its next decision is j(t)
            rows += self._finish(self._pending, self._obs[applied % self.slots, self._lanes])
        k = self.state_dim
        self._pending = (applied, np.asarray(rew, np.float32), np.asarray(terminated, bool),
                         np.asarray(truncated, bool), np.asarray(priv)[:, :k].astype(np.float32),
                         np.asarray(next_priv)[:, :k].astype(np.float32))
        ended = self._pending[2] | self._pending[3]
        if not ended.any():
            self._t += 1
            return rows
        if not ended.all():
            raise _lanes_drifted()
        rows += self._finish(self._pending, self._next_obs[applied % self.slots, self._lanes])
        self.clear()
        return rows

    def _finish(self, pending: tuple[np.ndarray, ...], next_obs: np.ndarray) -> list[Row]:
        """Step t's row with ``next_obs`` for its next decision; none where some lane's input was
        idle (the rings are shared; once a decision has arrived the next step's is one too)."""
        j, rew, term, trunc, priv, next_priv = pending
        if not (j >= 0).all():
            return []
        s = j % self.slots
        return [Row(self._obs[s, self._lanes].copy(), self._act[s, self._lanes].copy(), rew, next_obs.copy(),
                    term, trunc, priv, next_priv)]

    def clear(self) -> None:
        """Forget the pending decisions (a fresh start of every lane's episode, e.g. on resume)."""
        self._t, self._pending = 0, None
