"""SACAgent against independent references: numpy losses, finite differences, torch Adam.

The networks are tiny (hidden 3) with fixed weights and fixed noise, in float64, so the
losses and gradients can be recomputed by hand in numpy and compared tightly.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from stlc.config import TrainConfig
from stlc.sac.agent import STATS, SACAgent
from stlc.sac.buffer import Batch, ReplayBuffer
from tests.paper_config import paper_config

S, D, A, B, H = 2, 2, 1, 5, 3
LOW, HIGH = np.array([-2.0]), np.array([1.0])
CFG = paper_config(hidden=H, gamma=0.9, tau_soft=0.05, lr=1e-2)


@pytest.fixture(autouse=True)
def one_thread():
    """Tiny networks gain nothing from intra-op threads, and on a shared 2-core machine a
    2-thread OpenMP team waiting for a descheduled thread makes every op 10× slower."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def tiny_agent(cfg: TrainConfig = CFG, seeds: tuple[int, ...] = (3, 4)) -> SACAgent:
    """Float64 agent with fixed, deterministic weights and distinct α per seed."""
    agent = SACAgent(D, A, LOW, HIGH, cfg, seeds=seeds, dtype=torch.float64)
    rng = np.random.default_rng(7)
    for _name, view in agent.params.views.items():
        view.copy_(torch.from_numpy(rng.uniform(-1.0, 1.0, view.shape)))
    agent.params["log_alpha"].copy_(torch.tensor([0.3, -0.5][: len(seeds)], dtype=torch.float64))
    for _name, view in agent.target.views.items():
        view.copy_(torch.from_numpy(rng.uniform(-1.0, 1.0, view.shape)))
    return agent


def fixed_batch() -> tuple[Batch, torch.Tensor]:
    rng = np.random.default_rng(11)
    t = lambda a: torch.from_numpy(np.asarray(a, dtype=np.float64))  # noqa: E731
    batch = Batch(obs=t(rng.normal(size=(S, B, D))),
                  act=t(rng.uniform(LOW, HIGH, size=(S, B, A))),
                  rew=t(rng.normal(size=(S, B))),
                  next_obs=t(rng.normal(size=(S, B, D))),
                  done=t([[0, 1, 0, 0, 1], [1, 0, 0, 0, 0]]))
    noise = t(rng.normal(size=(S, 2 * B, A)))
    return batch, noise


# ---------------------------------------------------------------- numpy reference
def np_mlp(x: np.ndarray, p: dict[str, np.ndarray], net: str) -> np.ndarray:
    h, layer = x, 0
    while f"{net}.w{layer}" in p:
        h = h @ p[f"{net}.w{layer}"].T + p[f"{net}.b{layer}"]
        layer += 1
        if f"{net}.w{layer}" in p:
            h = np.maximum(h, 0.0)
    return h


def np_policy(x: np.ndarray, p: dict[str, np.ndarray], eps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Squashed Gaussian in the normalised box: action (tanh) and log π, written naively."""
    out = np_mlp(x, p, "actor")
    mu, log_std = out[:, :A], np.clip(out[:, A:], -20.0, 2.0)
    u = mu + np.exp(log_std) * eps
    a = np.tanh(u)
    logp = (-0.5 * eps**2 - 0.5 * math.log(2 * math.pi) - log_std - np.log(1 - a**2)).sum(-1)
    return a, logp


def seed_params(agent: SACAgent, s: int, member: int | None = None) -> dict[str, np.ndarray]:
    """One seed's (and one critic member's) weights as numpy, names without the member axis."""
    out = {}
    for name, v in {**agent.params.views, **agent.target.views}.items():
        if name == "log_alpha":
            continue
        t = v[s].numpy().copy()
        if name.startswith("critic") and member is not None:
            t = t[member]
        out[name.replace("critic_target", "tcritic")] = t
    return out


def np_losses(P: list[list[dict]], log_alpha: np.ndarray, batch: Batch, noise: np.ndarray,
              cfg: TrainConfig = CFG) -> np.ndarray:
    """(3, S) critic, actor, temperature losses, by the paper's equations, seed by seed."""
    scale, bias = (HIGH - LOW) / 2, (HIGH + LOW) / 2
    H0 = cfg.resolved_target_entropy(A)
    out = np.zeros((3, S))
    for s in range(S):
        obs, act, rew, nobs, done = (np.asarray(t[s]) for t in batch)
        alpha = math.exp(log_alpha[s])
        a_next, logp_next = np_policy(nobs, P[s][0], noise[s, B:])
        q_next = [np_mlp(np.concatenate([nobs, a_next], 1), P[s][j], "tcritic")[:, 0] for j in (0, 1)]
        y = rew + cfg.gamma * (1 - done) * (np.minimum(*q_next) - alpha * logp_next)
        a_norm = (act - bias) / scale
        q = [np_mlp(np.concatenate([obs, a_norm], 1), P[s][j], "critic")[:, 0] for j in (0, 1)]
        out[0, s] = sum(np.mean((qj - y) ** 2) for qj in q)
        a_pi, logp = np_policy(obs, P[s][0], noise[s, :B])
        q_pi = [np_mlp(np.concatenate([obs, a_pi], 1), P[s][j], "critic")[:, 0] for j in (0, 1)]
        out[1, s] = np.mean(alpha * logp - np.minimum(*q_pi))
        out[2, s] = alpha * np.mean(-logp - H0)
    return out


