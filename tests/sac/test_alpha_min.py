"""``alpha_min``: a floor on the entropy temperature, in both learners, equal to each other."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from stlc.errors import UsageError
from stlc.sac.agent import SACAgent
from stlc.sac.buffer import Batch
from stlc.sac.plain import PlainSAC
from tests.paper_config import paper_config


def batches(n: int, S: int = 2, B: int = 8, D: int = 3, A: int = 2) -> list[Batch]:
    gen = torch.Generator().manual_seed(0)
    r = lambda *shape: torch.randn(*shape, generator=gen, dtype=torch.float64)  # noqa: E731
    return [Batch(r(S, B, D), torch.rand(S, B, A, generator=gen, dtype=torch.float64) * 2 - 1, r(S, B),
                  r(S, B, D), torch.zeros(S, B, dtype=torch.float64)) for _ in range(n)]


@pytest.mark.parametrize("order", ["joint", "sequential"])
@pytest.mark.parametrize("alpha_loss", ["alpha", "log_alpha"])
def test_alpha_never_falls_below_the_floor_and_the_learners_agree(order: str, alpha_loss: str) -> None:
    """A very low entropy target drives α down fast (lr 0.05); the floor holds it at alpha_min."""
    cfg = paper_config(hidden=8, lr=0.05, target_entropy=-50.0, alpha_init=0.5, alpha_min=0.3,
                      update_order=order, alpha_loss=alpha_loss)
    fast = SACAgent(3, 2, -1.0, 1.0, cfg, seeds=(0, 1), dtype=torch.float64)
    plain = PlainSAC(3, 2, -1.0, 1.0, cfg, seeds=(0, 1), dtype=torch.float64)
    free = SACAgent(3, 2, -1.0, 1.0, cfg.replace(alpha_min=0.0), seeds=(0, 1), dtype=torch.float64)
    for batch in batches(30):
        for agent in (fast, plain, free):
            agent.update(batch)
        for agent in (fast, plain):
            assert torch.all(agent.state_dict()["log_alpha"] >= math.log(0.3) - 1e-12)
    assert torch.all(free.state_dict()["log_alpha"] < math.log(0.3) - 0.1)   # the floor did bind
    torch.testing.assert_close(fast.state_dict()["log_alpha"], torch.full((2,), math.log(0.3), dtype=torch.float64))
    for key, value in fast.state_dict().items():
        torch.testing.assert_close(value, plain.state_dict()[key], rtol=1e-7, atol=1e-9, msg=key)


def test_no_floor_by_default() -> None:
    assert paper_config().alpha_min == 0.0
    assert SACAgent(2, 1, -1.0, 1.0, paper_config(hidden=4)).log_alpha_min is None


@pytest.mark.parametrize("value", [-0.1, 2.0, float("nan")])
def test_bad_floors_are_refused(value: float) -> None:
    with pytest.raises(UsageError, match="alpha_min must be in"):
        paper_config().replace(alpha_min=value)


def test_a_floor_above_the_start_is_refused_and_equal_is_fine() -> None:
    assert paper_config().replace(alpha_init=0.1, alpha_min=0.1).alpha_min == 0.1
    with pytest.raises(UsageError, match=r"alpha_init = 0.1\]"):
        paper_config().replace(alpha_init=0.1, alpha_min=np.float64(0.2).item())
