"""Is the Pendulum balance task of beyond.toml solvable under its delays, and does it need the
pending actions?  A by-hand check with a PD law, before any learning.

The plant is gymnasium's Pendulum-v1 started as the sweep starts it (|θ| ≤ 0.1, |θ̇| ≤ 0.2).  The
controller at step k sees the state of step k − d_sc; the input it chooses is applied at step
k + d_ca (zero torque until the first one arrives).  Two laws:

* ``predicted``: the PD law on the state predicted d_sc + d_ca steps ahead through the inputs
  already sent (what the τd-MDP's past actions make possible);
* ``delayed``: the same law on the delayed measurement itself (what the τ-MDP + preprocessing,
  which has no pending actions, sees).

Each episode is judged by the spec itself (``specs/pendulum_balance.stl``, compiled by stlc).

    python examples/paper_section5/pendulum_feasibility.py [--episodes 200]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import stlc

SPEC = Path(__file__).resolve().parents[2] / "specs" / "pendulum_balance.stl"
RESET = {"x_init": 0.1, "y_init": 0.2}
GAINS = ((8.0, 1.5), (10.0, 2.0), (12.0, 2.5), (15.0, 3.0), (20.0, 4.0))


def model_step(theta: float, speed: float, torque: float) -> tuple[float, float]:
    """One step of Pendulum-v1's equations (g = 10, m = l = 1, dt = 0.05), the predictor's model."""
    torque = float(np.clip(torque, -2.0, 2.0))
    speed = float(np.clip(speed + (15.0 * np.sin(theta) + 3.0 * torque) * 0.05, -8.0, 8.0))
    return theta + speed * 0.05, speed


def episode(seed: int, gains: tuple[float, float], law: str, d_sc: int = 3, d_ca: int = 4,
            steps: int = 200) -> np.ndarray:
    """One episode's observations [cos θ, sin θ, θ̇], (steps + 1, 3)."""
    env = gym.make("Pendulum-v1")
    obs, _ = env.reset(seed=seed, options=dict(RESET))
    states = [tuple(env.unwrapped.state)]
    observations, sent = [obs], []
    for k in range(steps):
        theta, speed = states[max(k - d_sc, 0)]
        if law == "predicted":   # roll the delayed state forward through the inputs applied since
            for t in range(max(k - d_sc, 0), k + d_ca):
                theta, speed = model_step(theta, speed, sent[t - d_ca] if t >= d_ca else 0.0)
        sent.append(-(gains[0] * theta + gains[1] * speed))
        applied = sent[k - d_ca] if k >= d_ca else 0.0
        obs, *_ = env.step(np.array([applied], dtype=np.float32))
        states.append(tuple(env.unwrapped.state))
        observations.append(obs)
    return np.asarray(observations)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    args = parser.parse_args()
    spec = stlc.load(SPEC)
    for law in ("predicted", "delayed"):
        for gains in GAINS:
            traces = np.stack([episode(seed, gains, law) for seed in range(args.episodes)])
            success = spec.satisfied(traces).mean()
            worst = np.abs(np.arctan2(traces[..., 1], traces[..., 0])).max()
            print(f"{law:9s}  gains {gains}: success {success:.2f}, largest |θ| {worst:.2f} rad")


if __name__ == "__main__":
    main()
