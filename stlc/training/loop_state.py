"""The trainer's own state, beyond the agent and buffer: counters, RNGs, running stats.

Everything here round-trips through JSON (numpy bit-generator states are dicts of
ints), so a checkpoint's ``meta.json`` carries it and nothing needs pickling.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from stlc.training.env_batch import ACTION_STREAM

# progress.csv column ← candidate keys of SACAgent.update's outputs
LOSS_COLUMNS = {"critic_loss": ("critic_loss", "loss_q", "q_loss", "qf_loss"),
                "actor_loss": ("actor_loss", "loss_pi", "pi_loss", "policy_loss"),
                "alpha": ("alpha",)}


@dataclass
class LoopState:
    """Step and episode counters and the random-action streams of the S seeds."""

    step: int
    episode: list[int]
    action_rngs: list[np.random.Generator]
    wall_time_s: float = 0.0
    best: list[float] | None = None          # [mean success, mean return] of best/
    recent_returns: list[float] = field(default_factory=list)
    last_success: float | None = None

    @classmethod
    def fresh(cls, seeds: Sequence[int]) -> LoopState:
        rngs = [np.random.default_rng([int(s), ACTION_STREAM]) for s in seeds]
        return cls(step=0, episode=[0] * len(seeds), action_rngs=rngs)

    def to_json(self, mid_episode: np.ndarray) -> dict[str, Any]:
        """JSON form; lanes caught mid-episode resume with their next episode."""
        return {"step": self.step,
                "episode": [int(e) + int(m) for e, m in zip(self.episode, mid_episode)],
                "action_rngs": [r.bit_generator.state for r in self.action_rngs],
                "wall_time_s": self.wall_time_s, "best": self.best,
                "recent_returns": self.recent_returns[-100:], "last_success": self.last_success}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> LoopState:
        rngs = []
        for state in data["action_rngs"]:
            gen = np.random.default_rng()
            gen.bit_generator.state = state
            rngs.append(gen)
        return cls(step=int(data["step"]), episode=[int(e) for e in data["episode"]],
                   action_rngs=rngs, wall_time_s=float(data["wall_time_s"]),
                   best=data.get("best"), recent_returns=list(data.get("recent_returns", [])),
                   last_success=data.get("last_success"))


class UpdateStats:
    """Device-side sums and finite flags of ``agent.update`` outputs: no per-step host sync.

    Each update adds its (K, S) stacked outputs to ``sums`` and ANDs ``isfinite`` into
    ``finite``; the host looks only at :meth:`check` and :meth:`columns` time.
    """

    def __init__(self) -> None:
        self.keys: list[str] | None = None
        self.sums: torch.Tensor | None = None
        self.finite: torch.Tensor | None = None
        self.last: torch.Tensor | None = None
        self.count = 0

    def add(self, out: Mapping[str, torch.Tensor]) -> None:
        if self.keys is None:
            self.keys = sorted(out)
        stacked = torch.stack([torch.as_tensor(out[k]).detach().reshape(-1).float()
                               for k in self.keys])
        if self.sums is None:
            self.sums = torch.zeros_like(stacked)
            self.finite = torch.ones_like(stacked, dtype=torch.bool)
        self.sums += stacked
        self.finite &= torch.isfinite(stacked)  # type: ignore[operator]
        self.last = stacked
        self.count += 1

    def first_bad(self) -> tuple[str, int] | None:
        """(key, seed index) of a non-finite output since the last reset, if any (syncs)."""
        if self.finite is None or bool(self.finite.all()):
            return None
        k, s = (int(i) for i in torch.nonzero(~self.finite)[0])
        assert self.keys is not None
        return self.keys[k], s

    def columns(self, n_seeds: int) -> list[dict[str, float]]:
        """Per-seed means since the last reset (α: the latest value), for progress.csv."""
        rows: list[dict[str, float]] = [{} for _ in range(n_seeds)]
        if self.keys is None or self.count == 0 or self.sums is None or self.last is None:
            return [{c: math.nan for c in LOSS_COLUMNS} for _ in rows]
        means = (self.sums / self.count).cpu().numpy()
        last = self.last.cpu().numpy()
        for column, candidates in LOSS_COLUMNS.items():
            key = next((k for k in candidates if k in self.keys), None)
            for s, row in enumerate(rows):
                if key is None:
                    row[column] = math.nan
                else:
                    src = last if column == "alpha" else means
                    row[column] = float(src[self.keys.index(key), s])
        return rows

    def latest_alpha(self) -> float | None:
        if self.keys is None or "alpha" not in self.keys or self.last is None:
            return None
        return float(self.last[self.keys.index("alpha")].mean())

    def reset(self) -> None:
        """Start a new averaging window (after an evaluation); finite flags persist."""
        if self.sums is not None:
            self.sums.zero_()
        self.count = 0

    def to_json(self) -> dict[str, Any]:
        if self.keys is None or self.sums is None or self.last is None:
            return {}
        return {"keys": self.keys, "sums": self.sums.cpu().tolist(),
                "last": self.last.cpu().tolist(), "count": self.count}

    def load_json(self, data: Mapping[str, Any], device: Any) -> None:
        if not data:
            return
        self.keys = list(data["keys"])
        self.sums = torch.tensor(data["sums"], dtype=torch.float32, device=device)
        self.last = torch.tensor(data["last"], dtype=torch.float32, device=device)
        self.finite = torch.ones_like(self.sums, dtype=torch.bool)
        self.count = int(data["count"])
