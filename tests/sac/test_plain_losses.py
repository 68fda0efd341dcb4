"""PlainSAC's losses against the equations written out in numpy, for both orders and α losses.

Tiny float64 networks with fixed weights and fixed noise. In sequential order the actor
loss is the one at the critic after its step and α's loss uses the third noise block with
the actor after its step (the state after the update holds exactly those parameters).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from stlc.config import TrainConfig
from stlc.sac.buffer import Batch
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config

S, D, A, B, H = 2, 2, 2, 5, 3
LOW, HIGH = np.array([-2.0, 0.0]), np.array([1.0, 0.5])


def np_mlp(x: np.ndarray, state: dict[str, np.ndarray], net: str, idx: tuple[int, ...]) -> np.ndarray:
    h, layer = x, 0
    while f"{net}.w{layer}" in state:
        h = h @ state[f"{net}.w{layer}"][idx].T + state[f"{net}.b{layer}"][idx]
        layer += 1
        if f"{net}.w{layer}" in state:
            h = np.maximum(h, 0.0)
    return h


def np_policy(x: np.ndarray, state: dict, s: int, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """tanh-Gaussian in [−1, 1]^A and its log density, the textbook (naive) formula."""
    out = np_mlp(x, state, "actor", (s,))
    mu, log_std = out[:, :A], np.clip(out[:, A:], -20.0, 2.0)
    a = np.tanh(mu + np.exp(log_std) * eps)
    logp = (-0.5 * eps**2 - 0.5 * math.log(2 * math.pi) - log_std - np.log(1 - a**2)).sum(-1)
    return a, logp


def np_q(state: dict, net: str, s: int, obs: np.ndarray, act: np.ndarray) -> list[np.ndarray]:
    return [np_mlp(np.concatenate([obs, act], 1), state, net, (s, j))[:, 0] for j in (0, 1)]


def expected_stats(before: dict, after: dict, batch: Batch, noise: np.ndarray, cfg: TrainConfig) -> dict:
    sequential = cfg.update_order == "sequential"
    H0 = cfg.resolved_target_entropy(A)
    out: dict[str, list[float]] = {k: [] for k in ("critic_loss", "actor_loss", "alpha_loss", "alpha",
                                                    "entropy", "q")}
    for s in range(S):
        obs, act, rew, nobs, done = (t[s].numpy() for t in batch)
        log_alpha = float(before["log_alpha"][s])
        alpha = math.exp(log_alpha)
        a_next, logp_next = np_policy(nobs, before, s, noise[s, B:2 * B])
        y = rew + cfg.gamma * (1 - done) * (np.minimum(*np_q(before, "critic_target", s, nobs, a_next))
                                            - alpha * logp_next)
        q = np_q(before, "critic", s, obs, (act - (HIGH + LOW) / 2) / ((HIGH - LOW) / 2))
        a_pi, logp_pi = np_policy(obs, before, s, noise[s, :B])
        q_pi = np_q(after if sequential else before, "critic", s, obs, a_pi)
        # α's sample: the actor's own (joint) or a fresh one from the updated actor (sequential)
        logp = np_policy(obs, after, s, noise[s, 2 * B:])[1] if sequential else logp_pi
        gap = np.mean(-logp - H0)
        values = (sum(np.mean((qj - y) ** 2) for qj in q),
                  np.mean(alpha * logp_pi - np.minimum(*q_pi)),
                  (alpha if cfg.alpha_loss == "alpha" else log_alpha) * gap,
                  alpha, -np.mean(logp), (q[0].mean() + q[1].mean()) / 2)
        for k, v in zip(out, values):
            out[k].append(float(v))
    return {k: np.array(v) for k, v in out.items()}


def fixed_case(cfg: TrainConfig) -> tuple[PlainSAC, Batch, torch.Tensor]:
    agent = PlainSAC(D, A, LOW, HIGH, cfg, seeds=(0, 1), dtype=torch.float64)
    rng = np.random.default_rng(3)
    state = agent.state_dict()
    for k, v in state.items():
        if not k.startswith(("adam.", "updates")):
            state[k] = torch.from_numpy(rng.uniform(-1.0, 1.0, v.shape))
    state["log_alpha"] = torch.tensor([0.4, -0.7], dtype=torch.float64)
    agent.load_state_dict(state)
    t = lambda a: torch.from_numpy(np.asarray(a, dtype=np.float64))  # noqa: E731
    batch = Batch(t(rng.normal(size=(S, B, D))), t(rng.uniform(LOW, HIGH, size=(S, B, A))),
                  t(rng.normal(size=(S, B))), t(rng.normal(size=(S, B, D))),
                  t([[0, 1, 0, 0, 1], [1, 0, 0, 0, 0]]))
    return agent, batch, t(rng.normal(size=(S, 3 * B, A)))


@pytest.mark.parametrize("order", ["joint", "sequential"])
@pytest.mark.parametrize("alpha_loss", ["alpha", "log_alpha"])
def test_losses_equal_the_written_out_equations(order: str, alpha_loss: str) -> None:
    cfg = paper_config(hidden=H, gamma=0.9, tau_soft=0.05, lr=1e-2, update_order=order, alpha_loss=alpha_loss)
    agent, batch, noise = fixed_case(cfg)
    before = {k: v.numpy() for k, v in agent.state_dict().items()}
    stats = agent.update(batch, noise=noise if order == "sequential" else noise[:, :2 * B])
    after = {k: v.numpy() for k, v in agent.state_dict().items()}
    want = expected_stats(before, after, batch, noise.numpy(), cfg)
    for k, v in want.items():
        np.testing.assert_allclose(stats[k].numpy(), v, rtol=1e-10, atol=1e-12, err_msg=k)


@pytest.mark.parametrize("order", ["joint", "sequential"])
def test_each_group_takes_one_adam_step_and_the_target_follows(order: str) -> None:
    """First Adam step: Δθ = −lr·g/(|g| + ε), so every parameter with a gradient moves by ≈ lr;
    the target moves by ξ(θ_Q,t+1 − θ⁻); α grows when the entropy is below H_0 (here H_0 = 5)."""
    cfg = paper_config(hidden=H, lr=1e-2, tau_soft=0.05, update_order=order, target_entropy=5.0)
    agent, batch, noise = fixed_case(cfg)
    before = agent.state_dict()
    agent.update(batch, noise=noise if order == "sequential" else noise[:, :2 * B])
    after = agent.state_dict()
    for k in before:
        if k.startswith(("actor.", "critic.")):
            moved = (after[k] - before[k]).abs()
            assert torch.all((moved < 1e-2 + 1e-9) & ((moved > 0.99e-2) | (moved == 0))), k
            assert bool((moved > 0).any()), k  # (dead ReLUs of the tiny nets get no gradient)
        elif k.startswith("critic_target."):
            src = after[k.replace("critic_target.", "critic.", 1)]
            torch.testing.assert_close(after[k], before[k] + 0.05 * (src - before[k]), rtol=1e-12, atol=1e-14)
    torch.testing.assert_close(after["log_alpha"] - before["log_alpha"], torch.full((S,), 1e-2, dtype=torch.float64),
                               rtol=1e-6, atol=0)
    assert float(after["adam.step"]) == 1.0 and int(after["updates"]) == 1


def test_sequential_actor_sees_the_updated_critic() -> None:
    """Same start, same noise: the orders agree on the critic loss and differ on the actor loss."""
    got = {}
    for order in ("joint", "sequential"):
        agent, batch, noise = fixed_case(paper_config(hidden=H, lr=1e-1, update_order=order))
        got[order] = agent.update(batch, noise=noise if order == "sequential" else noise[:, :2 * B])
    torch.testing.assert_close(got["joint"]["critic_loss"], got["sequential"]["critic_loss"])
    assert not torch.allclose(got["joint"]["actor_loss"], got["sequential"]["actor_loss"])
