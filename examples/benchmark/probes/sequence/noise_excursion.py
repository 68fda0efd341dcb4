"""How far exploration noise pushes a delayed double integrator's speed off the speed it holds.

    python examples/benchmark/probes/sequence/noise_excursion.py

A speed limit that must hold throughout, with nothing paid after it breaks, makes a learner keep
its speed below the limit by about the largest excursion its exploration causes.  Here a policy
holds its speed (mean input −gain·v, tanh-squashed with σ of noise before the squash) under
5 steps of delay (the sequence task's d_sc + d_ca), dt = 0.1 s, for the task's 266 steps; per
(σ, gain) the median, 90th and 99th percentile over episodes of the peak |v|, with white noise
(SAC's own) and pink (stlc's default, ``noise_beta = 1``).
"""
from __future__ import annotations

import numpy as np

from stlc.training.colored_noise import powerlaw_gaussian

DT, DELAY, STEPS, EPISODES = 0.1, 5, 266, 2000


def peak_speeds(beta: float, sigma: float, gain: float, rng: np.random.Generator) -> np.ndarray:
    peaks = np.empty(EPISODES)
    for episode in range(EPISODES):
        noise = powerlaw_gaussian(beta, 1024, 1, rng)[:STEPS, 0] if beta > 0 else rng.standard_normal(STEPS)
        v, in_flight, peak = 0.0, [0.0] * DELAY, 0.0
        for t in range(STEPS):
            mean = np.clip(-gain * v, -0.999, 0.999)
            in_flight.append(float(np.tanh(np.arctanh(mean) + sigma * noise[t])))
            v += DT * in_flight.pop(0)
            peak = max(peak, abs(v))
        peaks[episode] = peak
    return peaks


def main() -> None:
    rng = np.random.default_rng(0)
    print("σ     gain   white (p50 p90 p99)    pink (p50 p90 p99)")
    for sigma in (0.1, 0.3, 0.6):
        for gain in (1.0, 3.0):
            white, pink = (np.percentile(peak_speeds(beta, sigma, gain, rng), [50, 90, 99]) for beta in (0.0, 1.0))
            row = f"{sigma:<5} {gain:<6} {np.array2string(white, precision=2):<22}"
            print(row, np.array2string(pink, precision=2))


if __name__ == "__main__":
    main()
