"""The exploration-noise protocol: the config picks the class; coloured draws are EpisodeNoise's."""
from __future__ import annotations

import numpy as np

from stlc.config import TrainConfig
from stlc.training.colored_noise import EpisodeNoise
from stlc.training.exploration import ColouredNoise, WhiteNoise, exploration_noise


def test_the_config_picks_the_noise():
    assert isinstance(exploration_noise(TrainConfig(noise_beta=0.0), 2, 3), WhiteNoise)
    assert isinstance(exploration_noise(TrainConfig(noise_beta=1.0), 2, 3), ColouredNoise)


def test_white_noise_leaves_the_draws_to_the_actor():
    noise = WhiteNoise()
    noise.reset(np.ones(3, dtype=bool), [0, 1, 2], [0, 0, 0])
    assert noise.sample(np.zeros(3, dtype=np.int64)) is None


def test_coloured_noise_draws_what_episode_noise_draws():
    noise, plain = ColouredNoise(1.0, 2, 2), EpisodeNoise(1.0, 2, 2)
    lanes = np.ones(2, dtype=bool)
    noise.reset(lanes, [7, 8], [3, 4])
    plain.reset(lanes, [7, 8], [3, 4])
    for step in (0, 1, 5, 1500):
        steps = np.array([step, step + 2])
        got = noise.sample(steps)
        assert got is not None and got.shape == (2, 2)
        np.testing.assert_array_equal(got, plain.at(steps))
