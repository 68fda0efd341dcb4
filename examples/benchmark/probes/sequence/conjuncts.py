"""Which of the sequence's eleven sub-formulae a trained run's evaluation paths meet.

    python examples/benchmark/probes/sequence/conjuncts.py RUN [CHECKPOINT] [--episodes N]

ρ at the end of a run is the minimum over all eleven, so it cannot tell an agent that skips the
first waypoint from one that drives off after the sixth; this table can.  Per sub-formula of
``specs/double_integrator_sequence.stl``: the median robustness (metres for a waypoint, m/s for the
speed limit) and the fraction of episodes that meet it, over N episodes from the reset seeds
1000, 1001, … (not the run's evaluation states), and the peak speed of the first 60 steps.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))   # examples/benchmark

from feasibility import RING as CENTRES  # the hand controller's waypoints, the spec's to 2 decimals

from stlc.policy.policy import load_policy

RING = [(round(x, 2), round(y, 2)) for x, y in CENTRES]
HALF, HORIZON = 0.25, 265


def robustness(path: np.ndarray) -> np.ndarray:
    """ρ of F[20+25j, 40+25j] w_j for j = 1..10 and of G[0,265] slow on one path (T + 1, 4)."""
    rho = []
    for j, (cx, cy) in enumerate(RING):
        seg = path[20 + 25 * j: 40 + 25 * j + 1]
        rho.append(float(np.max(HALF - np.maximum(abs(seg[:, 0] - cx), abs(seg[:, 1] - cy)))))
    rho.append(float(np.min(1 - np.abs(path[: HORIZON + 1, 2:]).max(axis=1))))
    return np.array(rho)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("run")
    p.add_argument("checkpoint", nargs="?", default="latest")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--w1-by-start", action="store_true",
                   help="also list, per start sorted by its distance to w1's box (m), whether w1 was met")
    args = p.parse_args()
    policy = load_policy(args.run, int(args.checkpoint) if args.checkpoint.isdigit() else args.checkpoint)
    env = policy.make_env()
    rows, peaks, starts = [], [], []
    for episode in range(args.episodes):
        obs, _ = env.reset(seed=1000 + episode)
        engine, done = env.get_wrapper_attr("engine"), False
        while not done:
            obs, _, terminated, truncated, _ = env.step(policy.act(obs))
            done = terminated or truncated
        path = np.asarray(engine.trajectory)[0]
        rows.append(robustness(path))
        peaks.append(float(np.abs(path[:60, 2:]).max()))
        (cx, cy), start = RING[0], path[0]
        starts.append(max(abs(start[0] - cx), abs(start[1] - cy)) - HALF)
    table = np.array(rows)
    names = [f"w{j + 1}" for j in range(10)] + ["slow"]
    print(" ".join(f"{n:>6}" for n in ["", *names]))
    print(" ".join([f"{'ρ med':>6}"] + [f"{v:6.2f}" for v in np.median(table, axis=0)]))
    print(" ".join([f"{'met':>6}"] + [f"{v:6.2f}" for v in (table >= 0).mean(axis=0)]))
    print(f"success {np.mean(table.min(axis=1) >= 0):.2f}; peak speed of the first 60 steps, median "
          f"{np.median(peaks):.2f} m/s")
    if args.w1_by_start:
        order = np.argsort(starts)
        print("w1 by the start's distance to its box:",
              " ".join(f"{starts[i]:.2f}:{'met' if table[i, 0] >= 0 else '-'}" for i in order))


if __name__ == "__main__":
    main()
