"""The learner: soft actor-critic for S seeds at once, its networks, optimiser and replay buffer.

Imports only ``stlc.config`` and ``stlc.errors``; the run around it (``stlc.training``) imports it,
never the other way round.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def learner_class(config: Any) -> type:
    """The learner ``config.learner`` names: the fast batched SAC or the autograd reference."""
    if config.learner == "plain":
        from stlc.sac.plain import PlainSAC

        return PlainSAC
    from stlc.sac.agent import SACAgent

    return SACAgent


def build_learner(obs_dim: int, act_dim: int, low: Any, high: Any, config: Any, seeds: Sequence[int],
                  priv_dim: int = 0, make: Any = None) -> Any:
    """The run's learner (``make``: a replacement class, as tests inject); ``priv_dim`` > 0: the
    critic's privileged or plant-state inputs (both learners take them only then)."""
    extra = {"priv_dim": priv_dim} if priv_dim else {}
    return (make or learner_class(config))(obs_dim, act_dim, low, high, config, seeds=list(seeds),
                                           device=config.device, **extra)
