"""SAC learns an easy task: a 1-D integrator reaching the band |x − 1| < 0.1.

x' = clip(x + 0.1u, −2, 2), u ∈ [−1, 1], reward −|x' − 1|, 50-step episodes ended by
truncation (stored as not terminated). Two seeds train batched; each must learn.
About 6–10 s on 2 CPU cores.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch

from stlc.sac.agent import SACAgent
from stlc.sac.buffer import ReplayBuffer
from tests.paper_config import paper_config

T = 50
STEPS, WARMUP, LEARNING_STARTS = 3000, 500, 256


def rollout(agent: SACAgent, n: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Mean return and success rate per seed of the deterministic policy from n fixed starts."""
    x = np.tile(np.linspace(-1.0, 0.5, n), (agent.n_seeds, 1))[..., None].astype(np.float32)
    ret = np.zeros((agent.n_seeds, n))
    for _ in range(T):
        x = np.clip(x + 0.1 * agent.act(x, deterministic=True), -2.0, 2.0)
        ret -= np.abs(x[..., 0] - 1.0)
    return ret.mean(1), (np.abs(x[..., 0] - 1.0) < 0.1).mean(1)


@pytest.fixture
def one_thread():
    """Tiny networks gain nothing from intra-op threads, and on a shared 2-core machine a
    spinning OpenMP team waiting for a descheduled thread makes each op 10× slower."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def test_sac_learns_to_reach_the_band(one_thread: None) -> None:
    torch.manual_seed(0)
    S = 2
    agent = SACAgent(1, 1, -1.0, 1.0, paper_config(hidden=64), seeds=(10, 11))
    buf = ReplayBuffer(10_000, 1, 1, n_seeds=S, seed=(10, 11))
    before, _ = rollout(agent)
    rng = np.random.default_rng(0)
    x, k = rng.uniform(-1.0, 0.5, (S, 1)).astype(np.float32), 0
    for step in range(STEPS):
        u = rng.uniform(-1.0, 1.0, (S, 1)).astype(np.float32) if step < WARMUP else agent.act(x)
        nx = np.clip(x + 0.1 * u, -2.0, 2.0)
        k += 1
        buf.add(x, u, -np.abs(nx[:, 0] - 1.0), nx, np.zeros(S, bool))  # time-outs never terminate
        x = nx
        if k == T:
            x, k = rng.uniform(-1.0, 0.5, (S, 1)).astype(np.float32), 0
        if step >= LEARNING_STARTS:
            stats = agent.update(buf.sample(64))
    after, success = rollout(agent)
    assert torch.isfinite(torch.stack(list(stats.values()))).all()
    assert np.all(after > before + 20.0), (before, after)
    assert np.all(after > -20.0), after  # optimal ≈ −10; the untrained policy ≈ −50 … −90
    assert success.mean() >= 0.5, success
