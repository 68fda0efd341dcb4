"""Does the critic tell heading for w1 from heading for w2 at the start of an episode?

    python examples/benchmark/probes/sequence/critic_at_start.py RUN [CHECKPOINT] [--latch-state]

A sequence agent that skips w1 either has a critic that prefers w2 (what it learned is wrong or
too coarse) or an actor that does not follow its critic.  From three evaluation starts the run's
policy drives to decision k = 4 and 8; there the twin critics' min Q is read, at the plant state
where a_k is applied (stlc's ``critic_input = "plant"``: d_ca steps on), for the actor's own
action, for every action of a 21 × 21 grid, and for full input toward w1 and toward w2.
``--latch-state`` installs ``latch_state.py`` first (for that probe's runs).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))   # examples/benchmark

from feasibility import RING  # the spec's waypoints (the hand controller's)

W1, W2 = np.array(RING[0]), np.array(RING[1])


def twin_min_q(weights: dict[str, np.ndarray], state: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """min over the two critics of Q(state, a) for each row of ``actions`` (a ReLU MLP each)."""
    x = np.concatenate([np.broadcast_to(state, (actions.shape[0], state.size)), actions], axis=1)
    values = []
    for member in range(2):
        h = x
        layers = sum(1 for key in weights if key.startswith("critic.w"))
        for layer in range(layers):
            h = h @ weights[f"critic.w{layer}"][0, member].T + weights[f"critic.b{layer}"][0, member]
            if layer < layers - 1:
                h = np.maximum(h, 0.0)
        values.append(h[:, 0])
    return np.minimum(*values)


def heading(v: np.ndarray) -> float:
    return float(np.degrees(np.arctan2(v[1], v[0])))


def toward(target: np.ndarray, x: np.ndarray) -> np.ndarray:
    step = target - x
    return step / np.abs(step).max()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("run")
    p.add_argument("checkpoint", nargs="?", default="latest")
    p.add_argument("--latch-state", action="store_true")
    args = p.parse_args()
    if args.latch_state:
        import latch_state

        latch_state.install()
    from stlc.policy.policy import load_policy
    from stlc.training import checkpoint
    from stlc.training.envs import EnvFactory, wrap

    policy = load_policy(args.run, "latest" if args.checkpoint == "latest" else int(args.checkpoint))
    run = Path(args.run)
    chosen = checkpoint.load_latest(run) if args.checkpoint == "latest" else \
        checkpoint.load(checkpoint.resolve(run, args.checkpoint))   # stlc's own lookup, as load_policy's
    weights = {k: np.asarray(v) for k, v in chosen.weights.items()}
    factory = EnvFactory(policy.env_id)
    env: Any = wrap(factory.make_plant(factory.env_options(policy.config)), policy.spec, policy.config,
                    policy.obs_scale)                       # the training env: privileged vectors
    d_ca = int(policy.config.d_ca)
    grid = np.array([(ax, ay) for ax in np.linspace(-1, 1, 21) for ay in np.linspace(-1, 1, 21)])
    print(f"{chosen.path.name}: min Q of the twin critics; headings in degrees")
    for seed in (1000, 1003, 1010):
        obs, info = env.reset(seed=seed)
        engine = env.get_wrapper_attr("engine")
        states, actions = [info["privileged"][:-2]], []      # the critic reads no delay entries
        for _ in range(8 + d_ca + 1):
            actions.append(policy.act(obs))
            obs, _, _, _, info = env.step(actions[-1])
            states.append(info["privileged"][:-2])
        for k in (4, 8):
            state, x = states[k + d_ca], engine.trajectory[0, k + d_ca, :2]
            values = twin_min_q(weights, state, grid)
            own = twin_min_q(weights, state, actions[k][None])[0]
            q1, q2 = (twin_min_q(weights, state, toward(w, x)[None])[0] for w in (W1, W2))
            print(f"start {engine.trajectory[0, 0, :2].round(2)} k={k}: actor {heading(actions[k]):5.0f}° Q {own:.2f}"
                  f" | best of grid {heading(grid[values.argmax()]):5.0f}° Q {values.max():.2f},"
                  f" spread {values.max() - values.min():.2f} | toward w1 ({heading(W1 - x):4.0f}°) Q {q1:.2f},"
                  f" toward w2 ({heading(W2 - x):4.0f}°) Q {q2:.2f}")


if __name__ == "__main__":
    main()
