"""Small stand-ins for the trainer's tests: a 1-D integrator episode env and a toy agent.

They follow the real interfaces (gymnasium env ending ``truncated`` with ``is_success``
and ``robustness``; ``SACAgent``'s act/update/state_dict/rng_state), are deterministic
given their seeds, and cost microseconds, so the loop's bookkeeping can be tested
exactly and quickly.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
import torch
from gymnasium import spaces


class BandEnv(gymnasium.Env):
    """x' = x + 0.1·a + noise for T steps; success if x ends in [0.8, 1.0]."""

    def __init__(self, horizon: int = 10) -> None:
        self.T = horizon
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.x, self.k = 0.0, 0

    def _obs(self) -> np.ndarray:
        return np.array([self.x, self.k / self.T], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.x, self.k = float(self.np_random.uniform(-0.5, 0.5)), 0
        return self._obs(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.x += 0.1 * float(np.clip(action, -1, 1)[0]) + 0.01 * float(self.np_random.normal())
        self.k += 1
        rho = min(self.x - 0.8, 1.0 - self.x)
        info: dict[str, Any] = {}
        done = self.k >= self.T
        if done:
            info = {"is_success": rho >= 0, "robustness": rho}
        return self._obs(), float(rho >= 0), False, done, info


class FakeAgent:
    """A linear tanh policy per seed whose 'update' is a deterministic function of the batch.

    ``nan_at``: the update with this index returns a NaN critic loss (divergence test).
    """

    def __init__(self, obs_dim: int, act_dim: int, low: Any, high: Any, config: Any,
                 seeds: Sequence[int] = (0,), device: str = "cpu", nan_at: int | None = None) -> None:
        self.n_seeds = len(seeds)
        self.w = torch.zeros(self.n_seeds, obs_dim, act_dim)
        self.log_alpha = torch.zeros(self.n_seeds)
        self.gens = [torch.Generator().manual_seed(int(s)) for s in seeds]
        self.n_updates = torch.zeros((), dtype=torch.int64)
        self.nan_at = nan_at

    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        o = torch.as_tensor(np.asarray(obs), dtype=torch.float32)
        mean = torch.tanh(torch.einsum("s...d,sda->s...a", o, self.w))
        if deterministic:
            return mean.numpy()
        noise = torch.stack([torch.randn(mean.shape[1:], generator=g) for g in self.gens])
        return torch.clamp(mean + 0.3 * noise, -1, 1).numpy()

    def update(self, batch: Any) -> dict[str, torch.Tensor]:
        target = (batch.rew[..., None] * batch.act).mean(1)             # (S, A)
        self.w += 0.05 * torch.einsum("sbd,sa->sda", batch.obs, target) / batch.obs.shape[1]
        self.log_alpha -= 0.01 * batch.rew.mean(1)
        self.n_updates += 1
        critic = (batch.rew - batch.done).pow(2).mean(1)
        if self.nan_at is not None and int(self.n_updates) == self.nan_at:
            critic = critic * float("nan")
        return {"critic_loss": critic, "actor_loss": -batch.rew.mean(1),
                "alpha": self.log_alpha.exp()}

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {"w": self.w.clone(), "log_alpha": self.log_alpha.clone(),
                "n_updates": self.n_updates.clone()}

    def load_state_dict(self, d: dict[str, torch.Tensor]) -> None:
        self.w.copy_(d["w"])
        self.log_alpha.copy_(d["log_alpha"])
        self.n_updates.copy_(d["n_updates"])

    def rng_state(self) -> dict[str, torch.Tensor]:
        return {f"gen{i}": g.get_state() for i, g in enumerate(self.gens)}

    def set_rng_state(self, d: dict[str, torch.Tensor]) -> None:
        for i, g in enumerate(self.gens):
            g.set_state(d[f"gen{i}"])
