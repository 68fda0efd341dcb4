"""Replay buffer: one preallocated numpy ring per seed, sampled by per-seed generators.

All seeds step in lock-step (one batched environment per seed), so the rings share one
write position; each seed samples its own indices from its own ``numpy`` generator, so
seed s draws the same mini-batches whether trained alone or batched with others.

A transition is stored as one float32 row ``[obs | act | rew | next_obs | terminated]``
so a mini-batch is a single fancy-indexing gather; the :class:`Batch` fields are views
into that one array. Only ``terminated`` is stored: a time-limit truncation is not a
termination, and its transition must still bootstrap from ``next_obs``.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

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

    >>> buf = ReplayBuffer(10, obs_dim=1, act_dim=1, n_seeds=2, seed=0)
    >>> buf.add(np.zeros((2, 1)), np.zeros((2, 1)), np.ones(2), np.ones((2, 1)), np.zeros(2, bool))
    >>> len(buf), buf.sample(4).obs.shape
    (1, torch.Size([2, 4, 1]))
    """

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, n_seeds: int = 1,
                 seed: int | Sequence[int] = 0) -> None:
        if capacity <= 0 or n_seeds <= 0:
            raise ValueError(f"ReplayBuffer: capacity and n_seeds must be > 0, got {capacity}, {n_seeds}")
        self.capacity, self.obs_dim, self.act_dim, self.n_seeds = capacity, obs_dim, act_dim, n_seeds
        d, a = obs_dim, act_dim
        self._obs, self._act, self._rew = slice(0, d), slice(d, d + a), d + a
        self._next, self._done = slice(d + a + 1, 2 * d + a + 1), 2 * d + a + 1
        self._data = np.zeros((n_seeds, capacity, 2 * d + a + 2), dtype=np.float32)
        self._rngs = [np.random.default_rng(s) for s in _seed_list(seed, n_seeds)]
        self._rows = np.arange(n_seeds)[:, None]
        self._pos = 0
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def add(self, obs: np.ndarray, act: np.ndarray, rew: np.ndarray, next_obs: np.ndarray,
            terminated: np.ndarray) -> None:
        """Store one transition per seed: obs ``(S, obs_dim)``, act ``(S, act_dim)``, rew/terminated ``(S,)``."""
        row = self._data[:, self._pos]
        row[:, self._obs] = obs
        row[:, self._act] = act
        row[:, self._rew] = rew
        row[:, self._next] = next_obs
        row[:, self._done] = terminated
        self._pos = (self._pos + 1) % self.capacity
        self._size = min(self._size + 1, self.capacity)

    def sample(self, batch_size: int, device: torch.device | str | None = None) -> Batch:
        """``batch_size`` transitions per seed, uniformly with replacement (seed s uses only its generator)."""
        if self._size == 0:
            raise ValueError("ReplayBuffer.sample: the buffer is empty")
        idx = np.stack([rng.integers(0, self._size, batch_size) for rng in self._rngs])
        rows = self._data[self._rows, idx]  # one gather; the fields are views of it
        fields = (rows[..., self._obs], rows[..., self._act], rows[..., self._rew],
                  rows[..., self._next], rows[..., self._done])
        if device is None or torch.device(device).type == "cpu":
            return Batch(*map(torch.from_numpy, fields))
        t = torch.from_numpy(rows).to(device, non_blocking=True)
        return Batch(t[..., self._obs], t[..., self._act], t[..., self._rew], t[..., self._next], t[..., self._done])

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything needed for an exact resume: stored rows, ring position, sampling RNGs."""
        return {
            "data": self._data[:, : self._size].copy(),
            "pos": np.array(self._pos, dtype=np.int64),
            "size": np.array(self._size, dtype=np.int64),
            "capacity": np.array(self.capacity, dtype=np.int64),
            "rng": np.stack([_pcg_state_to_array(r) for r in self._rngs]),
        }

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
        self._data[:, :size] = d["data"]
        self._pos, self._size = int(d["pos"]), size
        for rng, state in zip(self._rngs, d["rng"]):
            _pcg_state_from_array(rng, state)
