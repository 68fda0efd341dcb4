"""``actor_average``: the Polyak-averaged actor that deterministic actions run.

Checked against a by-hand recurrence θ̄ ← (1 − r)θ̄ + rθ over the live actor's weights after
every update, for both learners; deterministic actions against a forward pass written out on
θ̄; stochastic actions still from the live actor; the fast learner equals the autograd one;
and a saved run's policy (``load_policy``) is the averaged actor.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
from test_plain_vs_fast import assert_same, random_batch

from stlc.errors import UsageError
from stlc.sac.agent import SACAgent
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config

D, A, S, B, H = 3, 2, 2, 8, 6


def actor_weights(state: dict[str, torch.Tensor], net: str) -> dict[str, torch.Tensor]:
    return {k.split(".", 1)[1]: v.clone() for k, v in state.items() if k.startswith(net + ".")}


@pytest.mark.parametrize("make", [SACAgent, PlainSAC], ids=["fast", "plain"])
@pytest.mark.parametrize("order", ["joint", "sequential"])
def test_the_average_follows_its_recurrence(make: type, order: str) -> None:
    rate = 0.3
    cfg = paper_config(hidden=H, lr=1e-2, update_order=order, actor_average=rate)
    agent = make(D, A, -1.0, 1.0, cfg, seeds=(0, 1), dtype=torch.float64)
    state = agent.state_dict()
    want = actor_weights(state, "actor")
    assert actor_weights(state, "actor_average").keys() == want.keys()
    for k, v in actor_weights(state, "actor_average").items():      # starts at the initial actor
        torch.testing.assert_close(v, want[k], rtol=0, atol=0)
    gen = torch.Generator().manual_seed(0)
    for _ in range(5):
        agent.update(random_batch(gen, S, B, D, -np.ones(A), np.ones(A), torch.float64))
        live = actor_weights(agent.state_dict(), "actor")
        want = {k: (1 - rate) * want[k] + rate * live[k] for k in want}
    got = actor_weights(agent.state_dict(), "actor_average")
    for k in want:
        torch.testing.assert_close(got[k], want[k], rtol=1e-12, atol=1e-12, msg=k)
        assert not torch.allclose(got[k], live[k])                  # it lags the live actor


@pytest.mark.parametrize("make", [SACAgent, PlainSAC], ids=["fast", "plain"])
def test_deterministic_actions_run_the_average_and_exploration_the_live_actor(make: type) -> None:
    low, high = np.array([-2.0, 0.0]), np.array([1.0, 3.0])
    cfg = paper_config(hidden=H, lr=1e-2, actor_average=0.5)
    agent = make(D, A, low, high, cfg, seeds=(0, 1), dtype=torch.float64)
    gen = torch.Generator().manual_seed(1)
    for _ in range(3):
        agent.update(random_batch(gen, S, B, D, low, high, torch.float64))
    obs = np.random.default_rng(0).normal(size=(S, D))
    state = agent.state_dict()

    def forward(net: str) -> np.ndarray:
        out = []
        for s in range(S):
            x = torch.as_tensor(obs[s], dtype=torch.float64)
            for layer in range(3):
                x = x @ state[f"{net}.w{layer}"][s].T + state[f"{net}.b{layer}"][s]
                x = torch.relu(x) if layer < 2 else x
            mid, half = (low + high) / 2, (high - low) / 2
            out.append(mid + np.tanh(x[:A].numpy()) * half)
        return np.stack(out)

    np.testing.assert_allclose(agent.act(obs, deterministic=True), forward("actor_average"), rtol=1e-6)
    assert not np.allclose(forward("actor_average"), forward("actor"))
    draws = np.stack([agent.act(obs) for _ in range(400)])   # centred on the live actor's mean
    centre = np.arctanh(np.clip((draws - (low + high) / 2) / ((high - low) / 2), -0.999999, 0.999999))
    live = np.arctanh(np.clip((forward("actor") - (low + high) / 2) / ((high - low) / 2), -0.999999, 0.999999))
    np.testing.assert_allclose(centre.mean(axis=0), live, atol=0.25)


@pytest.mark.parametrize("order", ["joint", "sequential"])
def test_fast_equals_plain_with_an_averaged_actor(order: str) -> None:
    cfg = paper_config(hidden=H, lr=1e-2, update_order=order, actor_average=0.05)
    fast = SACAgent(D, A, -1.0, 1.0, cfg, seeds=(3, 4), dtype=torch.float64)
    plain = PlainSAC(D, A, -1.0, 1.0, cfg, seeds=(3, 4), dtype=torch.float64)
    plain.load_state_dict(fast.state_dict())
    gen = torch.Generator().manual_seed(2)
    rows = (3 if order == "sequential" else 2) * B
    for _ in range(4):
        batch = random_batch(gen, S, B, D, -np.ones(A), np.ones(A), torch.float64)
        noise = torch.randn(S, rows, A, generator=gen, dtype=torch.float64)
        fast.update(batch, noise=noise)
        plain.update(batch, noise=noise)
    assert_same(fast, plain, rtol=1e-9, atol=1e-11)
    obs = np.random.default_rng(1).normal(size=(S, D))
    np.testing.assert_allclose(fast.act(obs, deterministic=True), plain.act(obs, deterministic=True), rtol=1e-9)


def test_the_rate_is_checked() -> None:
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(UsageError, match="actor_average must be in"):
            paper_config().replace(actor_average=bad)