def all_params(agent: SACAgent) -> list[list[dict]]:
    return [[seed_params(agent, s, j) for j in (0, 1)] for s in range(S)]


# ---------------------------------------------------------------- tests
def test_losses_equal_hand_computed_values() -> None:
    agent, (batch, noise) = tiny_agent(), fixed_batch()
    expected = np_losses(all_params(agent), agent.params["log_alpha"].numpy().copy(), batch, noise.numpy())
    stats = agent.update(batch, noise=noise)
    assert set(stats) == set(STATS) and all(v.shape == (S,) for v in stats.values())
    got = np.stack([stats[k].numpy() for k in ("critic_loss", "actor_loss", "alpha_loss")])
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(stats["alpha"].numpy(), np.exp([0.3, -0.5]), rtol=1e-14)


def _fd_grad(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    g = np.zeros_like(x)
    for i in np.ndindex(x.shape):
        old = x[i]
        x[i] = old + h
        fp = f()
        x[i] = old - h
        fm = f()
        x[i] = old
        g[i] = (fp - fm) / (2 * h)
    return g


def test_gradients_match_finite_differences() -> None:
    """∂J_Q/∂θ_Q (target fixed), ∂J_π/∂θ_π (critic fixed), ∂J_α/∂log α = J_α."""
    agent, (batch, noise) = tiny_agent(), fixed_batch()
    P, log_alpha = all_params(agent), agent.params["log_alpha"].numpy().copy()
    agent.update(batch, noise=noise)
    loss = lambda row, s: lambda: np_losses(P, log_alpha, batch, noise.numpy())[row, s]  # noqa: E731
    largest = 0.0
    for s in range(S):
        for name, grad in agent.grads.views.items():
            if name.startswith("actor"):  # np_policy reads the actor from member 0's dict
                fd = _fd_grad(loss(1, s), P[s][0][name])
                np.testing.assert_allclose(grad[s].numpy(), fd, atol=1e-7, err_msg=name)
            elif name.startswith("critic"):
                for j in (0, 1):
                    fd = _fd_grad(loss(0, s), P[s][j][name])
                    np.testing.assert_allclose(grad[s, j].numpy(), fd, atol=1e-7, err_msg=f"{name}[{j}]")
            else:
                continue
            largest = max(largest, float(np.abs(fd).max()))
    assert largest > 1e-2  # the comparison is not between zeros
    j_alpha = np_losses(P, log_alpha, batch, noise.numpy())[2]
    np.testing.assert_allclose(agent.grads["log_alpha"].numpy(), j_alpha, rtol=1e-12)


def test_adam_step_matches_torch_adam_and_target_moves_by_soft_update() -> None:
    agent, (batch, noise) = tiny_agent(), fixed_batch()
    before = agent.params.flat.clone()
    target_before = agent.target.flat.clone()
    agent.update(batch, noise=noise)
    ref = before.clone().requires_grad_(True)
    opt = torch.optim.Adam([ref], lr=CFG.lr, foreach=False)
    ref.grad = agent.grads.flat.clone()
    opt.step()
    torch.testing.assert_close(agent.params.flat, ref.detach(), rtol=1e-12, atol=1e-15)
    xi = CFG.tau_soft
    expected = xi * agent.params.block("critic.") + (1 - xi) * target_before
    torch.testing.assert_close(agent.target.flat, expected, rtol=1e-14, atol=1e-15)
    assert int(agent.updates) == 1 and float(agent.optimizer.step_count) == 1.0


@pytest.mark.parametrize("target_entropy, direction", [(-50.0, -1), (50.0, +1)])
def test_alpha_moves_towards_the_entropy_target(target_entropy: float, direction: int) -> None:
    """Entropy above H_0 → dJ_α/dlog α > 0 → α shrinks; below → α grows."""
    agent = tiny_agent(CFG.replace(target_entropy=target_entropy))
    batch, noise = fixed_batch()
    before = agent.params["log_alpha"].clone()
    agent.update(batch, noise=noise)
    assert torch.all(torch.sign(agent.grads["log_alpha"]) == -direction)
    assert torch.all(torch.sign(agent.params["log_alpha"] - before) == direction)


def test_truncation_bootstraps_termination_does_not() -> None:
    """y = r + γ(1 − d)V(s'): with d = 1 the critic loss no longer depends on the target net."""
    batch, noise = fixed_batch()
    terminated = batch._replace(done=torch.ones(S, B, dtype=torch.float64))
    losses = []
    for b in (batch._replace(done=torch.zeros(S, B, dtype=torch.float64)), terminated):
        for scale in (1.0, 3.0):
            agent = tiny_agent()
            agent.target.flat.mul_(scale)
            losses.append(agent.update(b, noise=noise)["critic_loss"])
    assert not torch.allclose(losses[0], losses[1])  # bootstrapped: target matters
    torch.testing.assert_close(losses[2], losses[3], rtol=0, atol=0)  # terminated: it does not


def test_act_shapes_bounds_and_determinism() -> None:
    agent = SACAgent(4, 2, [-2.0, 0.0], [2.0, 0.5], paper_config(hidden=16), seeds=(0, 1, 2))
    obs = np.random.default_rng(0).normal(size=(3, 4)).astype(np.float32)
    a = agent.act(obs)
    assert a.shape == (3, 2) and np.all(a >= [-2, 0]) and np.all(a <= [2, 0.5])
    np.testing.assert_array_equal(agent.act(obs, deterministic=True), agent.act(obs, deterministic=True))
    many = agent.act(np.repeat(obs[:, None], 5, axis=1), deterministic=True)
    assert many.shape == (3, 5, 2)
    np.testing.assert_allclose(many[:, 2], agent.act(obs, deterministic=True), rtol=1e-6)
    with pytest.raises(ValueError, match="expected obs of shape"):
        agent.act(np.zeros((2, 4)))


def test_bad_action_bounds_are_refused() -> None:
    with pytest.raises(ValueError, match="finite with high > low"):
        SACAgent(2, 1, -np.inf, 1.0, paper_config(hidden=4))


# ---------------------------------------------------------------- seeds and state
def _filled_buffer(seeds: list[int], data_seeds: list[int]) -> ReplayBuffer:
    """A buffer whose ring for seed s holds data generated from ``data_seeds[s]`` alone."""
    buf = ReplayBuffer(500, 3, 2, n_seeds=len(seeds), seed=seeds)
    rngs = [np.random.default_rng(d) for d in data_seeds]
    for _ in range(300):
        rows = [(r.normal(size=3), r.uniform(-1, 2, size=2), r.normal(), r.normal(size=3), r.random() < 0.1)
                for r in rngs]
        buf.add(*(np.stack(col) for col in zip(*rows)))
    return buf


def _train(agent: SACAgent, buf: ReplayBuffer, updates: int, obs: np.ndarray) -> None:
    for _ in range(updates):
        agent.act(obs)  # acting draws from the same per-seed generators as the update
        agent.update(buf.sample(16))


def test_batched_seeds_equal_solo_runs() -> None:
    cfg = paper_config(hidden=32)
    seeds = [5, 9]
    batched = SACAgent(3, 2, [-1, -1], [2, 2], cfg, seeds=seeds)
    obs = np.random.default_rng(0).normal(size=(2, 3)).astype(np.float32)
    _train(batched, _filled_buffer(seeds, seeds), 300, obs)
    for i, seed in enumerate(seeds):
        solo = SACAgent(3, 2, [-1, -1], [2, 2], cfg, seeds=[seed])
        _train(solo, _filled_buffer([seed], [seed]), 300, obs[i:i + 1])
        for name, view in solo.params.views.items():
            torch.testing.assert_close(view[0], batched.params[name][i], rtol=1e-5, atol=1e-5, msg=name)
        torch.testing.assert_close(solo.target.flat.view(1, -1)[0],
                                   _seed_slice(batched.target, i), rtol=1e-5, atol=1e-5)
        assert torch.equal(solo.rng_state()["generators"][0], batched.rng_state()["generators"][i])


def _seed_slice(params, i: int) -> torch.Tensor:
    return torch.cat([v[i].reshape(-1) for v in params.views.values()])


def test_state_dict_round_trip_gives_identical_updates() -> None:
    cfg = paper_config(hidden=16)
    obs = np.zeros((2, 3), np.float32)
    a = SACAgent(3, 2, -1.0, 1.0, cfg, seeds=(1, 2))
    buf = _filled_buffer([1, 2], [1, 2])
    _train(a, buf, 20, obs)
    state, rng, buf_state = a.state_dict(), a.rng_state(), buf.state_dict()
    b = SACAgent(3, 2, -1.0, 1.0, cfg, seeds=(7, 8))  # different init, fully overwritten
    b.load_state_dict(state)
    b.set_rng_state(rng)
    buf_b = _filled_buffer([3, 4], [3, 4])
    buf_b.load_state_dict(buf_state)
    _train(a, buf, 10, obs)
    _train(b, buf_b, 10, obs)
    for k, v in a.state_dict().items():
        assert torch.equal(v, b.state_dict()[k]), k
    assert int(b.updates) == 30


def test_load_state_dict_refuses_a_mismatch() -> None:
    cfg = paper_config(hidden=8)
    state = SACAgent(3, 2, -1.0, 1.0, cfg, seeds=(1, 2)).state_dict()
    with pytest.raises(ValueError, match=r"'actor.w0' has shape \(2, 8, 3\)"):
        SACAgent(3, 2, -1.0, 1.0, cfg, seeds=(1,)).load_state_dict(state)
    del state["log_alpha"]
    with pytest.raises(ValueError, match=r"missing \['log_alpha'\]"):
        SACAgent(3, 2, -1.0, 1.0, cfg, seeds=(1, 2)).load_state_dict(state)


@pytest.mark.parametrize("fused", [True, False])
def test_flat_adam_matches_torch_adam(fused: bool) -> None:
    from stlc.sac.fused import FlatAdam

    p = torch.linspace(-1, 1, 11, dtype=torch.float64)
    ref = p.clone().requires_grad_(True)
    opt, ref_opt = FlatAdam(p, lr=0.01), torch.optim.Adam([ref], lr=0.01, foreach=False)
    opt.fused = opt.fused and fused
    for t in range(5):
        g = torch.sin(torch.arange(11.0, dtype=torch.float64) * (t + 1))
        opt.step(g)
        ref.grad = g.clone()
        ref_opt.step()
    torch.testing.assert_close(p, ref.detach(), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("fused", [True, False])
def test_flat_adam_ranges_step_like_one_step(fused: bool) -> None:
    """tick() then apply() on consecutive ranges (the sequential update) equals one step()."""
    from stlc.sac.fused import FlatAdam

    whole, parts = torch.linspace(-1, 1, 11, dtype=torch.float64), torch.linspace(-1, 1, 11, dtype=torch.float64)
    a, b = FlatAdam(whole, lr=0.01), FlatAdam(parts, lr=0.01)
    a.fused, b.fused = a.fused and fused, b.fused and fused
    for t in range(4):
        g = torch.cos(torch.arange(11.0, dtype=torch.float64) * (t + 2))
        a.step(g)
        b.tick()
        for start, stop in ((0, 4), (4, 10), (10, 11)):
            b.apply(g, start, stop)
    torch.testing.assert_close(parts, whole, rtol=0, atol=1e-15)
    torch.testing.assert_close(b.exp_avg_sq, a.exp_avg_sq, rtol=0, atol=1e-15)
    assert float(b.step_count) == 4.0
