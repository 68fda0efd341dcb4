"""n-step returns in the replay buffer, against a plain per-row computation, and in both learners.

Row t of a lane must hold R = Σ_{i<k} γ^i r_{t+i}, next_obs and terminated of step t+k−1 and
discount γ^k, with k = n or the steps to the episode's end (terminated or truncated) if sooner.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings, strategies as st

from stlc.sac.agent import STATS, SACAgent
from stlc.sac.buffer import Batch, FullBatch, ReplayBuffer
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config


def episode_data(rng: np.random.Generator, S: int, steps: int, p_end: float) -> dict[str, np.ndarray]:
    """Random rewards and observations; each step of each lane ends its episode with p_end,
    half of the ends terminations, half truncations."""
    ends = rng.random((steps, S)) < p_end
    term = ends & (rng.random((steps, S)) < 0.5)
    return {"obs": rng.normal(size=(steps, S, 2)), "act": rng.uniform(-1, 1, (steps, S, 1)),
            "rew": rng.normal(size=(steps, S)), "next": rng.normal(size=(steps, S, 2)),
            "term": term, "trunc": ends & ~term}


def fill(buf: ReplayBuffer, data: dict[str, np.ndarray], start: int, stop: int) -> None:
    for t in range(start, stop):
        buf.add(data["obs"][t], data["act"][t], data["rew"][t], data["next"][t], data["term"][t],
                truncated=data["trunc"][t])


def hand_row(data: dict[str, np.ndarray], s: int, t: int, n: int, gamma: float) -> tuple:
    """(R, next_obs, discount, done) of lane s's transition t, summed step by step."""
    R, k = 0.0, 0
    while True:
        R += gamma**k * data["rew"][t + k, s]
        k += 1
        last = t + k - 1
        if k == n or data["term"][last, s] or data["trunc"][last, s]:
            return R, data["next"][last, s], gamma**k, float(data["term"][last, s])


def chronological(buf: ReplayBuffer) -> np.ndarray:
    """The stored rows, oldest first, (S, size, width)."""
    state = buf.state_dict()
    data, pos, size = state["data"], int(state["pos"]), int(state["size"])
    return np.roll(data, -pos, axis=1) if size == buf.capacity else data


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 6), S=st.integers(1, 3), steps=st.integers(1, 40), capacity=st.integers(6, 50),
       gamma=st.floats(0.5, 0.999), p_end=st.sampled_from([0.0, 0.1, 0.4]), seed=st.integers(0, 10_000))
def test_stored_rows_equal_the_hand_computation(n: int, S: int, steps: int, capacity: int, gamma: float,
                                                p_end: float, seed: int) -> None:
    data = episode_data(np.random.default_rng(seed), S, steps, p_end)
    buf = ReplayBuffer(capacity, obs_dim=2, act_dim=1, n_seeds=S, n_step=n, gamma=gamma)
    fill(buf, data, 0, steps)
    rows = chronological(buf)
    first = steps - rows.shape[1]                     # older rows were overwritten
    assert len(buf) == max(rows.shape[1] - (n - 1), 0)
    for s in range(S):
        for j in range(len(buf)):                     # the sampleable rows: all but the newest n−1
            t = first + j
            R, nxt, disc, done = hand_row(data, s, t, n, gamma)
            row = rows[s, j]
            np.testing.assert_allclose(row[:2], data["obs"][t, s], rtol=1e-6)
            np.testing.assert_allclose(row[3], R, rtol=1e-5, atol=1e-5)
            np.testing.assert_allclose(row[4:6], nxt, rtol=1e-6)
            assert row[6] == done
            np.testing.assert_allclose(row[7], disc, rtol=1e-6)


def test_sample_gives_complete_rows_only() -> None:
    """obs[0] = t identifies the row: the newest n−1 rows are never drawn, the fields match."""
    n, gamma, steps = 3, 0.9, 12
    data = episode_data(np.random.default_rng(1), 2, steps, 0.2)
    data["obs"][..., 0] = np.arange(steps)[:, None]
    buf = ReplayBuffer(50, obs_dim=2, act_dim=1, n_seeds=2, seed=[0, 1], n_step=n, gamma=gamma)
    fill(buf, data, 0, steps)
    b = buf.sample(400)
    assert b.discount is not None and b.discount.shape == (2, 400)
    assert set(b.obs[..., 0].int().flatten().tolist()) == set(range(steps - n + 1))
    for s in range(2):
        for i in range(0, 400, 37):
            R, nxt, disc, done = hand_row(data, s, int(b.obs[s, i, 0]), n, gamma)
            assert b.rew[s, i].item() == pytest.approx(R, abs=1e-5)
            assert b.discount[s, i].item() == pytest.approx(disc, rel=1e-6)
            assert b.done[s, i].item() == done
            np.testing.assert_allclose(b.next_obs[s, i].numpy(), nxt, rtol=1e-6)


def test_a_truncation_bootstraps_and_a_termination_does_not() -> None:
    buf = ReplayBuffer(10, obs_dim=1, act_dim=1, n_step=4, gamma=0.5)
    z, f, t = np.zeros((1, 1)), np.array([False]), np.array([True])
    buf.add(z, z, np.ones(1), z + 1, f, truncated=f)
    buf.add(z, z, np.ones(1), z + 2, f, truncated=t)       # a time-out after two steps
    buf.add(z, z, np.ones(1), z + 3, t, truncated=f)       # a one-step episode that terminates
    rows = buf.state_dict()["data"][0]
    # [obs, act, R, next, done, discount]
    np.testing.assert_allclose(rows[0], [0, 0, 1.5, 2, 0, 0.25])
    np.testing.assert_allclose(rows[1], [0, 0, 1.0, 2, 0, 0.5])
    np.testing.assert_allclose(rows[2], [0, 0, 1.0, 3, 1, 0.5])


