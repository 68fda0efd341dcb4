"""Exploration noise for the actions sent to the training envs: a small protocol, so that a new
kind of noise is a new class (as SB3's ``ActionNoise``), not a new float in the session.

``reset(lanes, seeds, episodes)`` at the lanes' episode starts; ``sample(steps)`` before each
action, each lane at its step within its episode: standard-normal draws ``(S, dims)`` that the
actor's σ scales, or None for the actor's own per-seed generator (white noise, SAC's).  The SAC
update keeps its white reparameterisation draws; evaluation is deterministic.
"""
from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from stlc.training.colored_noise import EpisodeNoise


class ExplorationNoise(Protocol):
    def reset(self, lanes: np.ndarray, seeds: list[int], episodes: list[int]) -> None: ...

    def sample(self, steps: np.ndarray) -> np.ndarray | None: ...


class WhiteNoise:
    """SAC's own: a fresh draw per step from each seed's generator (``noise_beta = 0``)."""

    def reset(self, lanes: np.ndarray, seeds: list[int], episodes: list[int]) -> None:
        return None

    def sample(self, steps: np.ndarray) -> np.ndarray | None:
        return None


class ColouredNoise:
    """1/f^β sequences, one per lane and episode (:class:`~stlc.training.colored_noise.EpisodeNoise`)."""

    def __init__(self, beta: float, dims: int, n_lanes: int) -> None:
        self.sequences = EpisodeNoise(beta, dims, n_lanes)

    def reset(self, lanes: np.ndarray, seeds: list[int], episodes: list[int]) -> None:
        self.sequences.reset(lanes, seeds, episodes)

    def sample(self, steps: np.ndarray) -> np.ndarray | None:
        return self.sequences.at(steps)


def exploration_noise(config: Any, dims: int, n_lanes: int) -> ExplorationNoise:
    """The config's noise (``noise_beta``: 0 white, > 0 coloured with that exponent)."""
    if config.noise_beta > 0:
        return ColouredNoise(config.noise_beta, dims, n_lanes)
    return WhiteNoise()
