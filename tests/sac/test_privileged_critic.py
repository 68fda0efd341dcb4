"""PlainSAC with a privileged critic: critic input [obs, priv, act], the actor on obs alone.

Checked against a plain learner on the concatenated observation [obs, priv]: with the actor's
extra input weights zero, the two are the same SAC, so every loss and weight must agree.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch

from stlc.sac.agent import SACAgent
from stlc.sac.buffer import Batch, FullBatch, ReplayBuffer
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config

D, P, A, S, B = 3, 2, 2, 2, 8


def batch(gen: torch.Generator) -> FullBatch:
    r = lambda *shape: torch.randn(*shape, generator=gen, dtype=torch.float64)  # noqa: E731
    act = 2 * torch.rand(S, B, A, generator=gen, dtype=torch.float64) - 1
    done = (torch.rand(S, B, generator=gen) < 0.3).double()
    return FullBatch(r(S, B, D), act, r(S, B), r(S, B, D), done, None, r(S, B, P), r(S, B, P))


@pytest.mark.parametrize("order", ["joint", "sequential"])
def test_privileged_critic_equals_a_wide_observation_with_a_blind_actor(order: str) -> None:
    cfg = paper_config(hidden=8, lr=1e-2, gamma=0.9, tau_soft=0.1, update_order=order)
    priv = PlainSAC(D, A, -1.0, 1.0, cfg, seeds=(0, 1), dtype=torch.float64, priv_dim=P)
    wide = PlainSAC(D + P, A, -1.0, 1.0, cfg, seeds=(0, 1), dtype=torch.float64)
    state = priv.state_dict()
    assert state["critic.w0"].shape == (S, 2, 8, D + P + A) and state["actor.w0"].shape == (S, 8, D)
    wide_state = wide.state_dict()
    for k, v in state.items():
        if k.startswith(("actor.w0", "adam.exp_avg.actor.w0", "adam.exp_avg_sq.actor.w0")):
            wide_state[k] = torch.cat([v, torch.zeros(*v.shape[:-1], P, dtype=v.dtype)], dim=-1)
        else:
            wide_state[k] = v
    wide.load_state_dict(wide_state)
    gen = torch.Generator().manual_seed(3)
    for _ in range(3):
        b = batch(gen)
        noise = torch.randn(S, (3 if order == "sequential" else 2) * B, A, generator=gen, dtype=torch.float64)
        got = priv.update(b, noise=noise)
        want = wide.update(Batch(torch.cat([b.obs, b.priv], -1), b.act, b.rew,
                                 torch.cat([b.next_obs, b.next_priv], -1), b.done), noise=noise)
        # sequential: α's fresh sample comes from the actor after its step, where the wide one
        # has started to read the priv columns; the critic side agrees in both orders
        for k in ("critic_loss", "alpha", "q") + (("alpha_loss", "actor_loss") if order == "joint" else ()):
            torch.testing.assert_close(got[k], want[k], rtol=1e-9, atol=1e-12, msg=k)
        # the wide actor's priv columns get gradients (it could use them); the critic's weights agree
        for k, v in priv.state_dict().items():
            if k.startswith(("critic", "adam.exp_avg.critic", "adam.exp_avg_sq.critic")):
                torch.testing.assert_close(v, wide.state_dict()[k], rtol=1e-9, atol=1e-12, msg=k)
        wide_state = wide.state_dict()          # keep the wide actor blind: copy the actor back
        for k, v in priv.state_dict().items():
            if "actor" in k and k.endswith("w0"):
                wide_state[k] = torch.cat([v, torch.zeros(*v.shape[:-1], P, dtype=v.dtype)], dim=-1)
            elif "actor" in k or k == "log_alpha" or k.endswith("log_alpha"):
                wide_state[k] = v
        wide.load_state_dict(wide_state)


def test_the_actor_does_not_see_the_privileged_input() -> None:
    agent = PlainSAC(D, A, -1.0, 1.0, paper_config(hidden=8), seeds=(0, 1), priv_dim=P)
    obs = np.random.default_rng(0).normal(size=(S, D)).astype(np.float32)
    assert agent.act(obs, deterministic=True).shape == (S, A)


def test_batches_must_match_the_critic() -> None:
    gen = torch.Generator().manual_seed(0)
    b = batch(gen)
    with pytest.raises(ValueError, match="takes 2 privileged inputs; the batch has none"):
        PlainSAC(D, A, -1.0, 1.0, paper_config(hidden=4), seeds=(0, 1), priv_dim=P).update(Batch(*b[:5]))
    with pytest.raises(ValueError, match="takes 0 privileged inputs; the batch has some"):
        PlainSAC(D, A, -1.0, 1.0, paper_config(hidden=4), seeds=(0, 1)).update(b)
    with pytest.raises(ValueError, match="plain learner only"):
        SACAgent(D, A, -1.0, 1.0, paper_config(hidden=4), seeds=(0, 1)).update(b)


def test_the_buffer_stores_privileged_vectors_of_s_and_s_next() -> None:
    buf = ReplayBuffer(8, obs_dim=1, act_dim=1, n_seeds=1, priv_dim=2, n_step=2, gamma=0.5)
    z, f = np.zeros((1, 1)), np.array([False])
    p = lambda v: np.full((1, 2), v)  # noqa: E731
    buf.add(z, z, np.ones(1), z, f, truncated=f, priv=p(1.0), next_priv=p(2.0))
    buf.add(z, z, np.ones(1), z, f, truncated=f, priv=p(2.0), next_priv=p(3.0))
    buf.add(z, z, np.ones(1), z, f, truncated=f, priv=p(3.0), next_priv=p(4.0))
    rows = buf.state_dict()["data"][0]        # [obs, act, R, next, done, discount, priv(2), next_priv(2)]
    np.testing.assert_allclose(rows[0, 6:], [1, 1, 3, 3])      # 2-step row: priv of s_t, of s_{t+2}
    np.testing.assert_allclose(rows[1, 6:], [2, 2, 4, 4])
    sampled = buf.sample(5)
    assert sampled.priv.shape == (1, 5, 2) and sampled.next_priv.shape == (1, 5, 2)
    with pytest.raises(ValueError, match="needs priv= and next_priv="):
        buf.add(z, z, np.ones(1), z, f, truncated=f)
