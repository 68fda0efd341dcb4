"""``policy_delay = d``: the critics step on every update, the actor, α and the averaged actor on
every d-th (TD3's count: updates d, 2d, …), all Adam groups at one step count (the update count).

Checked against the undelayed sequential update itself: from the same state, batch and noise, a
policy turn equals an ordinary update, and a critic-only turn equals an ordinary update's critic
step, targets and critic Adam moments while the actor, log α, the average and their moments stay
bit for bit; for both learners; the fast learner equals the autograd one over generated sizes;
the statistics of a critic-only update are the last actor step's; a joint update refuses it.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings, strategies as st
from test_plain_vs_fast import assert_same, random_batch, scrambled

from stlc.config import validate
from stlc.errors import UsageError
from stlc.sac.agent import SACAgent
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config

D, A, S, B, H = 3, 2, 2, 8, 6
POLICY = ("actor.", "actor_average.", "log_alpha", "adam.exp_avg.actor.", "adam.exp_avg_sq.actor.",
          "adam.exp_avg.log_alpha", "adam.exp_avg_sq.log_alpha")


def config(delay: int, **changes):
    return paper_config(hidden=H, lr=1e-2, update_order="sequential", alpha_loss="log_alpha",
                        actor_average=0.3, policy_delay=delay, **changes)


def undelayed_from(agent, make: type):
    """An undelayed agent in ``agent``'s state (without the delayed one's own statistics)."""
    plain = make(D, A, -1.0, 1.0, config(1), seeds=(0, 1), dtype=torch.float64)
    plain.load_state_dict({k: v for k, v in agent.state_dict().items() if k != "policy_stats"})
    return plain


def is_policy(name: str) -> bool:
    return name.startswith(POLICY)


@pytest.mark.parametrize("make", [SACAgent, PlainSAC], ids=["fast", "plain"])
@pytest.mark.parametrize("delay", [2, 3])
def test_each_update_is_an_ordinary_one_or_its_critic_step_alone(make: type, delay: int) -> None:
    agent = make(D, A, -1.0, 1.0, config(delay), seeds=(0, 1), dtype=torch.float64)
    gen = torch.Generator().manual_seed(delay)
    turns = []
    for u in range(2 * delay + 1):
        reference = undelayed_from(agent, make)
        before = agent.state_dict()
        batch = random_batch(gen, S, B, D, -np.ones(A), np.ones(A), torch.float64)
        noise = torch.randn(S, 3 * B, A, generator=gen, dtype=torch.float64)
        got, want = agent.update(batch, noise=noise), reference.update(batch, noise=noise)
        after, ordinary = agent.state_dict(), reference.state_dict()
        policy_turn = (u + 1) % delay == 0
        turns.append(policy_turn)
        for k in ordinary:
            expected = before[k] if is_policy(k) and not policy_turn else ordinary[k]
            torch.testing.assert_close(after[k], expected, rtol=1e-12, atol=1e-12, msg=f"update {u}: {k}")
        for k in ("critic_loss", "alpha", "q"):
            torch.testing.assert_close(got[k], want[k], rtol=1e-12, atol=1e-12)
        if policy_turn:
            last = {k: want[k] for k in ("actor_loss", "alpha_loss", "entropy")}
        for k in ("actor_loss", "alpha_loss", "entropy"):   # a critic-only update: the last actor step's
            expected = want[k] if policy_turn else last[k] if u >= delay else torch.zeros(S, dtype=torch.float64)
            torch.testing.assert_close(got[k], expected, rtol=1e-12, atol=1e-12, msg=f"update {u}: {k}")
    assert turns == [(u + 1) % delay == 0 for u in range(2 * delay + 1)] and sum(turns) == 2
    assert float(agent.state_dict()["adam.step"]) == 2 * delay + 1   # one count: every update


@settings(max_examples=20, deadline=None)
@given(D_=st.integers(1, 4), A_=st.integers(1, 3), B_=st.integers(1, 9), H_=st.integers(2, 8),
       S_=st.sampled_from([1, 3]), delay=st.integers(2, 4), updates=st.integers(1, 7),
       seed=st.integers(0, 1000), plant=st.booleans())
def test_fast_equals_plain(D_: int, A_: int, B_: int, H_: int, S_: int, delay: int, updates: int,
                           seed: int, plant: bool) -> None:
    from stlc.sac.buffer import FullBatch

    cfg = paper_config(hidden=H_, lr=1e-2, gamma=0.9, tau_soft=0.1, update_order="sequential",
                       actor_average=0.2, policy_delay=delay,
                       critic_input="plant" if plant else "observation")
    P = 2 if plant else 0
    seeds = tuple(range(seed, seed + S_))
    fast = SACAgent(D_, A_, -1.0, 1.0, cfg, seeds=seeds, dtype=torch.float64, priv_dim=P)
    plain = PlainSAC(D_, A_, -1.0, 1.0, cfg, seeds=seeds, dtype=torch.float64, priv_dim=P)
    gen = torch.Generator().manual_seed(seed)
    fast.load_state_dict(scrambled(fast, gen))
    plain.load_state_dict(fast.state_dict())
    for _ in range(updates):
        batch = random_batch(gen, S_, B_, D_, -np.ones(A_), np.ones(A_), torch.float64)
        if plant:
            priv = torch.randn(2, S_, B_, P, generator=gen, dtype=torch.float64)
            batch = FullBatch(*batch, None, priv[0], priv[1])
        got, want = fast.update(batch), plain.update(batch)
        for k in got:
            torch.testing.assert_close(got[k], want[k], rtol=1e-7, atol=1e-9, msg=k)
    assert_same(fast, plain, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("make", [SACAgent, PlainSAC], ids=["fast", "plain"])
def test_the_state_carries_the_last_actor_statistics(make: type) -> None:
    """A resumed run's first critic-only update reports what an uninterrupted one does."""
    gen = torch.Generator().manual_seed(3)
    agent = make(D, A, -1.0, 1.0, config(2), seeds=(0, 1), dtype=torch.float64)
    for _ in range(2):
        agent.update(random_batch(gen, S, B, D, -np.ones(A), np.ones(A), torch.float64))
    copy = make(D, A, -1.0, 1.0, config(2), seeds=(0, 1), dtype=torch.float64)
    copy.load_state_dict(agent.state_dict())
    batch = random_batch(gen, S, B, D, -np.ones(A), np.ones(A), torch.float64)
    noise = torch.randn(S, 3 * B, A, generator=gen, dtype=torch.float64)
    got, want = copy.update(batch, noise=noise), agent.update(batch, noise=noise)
    for k in want:
        torch.testing.assert_close(got[k], want[k], rtol=0, atol=0, msg=k)
    assert not torch.equal(want["actor_loss"], torch.zeros(S, dtype=torch.float64))


def test_a_joint_update_refuses_a_policy_delay() -> None:
    with pytest.raises(UsageError, match="policy_delay = 2 needs update_order = \"sequential\""):
        validate(paper_config(policy_delay=2))
    with pytest.raises(UsageError, match="policy_delay must be > 0"):
        validate(paper_config(policy_delay=0, update_order="sequential"))
    with pytest.raises(ValueError, match="policy_delay > 1 needs"):
        SACAgent(D, A, -1.0, 1.0, paper_config(policy_delay=2), seeds=(0,))
