"""``critic_layernorm`` on PlainSAC: Linear–LayerNorm–ReLU critics, against the formula written out."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from stlc.sac.agent import SACAgent
from stlc.sac.buffer import Batch
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config

CFG = paper_config(hidden=6, critic_layernorm=True, lr=1e-2)


def layer_norm(h: torch.Tensor, w: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    mean = h.mean(-1, keepdim=True)
    var = ((h - mean) ** 2).mean(-1, keepdim=True)
    return (h - mean) / torch.sqrt(var + 1e-5) * w + b


def batch(seed: int, S: int = 2, B: int = 5) -> Batch:
    g = torch.Generator().manual_seed(seed)
    r = lambda *shape: torch.randn(*shape, generator=g, dtype=torch.float64)  # noqa: E731
    return Batch(r(S, B, 3), torch.rand(S, B, 2, generator=g, dtype=torch.float64) * 2 - 1, r(S, B),
                 r(S, B, 3), torch.zeros(S, B, dtype=torch.float64))


def test_critic_forward_is_the_written_out_formula() -> None:
    agent = PlainSAC(3, 2, -1.0, 1.0, CFG, seeds=(0, 1), dtype=torch.float64)
    for _ in range(3):                                   # move the LayerNorm gains off (1, 0)
        agent.update(batch(_))
    st = agent.state_dict()
    x = torch.randn(4, 5, dtype=torch.float64)
    for s in range(2):
        for j in range(2):
            h = x
            for k in range(2):
                h = h @ st[f"critic.w{k}"][s, j].T + st[f"critic.b{k}"][s, j]
                h = torch.relu(layer_norm(h, st[f"critic.ln_w{k}"][s, j], st[f"critic.ln_b{k}"][s, j]))
            want = (h @ st["critic.w2"][s, j].T + st["critic.b2"][s, j]).squeeze(-1)
            got = agent.learners[s].q(agent.learners[s].critics[j:j + 1], x[:, :3], x[:, 3:])[0]
            torch.testing.assert_close(got, want, rtol=1e-12, atol=1e-12)
    assert not torch.equal(st["critic.ln_w0"], torch.ones_like(st["critic.ln_w0"]))


def test_state_has_the_norms_of_critics_targets_and_adam_and_restores_exactly() -> None:
    a = PlainSAC(3, 2, -1.0, 1.0, CFG, seeds=(0, 1), dtype=torch.float64)
    st = a.state_dict()
    for name in ("critic.ln_w0", "critic.ln_b1", "critic_target.ln_w1", "adam.exp_avg.critic.ln_w0"):
        assert st[name].shape == (2, 2, 6), name
    assert "actor.ln_w0" not in st
    a.update(batch(0))
    b = PlainSAC(3, 2, -1.0, 1.0, CFG, seeds=(0, 1), dtype=torch.float64)
    b.load_state_dict(a.state_dict())
    b.set_rng_state(a.rng_state())
    for seed in (1, 2):
        a.update(batch(seed))
        b.update(batch(seed))
    for k, v in a.state_dict().items():
        assert torch.equal(v, b.state_dict()[k]), k


def test_without_the_switch_the_critics_are_unchanged() -> None:
    plain = PlainSAC(3, 2, -1.0, 1.0, paper_config(hidden=6), seeds=(0,))
    fast = SACAgent(3, 2, -1.0, 1.0, paper_config(hidden=6), seeds=(0,))
    assert plain.state_dict().keys() == fast.state_dict().keys()


def test_the_fast_learner_refuses_the_plain_only_switches() -> None:
    for switch in ("critic_layernorm", "critic_privileged"):
        with pytest.raises(ValueError, match="built on PlainSAC only"):
            SACAgent(3, 2, -1.0, 1.0, paper_config(hidden=4, **{switch: True}))
    assert np.isfinite(PlainSAC(3, 2, -1.0, 1.0, CFG).act(np.zeros((1, 3), np.float32))).all()
