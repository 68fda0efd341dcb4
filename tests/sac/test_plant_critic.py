"""``critic_input = "plant"`` (BPQL's β-critic): rows relabelled to the step an action is applied,
a critic on [plant state, action], the actor on ẑ.

Checked against plain transcriptions: the relabelled rows against a by-hand index shift over
hypothesis-drawn episodes; in the real τd-MDP, that the stored state is the plant's at the step
where the actuator applies the row's action; the critic loss against its formula; and the fast
learner against the autograd one (float64, both update orders and α losses).
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import stlc
from stlc.config import TrainConfig
from stlc.errors import UsageError
from stlc.sac.agent import STATS, SACAgent
from stlc.sac.buffer import FullBatch
from stlc.sac.plain import PlainSAC, sample
from stlc.training.applied_state import AppliedStateRows
from test_plain_vs_fast import assert_same


# ---------------------------------------------------------------------- the relabelled rows
def reference_rows(episodes: list[dict[str, np.ndarray]], D: int) -> list[tuple[np.ndarray, ...]]:
    """Row of decision k for every k with k + D inside its episode, straight from the definition."""
    out = []
    for ep in episodes:
        L = len(ep["act"])
        for k in range(L - D):
            j = k + D
            out.append((ep["obs"][k], ep["act"][k], ep["rew"][j], ep["next_obs"][k], ep["term"][j],
                        ep["trunc"][j], ep["state"][j][:, :-2], ep["state"][j + 1][:, :-2]))
    return out


@settings(max_examples=60, deadline=None)
@given(D=st.integers(0, 5), lanes=st.integers(1, 3), lengths=st.lists(st.integers(1, 9), min_size=1, max_size=4),
       terminate=st.booleans(), seed=st.integers(0, 10_000))
def test_rows_are_decisions_shifted_to_their_application_step(D: int, lanes: int, lengths: list[int],
                                                             terminate: bool, seed: int) -> None:
    gen = np.random.default_rng(seed)
    n_obs, n_act, n_state = 2, 1, 3
    rows = AppliedStateRows(lanes, D, n_obs, n_act, state_dim=n_state)
    episodes, got = [], []
    for L in lengths:
        ep = {"obs": gen.normal(size=(L, lanes, n_obs)), "act": gen.normal(size=(L, lanes, n_act)),
              "rew": gen.normal(size=(L, lanes)), "next_obs": gen.normal(size=(L, lanes, n_obs)),
              "state": gen.normal(size=(L + 1, lanes, n_state + 2)),
              "term": np.zeros((L, lanes), bool), "trunc": np.zeros((L, lanes), bool)}
        (ep["term"] if terminate else ep["trunc"])[L - 1] = True
        episodes.append(ep)
        for j in range(L):
            row = rows.push(ep["obs"][j], ep["act"][j], ep["rew"][j], ep["next_obs"][j], ep["term"][j],
                            ep["trunc"][j], ep["state"][j], ep["state"][j + 1])
            if row is not None:
                got.append(tuple(row))
    want = reference_rows(episodes, D)
    assert len(got) == len(want)
    for g, w in zip(got, want):
        for a, b in zip(g, w):
            np.testing.assert_allclose(np.asarray(a, np.float64), np.asarray(b, np.float64), rtol=1e-6)


def test_lanes_that_drift_apart_are_refused() -> None:
    rows = AppliedStateRows(2, 1, 1, 1, 1)
    z, s, no = np.zeros((2, 1)), np.zeros((2, 3)), np.zeros(2, bool)
    rows.push(z, z, np.zeros(2), z, np.array([True, False]), no, s, s)   # lane 0's episode ended
    with pytest.raises(UsageError, match="start and end its episodes together"):
        rows.push(z, z, np.zeros(2), z, no, no, s, s)


SPEC = """\
signal x, y, theta
region1 = 3.75 <= x <= 5 and 3.75 <= y <= 5
region2 = 3.75 <= x <= 5 and 1.25 <= y <= 2.5
spec G[0,10] (F[0,2] region1 and F[0,2] region2)
"""


@pytest.mark.parametrize("d_sc, d_ca", [(0, 0), (1, 2), (3, 4)])
def test_the_stored_state_is_the_plants_where_the_action_is_applied(d_sc: int, d_ca: int) -> None:
    """In the τd-MDP itself: the row of decision k holds x_{k+D} (and the flags there), and the
    input the actuator applies at step k + D is a_k; its reward is that of step k + D."""
    from stlc.env.robot import TwoWheeledRobotBatch
    from stlc.env.vector import TauDMDPVectorEnv

    spec, n = stlc.loads(SPEC), 2
    plant = TwoWheeledRobotBatch(n)
    env = TauDMDPVectorEnv(plant, spec, d_sc, d_ca, 5, 5, privileged=True)
    applied: list[np.ndarray] = []
    step = plant.step
    plant.step = lambda u: (applied.append(np.array(u, dtype=np.float64)), step(u))[1]  # type: ignore[method-assign]
    obs, info = env.reset(seed=3)
    D, gen = d_sc + d_ca, np.random.default_rng(0)
    n_state = len(spec.signals) + int(env.engine.tracker.M)
    rows = AppliedStateRows(n, D, obs.shape[1], 2, n_state)
    priv = info["privileged"]
    acts, states, rewards, emitted = [], [priv], [], []
    for j in range(env.engine.T):
        a = gen.uniform(env.single_action_space.low, env.single_action_space.high, (n, 2)).astype(np.float32)
        next_obs, r, term, trunc, info = env.step(a)
        acts.append(a)
        rewards.append(r)
        states.append(info["privileged"])
        row = rows.push(obs, a, r, next_obs, term, trunc, priv, info["privileged"])
        if row is not None:
            emitted.append(row)
        obs, priv = next_obs, info["privileged"]
    T = env.engine.T
    assert len(emitted) == max(T - D, 0)
    x = env.engine.trajectory
    for k, row in enumerate(emitted):
        np.testing.assert_allclose(row.act, acts[k])
        np.testing.assert_allclose(applied[k + D], acts[k], rtol=1e-6)          # u_{k+D} = a_k
        scaled = (x[:, k + D] - env.engine.state.shift) * env.engine.state.inv_scale
        np.testing.assert_allclose(row.priv[:, :3], scaled, rtol=1e-5, atol=1e-6)  # x_{k+D}
        np.testing.assert_allclose(row.priv, states[k + D][:, :n_state])
        np.testing.assert_allclose(row.next_priv, states[k + D + 1][:, :n_state])
        np.testing.assert_allclose(row.rew, rewards[k + D])


# ---------------------------------------------------------------------- the learners
def plant_batch(gen: torch.Generator, S: int, B: int, D: int, P: int, A: int) -> FullBatch:
    r = lambda *shape: torch.randn(*shape, generator=gen, dtype=torch.float64)  # noqa: E731
    act = 2 * torch.rand(S, B, A, generator=gen, dtype=torch.float64) - 1
    done = (torch.rand(S, B, generator=gen) < 0.3).double()
    return FullBatch(r(S, B, D), act, r(S, B), r(S, B, D), done, None, r(S, B, P), r(S, B, P))


def test_the_critic_loss_is_the_formula_on_the_plant_state() -> None:
    """J_Q = Σ_j mean(Q_j([s, a]) − y)², y = r + γ(1 − d)(min_j Q⁻_j([s', a']) − α log π(a'|ẑ')),
    a' drawn from the actor at ẑ' (next_obs): written out with the learner's own modules."""
    D, P, A, B = 4, 3, 2, 6
    cfg = TrainConfig(hidden=8, gamma=0.9, critic_input="plant")
    agent = PlainSAC(D, A, -1.0, 1.0, cfg, seeds=(0,), dtype=torch.float64, priv_dim=P)
    learner = agent.learners[0]
    assert learner.critics[0][0].in_features == P + A              # no ẑ in the critic
    gen = torch.Generator().manual_seed(1)
    b = plant_batch(gen, 1, B, D, P, A)
    noise = torch.randn(1, 2 * B, A, generator=gen, dtype=torch.float64)
    with torch.no_grad():
        a_next, logp_next = sample(learner.actor, b.next_obs[0], noise[0, B:])
        q_next = [net(torch.cat([b.next_priv[0], a_next], -1)).squeeze(-1) for net in learner.targets]
        y = b.rew[0] + 0.9 * (1 - b.done[0]) * (torch.minimum(*q_next) - 1.0 * logp_next)
        q = [net(torch.cat([b.priv[0], b.act[0]], -1)).squeeze(-1) for net in learner.critics]
        want = sum(((qj - y) ** 2).mean() for qj in q)
        a_pi, logp = sample(learner.actor, b.obs[0], noise[0, :B])
        q_pi = [net(torch.cat([b.priv[0], a_pi], -1)).squeeze(-1) for net in learner.critics]
        want_actor = (1.0 * logp - torch.minimum(*q_pi)).mean()
    got = agent.update(b, noise=noise)
    torch.testing.assert_close(got["critic_loss"][0], want, rtol=1e-12, atol=1e-12)
    torch.testing.assert_close(got["actor_loss"][0], want_actor, rtol=1e-12, atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(D=st.integers(1, 5), P=st.integers(1, 4), A=st.integers(1, 3), B=st.integers(1, 8),
       S=st.sampled_from([1, 2]), order=st.sampled_from(["joint", "sequential"]),
       alpha_loss=st.sampled_from(["alpha", "log_alpha"]), seed=st.integers(0, 1000))
def test_fast_equals_plain_with_a_plant_critic(D: int, P: int, A: int, B: int, S: int, order: str,
                                               alpha_loss: str, seed: int) -> None:
    cfg = TrainConfig(hidden=6, lr=1e-2, gamma=0.9, tau_soft=0.2, update_order=order, alpha_loss=alpha_loss,
                      critic_input="plant")
    seeds = tuple(range(seed, seed + S))
    fast = SACAgent(D, A, -1.0, 1.0, cfg, seeds=seeds, dtype=torch.float64, priv_dim=P)
    plain = PlainSAC(D, A, -1.0, 1.0, cfg, seeds=seeds, dtype=torch.float64, priv_dim=P)
    assert fast.state_dict()["critic.w0"].shape == (S, 2, 6, P + A)
    plain.load_state_dict(fast.state_dict())
    gen = torch.Generator().manual_seed(seed)
    rows = (3 if order == "sequential" else 2) * B
    for _ in range(3):
        b = plant_batch(gen, S, B, D, P, A)
        noise = torch.randn(S, rows, A, generator=gen, dtype=torch.float64)
        got, want = fast.update(b, noise=noise), plain.update(b, noise=noise)
        for k in STATS:
            torch.testing.assert_close(got[k], want[k], rtol=1e-9, atol=1e-11, msg=k)
    assert_same(fast, plain, rtol=1e-9, atol=1e-11)


def test_the_critic_ignores_the_agents_observation() -> None:
    """The same batch but for ẑ (obs), which only the actor reads: the critic loss, computed
    before any step, is the same to the last bit — the critic reads s, not ẑ."""
    D, P, A, B = 3, 2, 1, 5
    cfg = TrainConfig(hidden=6, critic_input="plant")
    gen = torch.Generator().manual_seed(0)
    b = plant_batch(gen, 1, B, D, P, A)
    noise = torch.zeros(1, 2 * B, A, dtype=torch.float64)
    losses = []
    for obs in (b.obs, b.obs + 5.0):
        agent = PlainSAC(D, A, -1.0, 1.0, cfg, seeds=(0,), dtype=torch.float64, priv_dim=P)
        losses.append(agent.update(b._replace(obs=obs), noise=noise)["critic_loss"])
    torch.testing.assert_close(losses[0], losses[1], rtol=0, atol=0)


def test_mismatched_batches_and_configs_are_refused() -> None:
    gen = torch.Generator().manual_seed(0)
    b = plant_batch(gen, 1, 4, 3, 2, 1)
    with pytest.raises(ValueError, match="needs batches with priv"):
        SACAgent(3, 1, -1.0, 1.0, TrainConfig(hidden=4, critic_input="plant"), priv_dim=2).update(
            FullBatch(*b[:5]))
    with pytest.raises(ValueError, match="needs priv_dim > 0"):
        SACAgent(3, 1, -1.0, 1.0, TrainConfig(hidden=4, critic_input="plant"))
    with pytest.raises(UsageError, match="needs constant delays"):
        TrainConfig(critic_input="plant").replace(delay_model="step")
    with pytest.raises(UsageError, match="two different critics"):
        TrainConfig(learner="plain").replace(critic_input="plant", critic_privileged=True)
    with pytest.raises(UsageError, match="critic_input must be one of"):
        TrainConfig().replace(critic_input="state")
