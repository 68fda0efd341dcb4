"""The paper's algorithm as a test's starting config, whatever stlc's own defaults are.

Most learner and loop tests were written against Algorithm 2 as the paper states it (no warm-up,
the joint update, one update per step, the critic on ẑ): they pin it here, so a change of
``TrainConfig``'s defaults (the best measured combination, issue "Defaults that beat the paper")
changes what ``stlc train`` runs without silently changing what these tests check.
"""
from __future__ import annotations

import dataclasses
from typing import Any

from stlc.config import TrainConfig, preset


def paper_config(**changes: Any) -> TrainConfig:
    """``TrainConfig(**changes)`` on the paper preset's algorithm instead of the defaults."""
    return dataclasses.replace(preset("paper"), preset="", **changes)


OTHER_DEFAULTS = dict(
    hidden=64, buffer_size=5000, batch_size=128, lr=1e-3, tau_soft=0.005, gamma=0.9,
    target_entropy=-1.0, alpha_init=0.5, alpha_min=0.01, beta=10.0, reward_shaping="robustness",
    shaping_discount="none",
    learning_starts=500, update_order="sequential", alpha_loss="log_alpha", updates_per_step=2, policy_delay=2,
    critic_layernorm=True, actor_average=0.001, critic_input="plant", n_step=4,
    delay_model="step", env_options={"wrap_angle": True, "other": 1}, obs_scale="none",
    critic_privileged=True,
    preprocess=False, past_actions=False, spec_margin=0.2, spec_time_margin=3,
    spec_margin_mode="bonus", noise_beta=1.0, horizon_end="terminal", time_left=True, plant_termination="failure",
    spec_units=[[0.0, 2.0]])
"""A different value of every algorithm field: what a future default might be."""


def other_defaults() -> type:
    """A TrainConfig subclass whose defaults are :data:`OTHER_DEFAULTS`: monkeypatch it in as
    ``stlc.config.TrainConfig`` to show that something does not lean on today's defaults."""
    return dataclasses.make_dataclass(
        "OtherDefaults", [(k, type(v), dataclasses.field(default_factory=lambda v=v: v))
                          for k, v in OTHER_DEFAULTS.items()], bases=(TrainConfig,), frozen=True)
