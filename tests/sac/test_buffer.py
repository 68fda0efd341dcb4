"""ReplayBuffer: FIFO ring per seed, per-seed sampling streams, truncation ≠ termination, exact resume."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from stlc.sac.buffer import Batch, ReplayBuffer


def add_steps(buf: ReplayBuffer, start: int, n: int) -> None:
    """Transition t of seed s has obs = 100 s + t everywhere, so rows identify themselves."""
    S = buf.n_seeds
    for t in range(start, start + n):
        base = 100.0 * np.arange(S)[:, None] + t
        buf.add(np.repeat(base, buf.obs_dim, 1), np.repeat(base, buf.act_dim, 1), base[:, 0],
                np.repeat(base + 0.5, buf.obs_dim, 1), np.full(S, t % 3 == 0))


def test_sample_shapes_and_fields() -> None:
    buf = ReplayBuffer(10, obs_dim=3, act_dim=2, n_seeds=2, seed=0)
    add_steps(buf, 0, 4)
    b = buf.sample(7)
    assert isinstance(b, Batch) and len(buf) == 4
    assert b.obs.shape == (2, 7, 3) and b.act.shape == (2, 7, 2) and b.next_obs.shape == (2, 7, 3)
    assert b.rew.shape == (2, 7) and b.done.shape == (2, 7) and b.obs.dtype == torch.float32
    t = b.rew - 100 * torch.arange(2)[:, None]  # the step index of each sampled row
    torch.testing.assert_close(b.obs[..., 0], b.rew)
    torch.testing.assert_close(b.next_obs[..., 0], b.rew + 0.5)
    torch.testing.assert_close(b.done, (t % 3 == 0).float())
    assert torch.all((t >= 0) & (t < 4))


def test_ring_overwrites_oldest() -> None:
    buf = ReplayBuffer(5, obs_dim=1, act_dim=1, n_seeds=1, seed=0)
    add_steps(buf, 0, 12)
    assert len(buf) == 5
    seen = set(buf.sample(500).rew[0].tolist())
    assert seen == {7.0, 8.0, 9.0, 10.0, 11.0}


def test_truncation_is_stored_as_not_done() -> None:
    """The caller passes ``terminated`` only: a time-out row keeps done = 0 and bootstraps."""
    buf = ReplayBuffer(4, obs_dim=1, act_dim=1, n_seeds=1, seed=0)
    truncated_not_terminated = np.array([False])
    buf.add(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1), np.ones((1, 1)), truncated_not_terminated)
    assert torch.all(buf.sample(8).done == 0)


def test_each_seed_samples_as_if_alone() -> None:
    both = ReplayBuffer(50, obs_dim=2, act_dim=1, n_seeds=2, seed=[3, 8])
    alone = ReplayBuffer(50, obs_dim=2, act_dim=1, n_seeds=1, seed=[8])
    add_steps(both, 0, 30)
    add_steps(alone, 0, 30)
    for _ in range(5):
        torch.testing.assert_close(both.sample(16).rew[1] - 100, alone.sample(16).rew[0])


def test_int_seed_means_consecutive_seeds() -> None:
    a = ReplayBuffer(20, 1, 1, n_seeds=2, seed=4)
    b = ReplayBuffer(20, 1, 1, n_seeds=2, seed=[4, 5])
    add_steps(a, 0, 10)
    add_steps(b, 0, 10)
    torch.testing.assert_close(a.sample(8).rew, b.sample(8).rew)
    with pytest.raises(ValueError, match="got 3 seeds for n_seeds = 2"):
        ReplayBuffer(20, 1, 1, n_seeds=2, seed=[1, 2, 3])


def test_state_dict_round_trip_is_exact() -> None:
    buf = ReplayBuffer(8, obs_dim=2, act_dim=1, n_seeds=2, seed=1)
    add_steps(buf, 0, 11)
    buf.sample(4)
    state = buf.state_dict()
    assert all(isinstance(v, np.ndarray) for v in state.values())
    other = ReplayBuffer(8, obs_dim=2, act_dim=1, n_seeds=2, seed=99)
    other.load_state_dict(state)
    add_steps(buf, 11, 3)
    add_steps(other, 11, 3)
    for _ in range(3):
        x, y = buf.sample(5), other.sample(5)
        for f, g in zip(x, y):
            assert torch.equal(f, g)


def test_load_refuses_another_shape() -> None:
    buf = ReplayBuffer(8, obs_dim=2, act_dim=1, n_seeds=2, seed=1)
    add_steps(buf, 0, 3)
    with pytest.raises(ValueError, match="capacity 8 vs 9"):
        ReplayBuffer(9, obs_dim=2, act_dim=1, n_seeds=2).load_state_dict(buf.state_dict())
    with pytest.raises(ValueError, match="lacks"):
        ReplayBuffer(8, obs_dim=2, act_dim=1, n_seeds=2).load_state_dict({})


def test_empty_buffer_refuses_to_sample() -> None:
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(4, 1, 1).sample(2)
