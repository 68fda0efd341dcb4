"""Temporally correlated exploration noise: Gaussian sequences with a 1/f^β power spectrum.

Why: SAC's exploration draws fresh white noise at every step, so a broad policy jitters in
place; a seed whose critic has not yet found the second region never makes the trip there.
Coloured noise (β = 1, "pink") keeps each step's marginal N(0, 1) — the policy's σ still sets
the spread — but moves the plant in long excursions (Eberhard et al., "Pink Noise Is All You
Need", ICLR 2023).  Only the actions sent to the training envs use it; the SAC update keeps its
white reparameterisation draws, evaluation stays deterministic.

Each episode's sequence is a pure function of (run seed, episode): a checkpoint needs no noise
state, and a resumed run draws what an unbroken one would have.
"""
from __future__ import annotations

import numpy as np

NOISE_STREAM = 4
"""The :func:`~stlc.training.env_batch.episode_seed` stream of the exploration noise (1–3 are the
training resets, the evaluation resets and the warm-up actions)."""


def powerlaw_gaussian(beta: float, length: int, dims: int, rng: np.random.Generator) -> np.ndarray:
    """``(length, dims)`` Gaussian noise with power spectrum ∝ f^−β, unit variance per step.

    Timmer & König (1995): random Fourier coefficients with amplitude ∝ f^(−β/2) (the lowest
    frequency, 1/length, also stands in for f = 0), inverted by a real FFT, and divided by the
    theoretical standard deviation, so every sequence's steps are N(0, 1) in distribution.
    β = 0 is white noise.
    """
    if not (np.isfinite(beta) and 0 <= beta <= 3):
        raise ValueError(f"powerlaw_gaussian: beta must be in [0, 3], got {beta}")
    if length < 2:
        raise ValueError(f"powerlaw_gaussian: length must be >= 2, got {length}")
    freqs = np.fft.rfftfreq(length)
    freqs[0] = 1.0 / length
    scale = freqs ** (-beta / 2.0)
    real = rng.standard_normal((dims, freqs.size)) * scale
    imag = rng.standard_normal((dims, freqs.size)) * scale
    real[:, 0] = imag[:, 0] = 0.0             # no mean: a sequence does not drift as a whole
    # x_t = (1/L)·Σ_k c_k e^{2πikt/L} over ±k: each 0 < k < L/2 adds variance 4·s_k²/L²; for even
    # L the Nyquist coefficient is real (its imaginary part is lost), adding s_{L/2}²/L²
    variance = 4.0 * np.sum(scale[1:] ** 2)
    if length % 2 == 0:
        imag[:, -1] = 0.0
        variance -= 3.0 * scale[-1] ** 2
    sigma = np.sqrt(variance) / length
    out = np.fft.irfft(real + 1j * imag, n=length, axis=1) / sigma
    return np.ascontiguousarray(out.T)


class EpisodeNoise:
    """One coloured sequence per lane and episode, read step by step.

    ``reset(lanes, seeds, episodes)`` draws the sequences of the lanes that start an episode;
    ``at(steps)`` returns each lane's draw at its step within its episode, ``(S, dims)``.  A lane
    whose episode outruns ``length`` continues with the next block of the same (seed, episode).
    """

    def __init__(self, beta: float, dims: int, n_lanes: int, length: int = 1024) -> None:
        self.beta, self.dims, self.length = float(beta), int(dims), int(length)
        self._keys: list[tuple[int, int]] = [(0, 0)] * n_lanes
        self._index = np.full(n_lanes, -1)                  # the block each lane holds (−1: none)
        self._blocks = np.zeros((n_lanes, self.length, self.dims))
        self._lanes = np.arange(n_lanes)

    def reset(self, lanes: np.ndarray, seeds: list[int], episodes: list[int]) -> None:
        for lane, seed, episode in zip(np.flatnonzero(lanes), seeds, episodes):
            self._keys[lane] = (int(seed), int(episode))
            self._index[lane] = -1

    def at(self, steps: np.ndarray) -> np.ndarray:
        index, offset = np.divmod(np.asarray(steps, dtype=np.int64), self.length)
        for lane in np.flatnonzero(index != self._index):   # only at an episode's start or a block's end
            seed, episode = self._keys[lane]
            rng = np.random.default_rng([seed, NOISE_STREAM, episode, int(index[lane])])
            self._blocks[lane] = powerlaw_gaussian(self.beta, self.length, self.dims, rng)
            self._index[lane] = index[lane]
        return self._blocks[self._lanes, offset]
