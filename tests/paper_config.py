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
