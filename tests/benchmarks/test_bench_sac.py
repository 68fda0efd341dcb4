"""SAC speed on the paper's setting (obs 25, act 2, batch 64, 2×256, 1 update per env step).

(a) a naive eager baseline update, CleanRL-style (two critic modules, torch.optim.Adam ×3,
    autograd, the actor seeing the just-updated critic, ``.item()`` for α);
(b) the stlc update (one seed), same sizes;
(c) env-steps/s of act + buffer add + sample + update on a cheap stand-in env (a linear
    system with the τd-MDP's sizes), for the baseline and for stlc;
(d) the same loop with 8 seeds batched (aggregate env-steps/s = 8 × loop rate).

Run: ``pytest tests/benchmarks/test_bench_sac.py --benchmark-enable --benchmark-only
--benchmark-columns=median,iqr,rounds``; each case runs with 1 and with 2 intra-op threads.
On a shared machine trust the 1-thread numbers: while another process holds a core, a
2-thread OpenMP team spin-waits for its descheduled half and small ops slow down 10–50×
(``OMP_WAIT_POLICY=PASSIVE`` avoids the collapse but costs ~10% when the cores are free).
With benchmarks disabled (the default addopts) each test runs once, as a smoke test.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from torch import nn

from stlc.sac.agent import SACAgent
from stlc.sac.buffer import Batch, FullBatch, ReplayBuffer
from tests.paper_config import paper_config

OBS, ACT, BATCH, HIDDEN = 25, 2, 64, 256
LOOP_STEPS = 100


@pytest.fixture(params=[1, 2], ids=lambda n: f"threads{n}")
def threads(request: pytest.FixtureRequest, benchmark) -> Iterator[int]:
    """Intra-op threads for the test; a smoke run (benchmarks disabled) does only 1."""
    if benchmark.disabled and request.param != 1:
        pytest.skip("smoke run: one thread setting is enough")
    old = torch.get_num_threads()
    torch.set_num_threads(request.param)
    yield request.param
    torch.set_num_threads(old)


# ------------------------------------------------------------------ naive baseline (CleanRL)
class SoftQNetwork(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.fc1, self.fc2, self.fc3 = nn.Linear(OBS + ACT, HIDDEN), nn.Linear(HIDDEN, HIDDEN), nn.Linear(HIDDEN, 1)

    def forward(self, x: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        x = F.relu(self.fc1(torch.cat([x, a], 1)))
        return self.fc3(F.relu(self.fc2(x)))


class Actor(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.fc1, self.fc2 = nn.Linear(OBS, HIDDEN), nn.Linear(HIDDEN, HIDDEN)
        self.fc_mean, self.fc_logstd = nn.Linear(HIDDEN, ACT), nn.Linear(HIDDEN, ACT)

    def get_action(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = F.relu(self.fc2(F.relu(self.fc1(x))))
        mean, log_std = self.fc_mean(x), torch.tanh(self.fc_logstd(x))
        log_std = -5 + 0.5 * (2 - (-5)) * (log_std + 1)
        normal = torch.distributions.Normal(mean, log_std.exp())
        x_t = normal.rsample()
        y_t = torch.tanh(x_t)
        log_prob = normal.log_prob(x_t) - torch.log(1 - y_t.pow(2) + 1e-6)
        return y_t, log_prob.sum(1, keepdim=True)


class NaiveSAC:
    """CleanRL's ``sac_continuous_action.py`` update (policy and target every step)."""

    def __init__(self) -> None:
        torch.manual_seed(0)
        self.actor, self.qf1, self.qf2 = Actor(), SoftQNetwork(), SoftQNetwork()
        self.qf1_target, self.qf2_target = SoftQNetwork(), SoftQNetwork()
        self.qf1_target.load_state_dict(self.qf1.state_dict())
        self.qf2_target.load_state_dict(self.qf2.state_dict())
        self.q_optimizer = torch.optim.Adam(list(self.qf1.parameters()) + list(self.qf2.parameters()), lr=3e-4)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=3e-4)
        self.log_alpha = torch.zeros(1, requires_grad=True)
        self.alpha = 1.0
        self.a_optimizer = torch.optim.Adam([self.log_alpha], lr=3e-4)

    def act(self, obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.actor.get_action(torch.as_tensor(obs, dtype=torch.float32))[0].numpy()

    def update(self, b: Batch) -> None:
        obs, act, rew, next_obs, done = (t[0] for t in b)
        with torch.no_grad():
            next_a, next_logp = self.actor.get_action(next_obs)
            min_next = torch.min(self.qf1_target(next_obs, next_a), self.qf2_target(next_obs, next_a))
            next_q = rew + (1 - done) * 0.99 * (min_next - self.alpha * next_logp).view(-1)
        qf_loss = (F.mse_loss(self.qf1(obs, act).view(-1), next_q)
                   + F.mse_loss(self.qf2(obs, act).view(-1), next_q))
        self.q_optimizer.zero_grad()
        qf_loss.backward()
        self.q_optimizer.step()
        pi, log_pi = self.actor.get_action(obs)
        actor_loss = (self.alpha * log_pi - torch.min(self.qf1(obs, pi), self.qf2(obs, pi))).mean()
        self.actor_optimizer.zero_grad()
        actor_loss.backward()
        self.actor_optimizer.step()
        with torch.no_grad():
            _, log_pi = self.actor.get_action(obs)
        alpha_loss = (-self.log_alpha.exp() * (log_pi + -ACT)).mean()
        self.a_optimizer.zero_grad()
        alpha_loss.backward()
        self.a_optimizer.step()
        self.alpha = self.log_alpha.exp().item()
        for net, target in ((self.qf1, self.qf1_target), (self.qf2, self.qf2_target)):
            for p, tp in zip(net.parameters(), target.parameters()):
                tp.data.copy_(0.01 * p.data + 0.99 * tp.data)


# ------------------------------------------------------------------ stand-in env and loop
class LinearStandIn:
    """S copies of x' = Ax + Bu (stable random A), reward −|x|²/25, 100-step time limit."""

    def __init__(self, n: int, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.A = (0.9 * np.linalg.qr(rng.normal(size=(OBS, OBS)))[0]).astype(np.float32)
        self.B = rng.normal(scale=0.1, size=(ACT, OBS)).astype(np.float32)
        self.x = rng.normal(size=(n, OBS)).astype(np.float32)
        self.t, self.rng = 0, rng

    def step(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        x = self.x @ self.A + u @ self.B
        self.x, self.t = x, self.t + 1
        truncated = self.t % 100 == 0
        return x, -(x * x).mean(1), truncated

    def reset(self) -> np.ndarray:
        self.x = self.rng.normal(size=self.x.shape).astype(np.float32)
        return self.x


def make_loop(act: Callable[[np.ndarray], np.ndarray], update: Callable[[Batch], object],
              S: int, steps: int = LOOP_STEPS) -> Callable[[], None]:
    """``steps`` env steps, each: act, env step, buffer add, sample, one update."""
    env, buf = LinearStandIn(S), ReplayBuffer(10_000, OBS, ACT, n_seeds=S, seed=0)
    no_term = np.zeros(S, dtype=bool)
    state = {"obs": env.reset()}
    for _ in range(BATCH):
        nx, r, _ = env.step(np.zeros((S, ACT), np.float32))
        buf.add(state["obs"], np.zeros((S, ACT)), r, nx, no_term)
        state["obs"] = nx

    def loop() -> None:
        obs = state["obs"]
        for _ in range(steps):
            a = act(obs)
            nx, r, truncated = env.step(a)
            buf.add(obs, a, r, nx, no_term)  # a time-out is not a termination
            obs = env.reset() if truncated else nx
            update(buf.sample(BATCH))
        state["obs"] = obs
    return loop


def fixed_batch(S: int) -> Batch:
    g = torch.Generator().manual_seed(0)
    r = lambda *s: torch.randn(*s, generator=g)  # noqa: E731
    return Batch(r(S, BATCH, OBS), r(S, BATCH, ACT).clamp(-1, 1), r(S, BATCH), r(S, BATCH, OBS),
                 (torch.rand(S, BATCH, generator=g) < 0.05).float())


def loop_steps(benchmark) -> int:
    return 3 if benchmark.disabled else LOOP_STEPS


def report_rate(benchmark, steps: int) -> None:
    if benchmark.stats is not None and benchmark.stats.stats.median > 0:
        benchmark.extra_info["env_steps_per_s"] = round(steps / benchmark.stats.stats.median, 1)


# ------------------------------------------------------------------ benchmarks
def test_a_update_naive_baseline(benchmark, threads: int) -> None:
    sac, batch = NaiveSAC(), fixed_batch(1)
    benchmark.pedantic(sac.update, args=(batch,), rounds=30, iterations=10, warmup_rounds=2)


def test_b_update_stlc(benchmark, threads: int) -> None:
    agent, batch = SACAgent(OBS, ACT, -1.0, 1.0, paper_config(), seeds=(0,)), fixed_batch(1)
    benchmark.pedantic(agent.update, args=(batch,), rounds=30, iterations=10, warmup_rounds=2)


def test_c_env_steps_naive_baseline(benchmark, threads: int) -> None:
    sac = NaiveSAC()
    benchmark.pedantic(make_loop(sac.act, sac.update, 1, loop_steps(benchmark)), rounds=5, warmup_rounds=1)
    report_rate(benchmark, LOOP_STEPS)


def test_c_env_steps_stlc(benchmark, threads: int) -> None:
    agent = SACAgent(OBS, ACT, -1.0, 1.0, paper_config(), seeds=(0,))
    benchmark.pedantic(make_loop(agent.act, agent.update, 1, loop_steps(benchmark)), rounds=5, warmup_rounds=1)
    report_rate(benchmark, LOOP_STEPS)


def test_d_env_steps_stlc_8_seeds(benchmark, threads: int) -> None:
    agent = SACAgent(OBS, ACT, -1.0, 1.0, paper_config(), seeds=range(8))
    benchmark.pedantic(make_loop(agent.act, agent.update, 8, loop_steps(benchmark)), rounds=3, warmup_rounds=1)
    report_rate(benchmark, 8 * LOOP_STEPS)


# ------------------------------------------------------------------ learners × update orders
@pytest.mark.parametrize("n_seeds", [1, 5], ids=lambda n: f"seeds{n}")
@pytest.mark.parametrize("order", ["joint", "sequential"])
@pytest.mark.parametrize("learner", ["fast", "plain"])
def test_e_update_learner_order(benchmark, learner: str, order: str, n_seeds: int) -> None:
    """One update of SACAgent (fast) or PlainSAC (plain), each order, 1 thread, paper sizes."""
    from stlc.sac.plain import PlainSAC

    old = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        make = SACAgent if learner == "fast" else PlainSAC
        agent = make(OBS, ACT, -1.0, 1.0, paper_config(update_order=order), seeds=range(n_seeds))
        batch = fixed_batch(n_seeds)
        rounds = 20 if learner == "fast" else 8
        benchmark.pedantic(agent.update, args=(batch,), rounds=rounds, iterations=5, warmup_rounds=2)
    finally:
        torch.set_num_threads(old)


# ------------------------------------------------------------------ critic inputs
@pytest.mark.parametrize("critic_input", ["observation", "plant"])
@pytest.mark.parametrize("order", ["joint", "sequential"])
def test_f_update_critic_input(benchmark, critic_input: str, order: str) -> None:
    """One fast update with the critic on ẑ (25 inputs) or on the robot's plant state and flags
    (critic_input = "plant": 3 + 2 inputs, BPQL), 1 thread, paper sizes."""
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        plant = critic_input == "plant"
        P = 5 if plant else 0
        cfg = paper_config(update_order=order, critic_input=critic_input)
        agent = SACAgent(OBS, ACT, -1.0, 1.0, cfg, seeds=(0,), priv_dim=P)
        b = fixed_batch(1)
        if plant:
            g = torch.Generator().manual_seed(1)
            b = FullBatch(*b, None, torch.randn(1, BATCH, P, generator=g), torch.randn(1, BATCH, P, generator=g))
        benchmark.pedantic(agent.update, args=(b,), rounds=20, iterations=5, warmup_rounds=2)
    finally:
        torch.set_num_threads(old)


# ------------------------------------------------------------------ subnormal floats
def _kill_units(agent: SACAgent, share: float, gen: torch.Generator) -> None:
    """Make ``share`` of every hidden layer's units dead (bias −1e3: ReLU output and gradients 0)
    with subnormal Adam moments on their weights, as a trained run's dead units have."""
    tiny = torch.finfo(torch.float32).tiny
    opt = agent.optimizer
    for net in ("actor", "critic"):
        for layer in (0, 1):
            b = agent.params[f"{net}.b{layer}"]
            dead = torch.rand(b.shape[-1], generator=gen) < share
            b[..., dead] = -1e3
            for name, index in ((f"{net}.w{layer}", (..., dead, slice(None))), (f"{net}.b{layer}", (..., dead)),
                                (f"{net}.w{layer + 1}", (..., slice(None), dead))):
                start, stop = agent.params.offsets[name]
                shape = agent.params.shapes[name]
                for moments in (opt.exp_avg, opt.exp_avg_sq):
                    view = moments[start:stop].view(shape)
                    view[index] = tiny * (0.1 + 0.9 * torch.rand(view[index].shape, generator=gen))


@pytest.mark.parametrize("flush", [False, True], ids=["gradual_underflow", "flush_denormal"])
def test_g_update_with_dead_units(benchmark, flush: bool) -> None:
    """A sequential update (the authors' preset) with 30 % dead hidden units whose Adam moments are
    subnormal (a 200k-step robot run held 22 % of its floats there: dead units' zero gradients let
    their moments decay through the subnormal range for ~16k updates); flush_denormal (the default)
    against IEEE gradual underflow, 1 thread."""
    from stlc.training.denormals import denormals_flushed

    old_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with denormals_flushed(False):      # built with gradual underflow, so the subnormals stay
            agent = SACAgent(OBS, ACT, -1.0, 1.0, paper_config(update_order="sequential"), seeds=(0,))
            _kill_units(agent, 0.3, torch.Generator().manual_seed(0))
        with denormals_flushed(flush):      # no warm-up: dead units' moments stay subnormal anyway
            benchmark.pedantic(agent.update, args=(fixed_batch(1),), rounds=20, iterations=5, warmup_rounds=0)
    finally:
        torch.set_num_threads(old_threads)
