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
from hypothesis import given, settings, strategies as st
from test_plain_vs_fast import assert_same

import stlc
from stlc.errors import UsageError
from stlc.sac.agent import STATS, SACAgent
from stlc.sac.buffer import FullBatch
from stlc.sac.plain import PlainSAC, sample
from stlc.training.applied_state import AppliedInputRows, AppliedStateRows
from tests.paper_config import paper_config
from tests.reference.delays import latest_index
from tests.short_spec import SHORT_ROBOT_SPEC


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


def random_episodes(gen: np.random.Generator, lengths: list[int], lanes: int, terminate: bool,
                    d: int | None = None) -> list[dict[str, np.ndarray]]:
    """Episodes of made-up decisions (2-dim ẑ, 1-dim a, 3 + 2 privileged entries) ending in a
    termination or a truncation; ``d``: also per-step delays ≤ d and their newest-packet j(t)."""
    out = []
    for L in lengths:
        ep = {"obs": gen.normal(size=(L, lanes, 2)), "act": gen.normal(size=(L, lanes, 1)),
              "rew": gen.normal(size=(L, lanes)), "next_obs": gen.normal(size=(L, lanes, 2)),
              "state": gen.normal(size=(L + 1, lanes, 5)),
              "term": np.zeros((L, lanes), bool), "trunc": np.zeros((L, lanes), bool)}
        if d is not None:
            ep["applied"] = newest_packet(gen.integers(0, d + 1, (L, lanes)))
        (ep["term"] if terminate else ep["trunc"])[L - 1] = True
        out.append(ep)
    return out


def fed(rows: AppliedStateRows | AppliedInputRows, episodes: list[dict[str, np.ndarray]]) -> list[tuple]:
    """Every row the relabeller emits when the episodes are pushed step by step."""
    got = []
    for ep in episodes:
        for t in range(len(ep["act"])):
            applied = ep["applied"][t] if "applied" in ep else None
            got += [tuple(r) for r in rows.push(ep["obs"][t], ep["act"][t], ep["rew"][t], ep["next_obs"][t],
                                                ep["term"][t], ep["trunc"][t], ep["state"][t], ep["state"][t + 1],
                                                applied)]
    return got


def assert_same_rows(got: list[tuple], want: list[tuple]) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want):
        for a, b in zip(g, w):
            np.testing.assert_allclose(np.asarray(a, np.float64), np.asarray(b, np.float64), rtol=1e-6)


@settings(max_examples=60, deadline=None)
@given(D=st.integers(0, 5), lanes=st.integers(1, 3), lengths=st.lists(st.integers(1, 9), min_size=1, max_size=4),
       terminate=st.booleans(), seed=st.integers(0, 10_000))
def test_rows_are_decisions_shifted_to_their_application_step(D: int, lanes: int, lengths: list[int],
                                                             terminate: bool, seed: int) -> None:
    episodes = random_episodes(np.random.default_rng(seed), lengths, lanes, terminate)
    got = fed(AppliedStateRows(lanes, D, 2, 1, state_dim=3), episodes)
    assert_same_rows(got, reference_rows(episodes, D))


def test_lanes_that_drift_apart_are_refused() -> None:
    rows = AppliedStateRows(2, 1, 1, 1, 1)
    z, s, no = np.zeros((2, 1)), np.zeros((2, 3)), np.zeros(2, bool)
    rows.push(z, z, np.zeros(2), z, np.array([True, False]), no, s, s)   # lane 0's episode ended
    with pytest.raises(UsageError, match=r'(?s)start and end its episodes together.*'
                                         r'hint: set critic_input = "observation"'):
        rows.push(z, z, np.zeros(2), z, no, no, s, s)


def reference_input_rows(episodes: list[dict[str, np.ndarray]]) -> list[tuple[np.ndarray, ...]]:
    """Per-step delays, from the definition: plant step t gives a row when every lane applies some
    decision j(t) ≥ 0; next_obs is ẑ_{j(t+1)}, or ẑ_{j(t)+1} at the episode's last step."""
    out = []
    for ep in episodes:
        L, lanes = ep["applied"].shape
        for t in range(L):
            j = ep["applied"][t]
            if (j < 0).any():
                continue
            rows = np.arange(lanes)
            nxt = ep["obs"][ep["applied"][t + 1], rows] if t + 1 < L else ep["next_obs"][j, rows]
            out.append((ep["obs"][j, rows], ep["act"][j, rows], ep["rew"][t], nxt, ep["term"][t], ep["trunc"][t],
                        ep["state"][t][:, :-2], ep["state"][t + 1][:, :-2]))
    return out


def newest_packet(delays: np.ndarray) -> np.ndarray:
    """j(t) per lane of delays ``(L, lanes)``: the delay line's brute-force reference, lane by lane."""
    return np.stack([latest_index(delays[:, i]) for i in range(delays.shape[1])], axis=1)


@settings(max_examples=60, deadline=None)
@given(d=st.integers(0, 5), lanes=st.integers(1, 3), lengths=st.lists(st.integers(1, 12), min_size=1, max_size=3),
       terminate=st.booleans(), seed=st.integers(0, 10_000))
