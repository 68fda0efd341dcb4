"""Replay buffer: one preallocated numpy ring per seed, sampled by per-seed generators.

All seeds step in lock-step (one batched environment per seed), so the rings share one
write position; each seed samples its own indices from its own ``numpy`` generator, so
seed s draws the same mini-batches whether trained alone or batched with others.

A transition is stored as one float32 row ``[obs | act | rew | next_obs | terminated]``
(then ``discount`` with n-step returns, ``priv | next_priv`` with a privileged critic) so a
mini-batch is a single fancy-indexing gather; the :class:`Batch` fields are views into that
one array. Only ``terminated`` is stored: a time-limit truncation is not a termination, and
its transition must still bootstrap from ``next_obs``.

n-step returns (``n_step = n > 1``; Sutton 1988, as in Rainbow and R2D2): row t holds
R = Σ_{i<k} γ^i r_{t+i}, the observation after step t+k−1, ``discount`` γ^k and the
``terminated`` of step t+k−1, with k = n, or fewer where the episode ended (terminated or
truncated) at step t+k−1.  Each row is kept a valid k-step transition at every moment and
extended in place while its window is open (the newest n−1 rows of a lane whose episode
goes on); those are never sampled, so every sampled row has k = n or ends at an episode end.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch


class Batch(NamedTuple):
    """A mini-batch, each field with leading ``(S, B)``: seeds, then samples."""

    obs: torch.Tensor
    act: torch.Tensor
    rew: torch.Tensor
    next_obs: torch.Tensor
    done: torch.Tensor
    """1.0 where the transition terminated (never for a truncation), else 0.0."""


class FullBatch(NamedTuple):
    """A :class:`Batch` with the optional columns (n-step discount, privileged critic inputs);
    what an n-step or privileged buffer samples (a one-step buffer samples a plain Batch)."""

    obs: torch.Tensor
    act: torch.Tensor
    rew: torch.Tensor
    next_obs: torch.Tensor
    done: torch.Tensor
    discount: torch.Tensor | None = None
    """γ^k of each row's k-step return (n-step buffers); None: one step, the learner's own γ."""
    priv: torch.Tensor | None = None
    """Privileged critic input at s (``priv_dim > 0``), else None."""
    next_priv: torch.Tensor | None = None
    """Privileged critic input at s'."""


def _seed_list(seed: int | Sequence[int], n_seeds: int) -> list[int]:
    """An int gives ``seed, seed+1, …`` (matches ``seeds=range(seed, seed+S)``)."""
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(n_seeds)]
    seeds = [int(s) for s in seed]
    if len(seeds) != n_seeds:
        raise ValueError(f"ReplayBuffer: got {len(seeds)} seeds for n_seeds = {n_seeds}")
    return seeds


def _pcg_state_to_array(gen: np.random.Generator) -> np.ndarray:
    st = gen.bit_generator.state
    words = []
    for key in ("state", "inc"):
        v = int(st["state"][key])
        words += [v >> 64, v & (2**64 - 1)]
    words += [int(st["has_uint32"]), int(st["uinteger"])]
    return np.array(words, dtype=np.uint64)


def _pcg_state_from_array(gen: np.random.Generator, a: np.ndarray) -> None:
    w = [int(x) for x in a]
    gen.bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {"state": (w[0] << 64) | w[1], "inc": (w[2] << 64) | w[3]},
        "has_uint32": w[4],
        "uinteger": w[5],
    }