def test_one_step_buffer_is_unchanged() -> None:
    buf = ReplayBuffer(4, obs_dim=2, act_dim=1)
    buf.add(np.zeros((1, 2)), np.zeros((1, 1)), np.ones(1), np.ones((1, 2)), np.zeros(1, bool))
    assert buf.state_dict()["data"].shape == (1, 1, 7) and "open" not in buf.state_dict()
    assert type(buf.sample(3)) is Batch


def test_n_step_needs_the_episode_ends() -> None:
    buf = ReplayBuffer(4, obs_dim=1, act_dim=1, n_step=2)
    with pytest.raises(ValueError, match="truncated="):
        buf.add(np.zeros((1, 1)), np.zeros((1, 1)), np.ones(1), np.ones((1, 1)), np.zeros(1, bool))
    with pytest.raises(ValueError, match="n_step must be in"):
        ReplayBuffer(4, 1, 1, n_step=5)


def test_resume_with_open_windows_is_exact() -> None:
    """A state_dict taken mid-episode (windows open) restores the rows still to be extended."""
    data = episode_data(np.random.default_rng(3), 2, 30, 0.05)
    a = ReplayBuffer(16, obs_dim=2, act_dim=1, n_seeds=2, seed=4, n_step=4, gamma=0.9)
    fill(a, data, 0, 17)
    assert a.state_dict()["open"].any()
    b = ReplayBuffer(16, obs_dim=2, act_dim=1, n_seeds=2, seed=77, n_step=4, gamma=0.9)
    b.load_state_dict(a.state_dict())
    fill(a, data, 17, 30)
    fill(b, data, 17, 30)
    np.testing.assert_array_equal(a.state_dict()["data"], b.state_dict()["data"])
    for f, g in zip(a.sample(9), b.sample(9)):
        assert (f is None and g is None) or torch.equal(f, g)
    with pytest.raises(ValueError, match="open 4-step windows"):
        ReplayBuffer(16, 2, 1, n_seeds=2, n_step=4).load_state_dict(
            {k: v for k, v in a.state_dict().items() if k != "open"})


# ---------------------------------------------------------------- the learners' target
def nstep_batch(gen: torch.Generator, S: int, B: int, D: int, A: int, n: int, gamma: float,
                dtype: torch.dtype) -> FullBatch:
    r = lambda *shape: torch.randn(*shape, generator=gen, dtype=dtype)  # noqa: E731
    k = torch.randint(1, n + 1, (S, B), generator=gen)
    done = (torch.rand(S, B, generator=gen) < 0.3).to(dtype)
    act = 2 * torch.rand(S, B, A, generator=gen, dtype=dtype) - 1
    return FullBatch(r(S, B, D), act, r(S, B), r(S, B, D), done, discount=(gamma ** k).to(dtype))


@pytest.mark.parametrize("order", ["joint", "sequential"])
def test_fast_equals_plain_with_n_step_discounts(order: str) -> None:
    cfg = paper_config(hidden=16, lr=1e-2, gamma=0.9, tau_soft=0.1, update_order=order, n_step=3)
    fast = SACAgent(4, 2, -1.0, 1.0, cfg, seeds=(0, 1), dtype=torch.float64)
    plain = PlainSAC(4, 2, -1.0, 1.0, cfg, seeds=(0, 1), dtype=torch.float64)
    plain.load_state_dict(fast.state_dict())
    gen = torch.Generator().manual_seed(5)
    for _ in range(4):
        batch = nstep_batch(gen, 2, 8, 4, 2, 3, 0.9, torch.float64)
        got, want = fast.update(batch), plain.update(batch)
        for key in STATS:
            torch.testing.assert_close(got[key], want[key], rtol=1e-7, atol=1e-9, msg=key)
    a, b = fast.state_dict(), plain.state_dict()
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=1e-7, atol=1e-9, msg=key)


def test_the_discount_replaces_gamma_in_the_target() -> None:
    """A batch whose discount is γ everywhere trains as the one-step batch; γ² differs."""
    cfg = paper_config(hidden=8, gamma=0.9)
    gen = torch.Generator().manual_seed(2)
    base = nstep_batch(gen, 1, 6, 3, 1, 1, 0.9, torch.float64)._replace(discount=None)
    noise = torch.randn(1, 12, 1, generator=gen, dtype=torch.float64)
    for learner in (SACAgent, PlainSAC):
        one, same, other = (learner(3, 1, -1.0, 1.0, cfg, dtype=torch.float64) for _ in range(3))
        q1 = one.update(base, noise=noise)["critic_loss"]
        q2 = same.update(base._replace(discount=torch.full((1, 6), 0.9, dtype=torch.float64)),
                         noise=noise)["critic_loss"]
        q3 = other.update(base._replace(discount=torch.full((1, 6), 0.81, dtype=torch.float64)),
                          noise=noise)["critic_loss"]
        torch.testing.assert_close(q1, q2, rtol=1e-12, atol=1e-12)
        assert not torch.allclose(q1, q3)
