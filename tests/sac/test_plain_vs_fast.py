"""The fast SACAgent equals the plain autograd PlainSAC: parameters, Adam moments, statistics.

Both learners start from the same state (one's state_dict loaded into the other), see the
same batches and the same noise, for every update order and α loss; float64 with
hypothesis-drawn sizes and bounds (tight), float32 at a larger size (~1e-5).
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import example, given, settings, strategies as st

from stlc.config import TrainConfig
from stlc.sac.agent import STATS, SACAgent
from stlc.sac.buffer import Batch
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config

ORDERS = ("joint", "sequential")
ALPHA_LOSSES = ("alpha", "log_alpha")


def random_batch(gen: torch.Generator, S: int, B: int, D: int, low: np.ndarray, high: np.ndarray,
                 dtype: torch.dtype) -> Batch:
    r = lambda *shape: torch.randn(*shape, generator=gen, dtype=dtype)  # noqa: E731
    lo, hi = torch.as_tensor(low, dtype=dtype), torch.as_tensor(high, dtype=dtype)
    act = lo + (hi - lo) * torch.rand(S, B, len(low), generator=gen, dtype=dtype)
    done = (torch.rand(S, B, generator=gen) < 0.3).to(dtype)
    return Batch(r(S, B, D), act, r(S, B), r(S, B, D), done)


def scrambled(agent: SACAgent, gen: torch.Generator) -> dict[str, torch.Tensor]:
    """The agent's state with every weight, target and log α redrawn (targets ≠ critics, α per seed)."""
    state = agent.state_dict()
    for k, v in state.items():
        if not k.startswith(("adam.", "updates")):
            state[k] = torch.empty_like(v).uniform_(-0.8, 0.8, generator=gen)
    return state


def assert_same(fast: SACAgent, plain: PlainSAC, rtol: float, atol: float) -> None:
    a, b = fast.state_dict(), plain.state_dict()
    assert a.keys() == b.keys()
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=rtol, atol=atol, msg=k)


def run_both(D: int, A: int, B: int, H: int, S: int, low: np.ndarray, high: np.ndarray,
             cfg: TrainConfig, dtype: torch.dtype, updates: int, seed: int, given_noise: bool,
             rtol: float, atol: float) -> None:
    seeds = tuple(range(seed, seed + S))
    fast = SACAgent(D, A, low, high, cfg, seeds=seeds, dtype=dtype)
    plain = PlainSAC(D, A, low, high, cfg, seeds=seeds, dtype=dtype)
    gen = torch.Generator().manual_seed(seed)
    fast.load_state_dict(scrambled(fast, gen))
    plain.load_state_dict(fast.state_dict())
    rows = (3 if cfg.update_order == "sequential" else 2) * B
    for _ in range(updates):
        batch = random_batch(gen, S, B, D, low, high, dtype)
        noise = torch.randn(S, rows, A, generator=gen, dtype=dtype) if given_noise else None
        got, want = fast.update(batch, noise=noise), plain.update(batch, noise=noise)
        assert set(got) == set(want) == set(STATS)
        for k in STATS:
            assert got[k].shape == (S,)
            torch.testing.assert_close(got[k], want[k], rtol=rtol, atol=atol, msg=k)
    assert_same(fast, plain, rtol, atol)
    assert int(fast.updates) == int(plain.updates) == updates


@settings(max_examples=25, deadline=None)
@given(D=st.integers(1, 4), A=st.integers(1, 3), B=st.integers(1, 9), H=st.integers(2, 8),
       S=st.sampled_from([1, 3]), order=st.sampled_from(ORDERS), alpha_loss=st.sampled_from(ALPHA_LOSSES),
       seed=st.integers(0, 1000), unit=st.booleans(), given_noise=st.booleans(), data=st.data())
# a pre-tanh action beyond 10 (CI, 2026-12-24): the softplus form failed it
@example(D=4, A=1, B=6, H=3, S=1, order="joint", alpha_loss="alpha", seed=131, unit=True, given_noise=True,
         data=None)
def test_fast_equals_plain_float64(D: int, A: int, B: int, H: int, S: int, order: str, alpha_loss: str,
                                   seed: int, unit: bool, given_noise: bool, data: st.DataObject | None) -> None:
    if unit:
        low, high = -np.ones(A), np.ones(A)
    else:
        assert data is not None
        low = np.array(data.draw(st.lists(st.floats(-3, 2), min_size=A, max_size=A)))
        high = low + np.array(data.draw(st.lists(st.floats(0.1, 4), min_size=A, max_size=A)))
    target_entropy = None if data is None else data.draw(st.sampled_from([None, 0.5]))
    cfg = paper_config(hidden=H, lr=1e-2, gamma=0.9, tau_soft=0.1, update_order=order,
                      alpha_loss=alpha_loss, target_entropy=target_entropy)
    # both learners' log(1 − tanh²u) have exact derivatives (no softplus linear branch past |u| = 10,
    # whose ~e⁻²⁰ error three Adam steps carried to 1.5e-7 on the example above)
    run_both(D, A, B, H, S, low, high, cfg, torch.float64, updates=3, seed=seed, given_noise=given_noise,
             rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("S", [1, 3])
@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("alpha_loss", ALPHA_LOSSES)
def test_fast_equals_plain_float32(S: int, order: str, alpha_loss: str) -> None:
    """Larger networks, non-unit bounds, the default lr, several updates, noise from the generators."""
    cfg = paper_config(hidden=32, update_order=order, alpha_loss=alpha_loss)
    low, high = np.array([-2.0, 0.0]), np.array([1.0, 0.5])
    run_both(5, 2, 16, 32, S, low, high, cfg, torch.float32, updates=6, seed=4, given_noise=False,
             rtol=1e-5, atol=1e-5)


def test_same_seeds_start_equal_and_act_equal() -> None:
    """A fresh PlainSAC and SACAgent of the same seeds hold the same weights and draw the same noise."""
    cfg = paper_config(hidden=8)
    fast = SACAgent(3, 2, [-1.0, 0.0], [1.0, 2.0], cfg, seeds=(4, 5))
    plain = PlainSAC(3, 2, [-1.0, 0.0], [1.0, 2.0], cfg, seeds=(4, 5))
    assert_same(fast, plain, rtol=0, atol=0)
    obs = np.random.default_rng(0).normal(size=(2, 3)).astype(np.float32)
    np.testing.assert_allclose(fast.act(obs), plain.act(obs), rtol=1e-6, atol=1e-6)
    many = np.repeat(obs[:, None], 4, axis=1)
    np.testing.assert_allclose(fast.act(many), plain.act(many), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(fast.act(obs, deterministic=True), plain.act(obs, deterministic=True),
                               rtol=1e-6, atol=1e-6)
    assert torch.equal(fast.rng_state()["generators"], plain.rng_state()["generators"])


def test_noise_of_the_wrong_shape_is_refused() -> None:
    cfg = paper_config(hidden=4, update_order="sequential")
    agent = SACAgent(2, 1, -1.0, 1.0, cfg)
    batch = random_batch(torch.Generator().manual_seed(0), 1, 3, 2, -np.ones(1), np.ones(1), torch.float32)
    with pytest.raises(ValueError, match=r"noise must have shape \(1, 9, 1\)"):
        agent.update(batch, noise=torch.zeros(1, 6, 1))