class ReplayBuffer:
    """Fixed-capacity FIFO of transitions for ``n_seeds`` independent runs.

    ``n_step``/``gamma``: store n-step returns (module docstring); ``priv_dim``: also store
    a privileged vector of s and of s' for an asymmetric critic.

    >>> buf = ReplayBuffer(10, obs_dim=1, act_dim=1, n_seeds=2, seed=0)
    >>> buf.add(np.zeros((2, 1)), np.zeros((2, 1)), np.ones(2), np.ones((2, 1)), np.zeros(2, bool))
    >>> len(buf), buf.sample(4).obs.shape
    (1, torch.Size([2, 4, 1]))
    """

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, n_seeds: int = 1,
                 seed: int | Sequence[int] = 0, *, n_step: int = 1, gamma: float = 0.99,
                 priv_dim: int = 0) -> None:
        if capacity <= 0 or n_seeds <= 0:
            raise ValueError(f"ReplayBuffer: capacity and n_seeds must be > 0, got {capacity}, {n_seeds}")
        if n_step < 1 or n_step > capacity:
            raise ValueError(f"ReplayBuffer: n_step must be in [1, capacity = {capacity}], got {n_step}")
        self.capacity, self.obs_dim, self.act_dim, self.n_seeds = capacity, obs_dim, act_dim, n_seeds
        self.n_step, self.gamma, self.priv_dim = int(n_step), float(gamma), int(priv_dim)
        d, a, p = obs_dim, act_dim, self.priv_dim
        self._obs, self._act, self._rew = slice(0, d), slice(d, d + a), d + a
        self._next, self._done = slice(d + a + 1, 2 * d + a + 1), 2 * d + a + 1
        width = 2 * d + a + 2
        self._discount = width if self.n_step > 1 else None
        width += self.n_step > 1
        self._priv, self._next_priv = slice(width, width + p), slice(width + p, width + 2 * p)
        width += 2 * p
        self._data = np.zeros((n_seeds, capacity, width), dtype=np.float32)
        self._rngs = [np.random.default_rng(s) for s in _seed_list(seed, n_seeds)]
        self._rows = np.arange(n_seeds)[:, None]
        self._pos = 0
        self._size = 0
        # open[s, i]: the row added i+1 steps ago still extends its window (n-step only)
        self._open = np.zeros((n_seeds, self.n_step - 1), dtype=bool)
        self._powers = self.gamma ** np.arange(self.n_step + 1)

    def __len__(self) -> int:
        """Rows that can be sampled (with n-step returns: all but the newest n−1)."""
        return max(self._size - (self.n_step - 1), 0)

    def add(self, obs: np.ndarray, act: np.ndarray, rew: np.ndarray, next_obs: np.ndarray,
            terminated: np.ndarray, truncated: np.ndarray | None = None,
            priv: np.ndarray | None = None, next_priv: np.ndarray | None = None) -> None:
        """Store one transition per seed: obs ``(S, obs_dim)``, act ``(S, act_dim)``, rew/terminated ``(S,)``.

        n-step buffers need ``truncated`` (an episode end closes its windows); a privileged
        buffer needs ``priv``/``next_priv`` ``(S, priv_dim)``.
        """
        if self.n_step > 1 and truncated is None:
            raise ValueError("ReplayBuffer.add: an n-step buffer needs truncated= (episode ends)")
        if self.priv_dim and (priv is None or next_priv is None):
            raise ValueError("ReplayBuffer.add: a privileged buffer needs priv= and next_priv=")
        row = self._data[:, self._pos]
        row[:, self._obs] = obs
        row[:, self._act] = act
        row[:, self._rew] = rew
        row[:, self._next] = next_obs
        row[:, self._done] = terminated
        if self.priv_dim:
            row[:, self._priv] = priv
            row[:, self._next_priv] = next_priv
        if self.n_step > 1:
            row[:, self._discount] = self.gamma
            ended = np.asarray(terminated, dtype=bool) | np.asarray(truncated, dtype=bool)
            self._extend(np.asarray(rew, np.float64), next_obs, terminated, next_priv, ended)
        self._pos = (self._pos + 1) % self.capacity
        self._size = min(self._size + 1, self.capacity)

    def _extend(self, rew: np.ndarray, next_obs: np.ndarray, terminated: np.ndarray,
                next_priv: np.ndarray | None, ended: np.ndarray) -> None:
        """Fold step t's reward into the open rows t−1 … t−n+1, then shift the open windows."""
        n, was_open = self.n_step, self._open.copy()
        if was_open.any():
            slots = (self._pos - np.arange(1, n)) % self.capacity
            rows = self._data[:, slots]                          # (S, n−1, width), a copy
            m = was_open[..., None]
            rows[..., self._rew] += np.where(was_open, self._powers[1:n] * rew[:, None], 0.0)
            rows[..., self._next] = np.where(m, np.asarray(next_obs)[:, None], rows[..., self._next])
            rows[..., self._discount] = np.where(was_open, self._powers[2:], rows[..., self._discount])
            rows[..., self._done] = np.where(was_open, np.asarray(terminated)[:, None], rows[..., self._done])
            if self.priv_dim:
                rows[..., self._next_priv] = np.where(m, np.asarray(next_priv)[:, None],
                                                      rows[..., self._next_priv])
            self._data[:, slots] = rows
        self._open[:, 1:] = was_open[:, :-1]                     # the row of age n−1 is now complete
        self._open[:, 0] = True
        self._open[ended] = False

    def sample(self, batch_size: int, device: torch.device | str | None = None) -> Batch | FullBatch:
        """``batch_size`` transitions per seed, uniformly with replacement (seed s uses only its generator)."""
        valid = len(self)
        if valid == 0:
            raise ValueError("ReplayBuffer.sample: the buffer is empty"
                             + (f" (of complete {self.n_step}-step rows)" if self._size else ""))
        if self.n_step == 1:
            idx = np.stack([rng.integers(0, self._size, batch_size) for rng in self._rngs])
        else:   # chronological positions from the oldest row, the newest n−1 left out
            oldest = self._pos if self._size == self.capacity else 0
            idx = (np.stack([rng.integers(0, valid, batch_size) for rng in self._rngs]) + oldest) % self.capacity
        rows = self._data[self._rows, idx]  # one gather; the fields are views of it
        if device is None or torch.device(device).type == "cpu":
            return self._fields(torch.from_numpy(rows))
        return self._fields(torch.from_numpy(rows).to(device, non_blocking=True))

    def _fields(self, t: torch.Tensor) -> Batch | FullBatch:
        base = (t[..., self._obs], t[..., self._act], t[..., self._rew], t[..., self._next],
                t[..., self._done])
        if self._discount is None and not self.priv_dim:
            return Batch(*base)
        extra = [None if self._discount is None else t[..., self._discount],
                 *((t[..., self._priv], t[..., self._next_priv]) if self.priv_dim else (None, None))]
        return FullBatch(*base, *extra)

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything needed for an exact resume: stored rows, ring position, sampling RNGs
        (and the open n-step windows, so even a mid-episode checkpoint resumes exactly)."""
        state = {
            "data": self._data[:, : self._size].copy(),
            "pos": np.array(self._pos, dtype=np.int64),
            "size": np.array(self._size, dtype=np.int64),
            "capacity": np.array(self.capacity, dtype=np.int64),
            "rng": np.stack([_pcg_state_to_array(r) for r in self._rngs]),
        }
        if self.n_step > 1:
            state["open"] = self._open.astype(np.uint8)
        return state

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict`; refuses a buffer of another shape, naming the mismatch."""
        missing = {"data", "pos", "size", "capacity", "rng"} - set(d)
        if missing:
            raise ValueError(f"replay buffer state lacks {sorted(missing)}")
        size, cap = int(d["size"]), int(d["capacity"])
        expected = (self.n_seeds, size, self._data.shape[2])
        if cap != self.capacity or tuple(d["data"].shape) != expected or d["rng"].shape[0] != self.n_seeds:
            raise ValueError(
                f"replay buffer state does not fit: capacity {cap} vs {self.capacity}, "
                f"data {tuple(d['data'].shape)} vs {expected} (seeds, size, row width)")
        if self.n_step > 1:
            if "open" not in d or tuple(d["open"].shape) != self._open.shape:
                raise ValueError(f"replay buffer state lacks the open {self.n_step}-step windows "
                                 f"(saved with another n_step?)")
            self._open[:] = d["open"].astype(bool)
        self._data[:, :size] = d["data"]
        self._pos, self._size = int(d["pos"]), size
        for rng, state in zip(self._rngs, d["rng"]):
            _pcg_state_from_array(rng, state)