def test_per_step_rows_credit_the_decision_the_actuator_applies(d: int, lanes: int, lengths: list[int],
                                                                terminate: bool, seed: int) -> None:
    episodes = random_episodes(np.random.default_rng(seed), lengths, lanes, terminate, d=d)
    got = fed(AppliedInputRows(lanes, d, 2, 1, state_dim=3), episodes)
    assert_same_rows(got, reference_input_rows(episodes))


@settings(max_examples=30, deadline=None)
@given(D=st.integers(0, 4), L=st.integers(1, 10), seed=st.integers(0, 1000))
def test_with_constant_delays_the_per_step_rows_are_the_fixed_delay_rows(D: int, L: int, seed: int) -> None:
    gen = np.random.default_rng(seed)
    fixed, general = AppliedStateRows(2, D, 2, 1, 3), AppliedInputRows(2, D + 1, 2, 1, 3)
    a, b = [], []
    z = gen.normal(size=(L + 1, 2, 2))           # ẑ_0 … ẑ_L: a step's next_obs is the next step's obs
    for t in range(L):
        args = (z[t], gen.normal(size=(2, 1)), gen.normal(size=2), z[t + 1],
                np.zeros(2, bool), np.full(2, t == L - 1), gen.normal(size=(2, 5)), gen.normal(size=(2, 5)))
        a += fixed.push(*args)
        b += general.push(*args, np.full(2, t - D if t >= D else -1))
    assert len(a) == len(b) == max(L - D, 0)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)


def test_an_applied_decision_outside_the_window_is_refused() -> None:
    rows = AppliedInputRows(1, 2, 1, 1, 1)
    z, s, no = np.zeros((1, 1)), np.zeros((1, 3)), np.zeros(1, bool)
    with pytest.raises(ValueError, match="outside"):
        rows.push(z, z, np.zeros(1), z, no, no, s, s, np.array([1]))     # decision 1 at step 0


SPEC = SHORT_ROBOT_SPEC


def test_per_step_delays_in_the_taud_mdp_credit_the_applied_decision() -> None:
    """The τd-MDP with per-step delays: info["applied_decision"] names the decision whose action the
    plant received, and each row's action is the input applied at the row's plant state."""
    from stlc.env.robot import TwoWheeledRobotBatch
    from stlc.env.vector import TauDMDPVectorEnv

    spec, n = stlc.loads(SPEC), 2
    plant = TwoWheeledRobotBatch(n)
    env = TauDMDPVectorEnv(plant, spec, (0, 2), (0, 3), 2, 3, privileged=True, delay_model="step")
    applied_u: list[np.ndarray] = []
    step = plant.step
    plant.step = lambda u: (applied_u.append(np.array(u, dtype=np.float64)), step(u))[1]  # type: ignore[method-assign]
    obs, info = env.reset(seed=5)
    n_state = len(spec.signals) + int(env.engine.tracker.M)
    rows = AppliedInputRows(n, 5, obs.shape[1], 2, n_state)
    gen, priv, acts, js, emitted = np.random.default_rng(1), info["privileged"], [], [], []
    states = [info["privileged"]]
    for _ in range(env.engine.T):
        a = gen.uniform(env.single_action_space.low, env.single_action_space.high, (n, 2)).astype(np.float32)
        next_obs, r, term, trunc, info = env.step(a)
        acts.append(a)
        js.append(info["applied_decision"])
        states.append(info["privileged"])
        emitted += rows.push(obs, a, r, next_obs, term, trunc, priv, info["privileged"], info["applied_decision"])
        obs, priv = next_obs, info["privileged"]
    js = np.array(js)
    for t in range(env.engine.T):                       # the reported decision is what the plant got
        for i in range(n):
            if js[t, i] >= 0:
                np.testing.assert_allclose(applied_u[t][i], acts[js[t, i]][i], rtol=1e-6)
    steps = [t for t in range(env.engine.T) if (js[t] >= 0).all()]
    assert len(emitted) == len(steps) and len(steps) > env.engine.T - 8
    for t, row in zip(steps, emitted):
        np.testing.assert_allclose(row.act, np.stack([acts[js[t, i]][i] for i in range(n)]))
        np.testing.assert_allclose(row.priv, states[t][:, :n_state])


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
    for _j in range(env.engine.T):
        a = gen.uniform(env.single_action_space.low, env.single_action_space.high, (n, 2)).astype(np.float32)
        next_obs, r, term, trunc, info = env.step(a)
        acts.append(a)
        rewards.append(r)
        states.append(info["privileged"])
        emitted += rows.push(obs, a, r, next_obs, term, trunc, priv, info["privileged"])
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
    cfg = paper_config(hidden=8, gamma=0.9, critic_input="plant")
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
    cfg = paper_config(hidden=6, lr=1e-2, gamma=0.9, tau_soft=0.2, update_order=order, alpha_loss=alpha_loss,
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
    cfg = paper_config(hidden=6, critic_input="plant")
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
        SACAgent(3, 1, -1.0, 1.0, paper_config(hidden=4, critic_input="plant"), priv_dim=2).update(
            FullBatch(*b[:5]))
    with pytest.raises(ValueError, match="needs priv_dim > 0"):
        SACAgent(3, 1, -1.0, 1.0, paper_config(hidden=4, critic_input="plant"))
    with pytest.raises(UsageError, match="two different critics"):
        paper_config(learner="plain").replace(critic_input="plant", critic_privileged=True)
    with pytest.raises(UsageError, match="critic_input must be one of"):
        paper_config().replace(critic_input="state")
