"""Export a trained controller and run it on the robot in plain numpy, under network delays.

    python examples/controller_node/run_controller.py RUN_DIR [--checkpoint best] [--seed K]

1. ``stlc export RUN_DIR -o controller.py`` writes one numpy-only module;
2. this script imports only numpy, tomllib and that module (no torch, no stlc) and simulates the
   paper's two-wheeled robot with d_sc = 3, d_ca = 4: at wall time t the controller gets the
   sample x_{t-3} and answers a_{t-3}, which reaches the actuator at t + 4, so u_t = a_{t-7}
   (idle, zero, before);
3. it reports the success rate over the same fixed initial states as ``stlc eval``.

The plant below mirrors ``stlc.env.robot`` (Eq. (example), noise drawn in chunks of 256 steps
from the episode's generator) and the reset seeds mirror ``stlc.training.evaluate.eval_seeds``,
so the success rate equals what ``stlc eval`` reports for that checkpoint and seed.
"""
from __future__ import annotations

import argparse
import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

D_SC, D_CA = 3, 4                                  # the true delays of the network
DT, NOISE_STD, NOISE_CHUNK = 0.1, 0.01, 256
INIT_LOW, INIT_HIGH = np.array([0.0, 0.0, -np.pi / 2]), np.array([2.5, 2.5, np.pi / 2])
EVAL_STREAM = 2


def eval_seeds(eval_seed: int, episodes: int) -> list[int]:
    """The reset seeds of ``stlc eval``'s fixed initial states."""
    return [int(np.random.SeedSequence([eval_seed, EVAL_STREAM, j]).generate_state(1)[0])
            for j in range(episodes)]


class Robot:
    """The two-wheeled robot: x' = x + Δ·[u0 cos θ, u0 sin θ, u1] + w, w ~ N(0, 0.01² I)."""

    def __init__(self, seed: int, wrap_angle: bool = False) -> None:
        self.rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
        self.x = self.rng.uniform(INIT_LOW, INIT_HIGH)
        self.noise, self.k, self.wrap = self._noise(), 0, wrap_angle

    def _noise(self) -> np.ndarray:
        return NOISE_STD * self.rng.standard_normal((NOISE_CHUNK, 3))

    def step(self, u: np.ndarray) -> np.ndarray:
        if self.k == NOISE_CHUNK:
            self.noise, self.k = self._noise(), 0
        u = np.maximum(np.minimum(np.asarray(u, dtype=np.float64), 1.0), -1.0)
        x = self.x + self.noise[self.k]
        x[0] += DT * u[0] * math.cos(self.x[2])
        x[1] += DT * u[0] * math.sin(self.x[2])
        x[2] += DT * u[1]
        if self.wrap:
            x[2] = (x[2] + np.pi) % (2 * np.pi) - np.pi
        self.x, self.k = x, self.k + 1
        return x.copy()


def episode(controller_module, seed: int, wrap_angle: bool) -> np.ndarray:
    """One episode in wall time; returns the true path x_0..x_T."""
    ctrl = controller_module.Controller()
    robot = Robot(seed, wrap_angle)
    path, sent = [robot.x.copy()], []
    idle = np.asarray(controller_module.IDLE_ACTION)
    T = controller_module.HORIZON
    for t in range(T):
        k = t - D_SC
        if k >= 0:                                 # the sample x_k arrives now
            if k == 0:
                ctrl.reset(path[0])
            sent.append(ctrl.step(path[k]))        # a_k, on its way to the actuator
        j = t - D_SC - D_CA                        # the decision that lands at t
        path.append(robot.step(sent[j] if j >= 0 else idle))
    return np.array(path)


def export(run: Path, out: Path, checkpoint: str, seed: int | None) -> None:
    cmd = [sys.executable, "-m", "stlc.cli.main", "export", str(run), "-o", str(out),
           "--checkpoint", checkpoint] + ([] if seed is None else ["--seed", str(seed)])
    subprocess.run(cmd, check=True)


def load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> float:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="a run folder written by stlc train")
    p.add_argument("--checkpoint", default="best")
    p.add_argument("--seed", type=int, help="which of the run's seeds (default: the first)")
    p.add_argument("--episodes", type=int, help="default: the run's eval_episodes")
    p.add_argument("--module", type=Path, default=Path("controller.py"), help="where to export")
    args = p.parse_args(argv)
    export(args.run, args.module, args.checkpoint, args.seed)
    module = load(args.module)
    config = tomllib.loads((args.run / "config.toml").read_text(encoding="utf-8"))["train"]
    if (config["d_sc"], config["d_ca"]) != (D_SC, D_CA):
        print(f"note: the run was evaluated with d_sc={config['d_sc']}, d_ca={config['d_ca']}; "
              f"this simulation uses {D_SC}, {D_CA}")
    wrap = bool(config.get("env_options", {}).get("wrap_angle", False))
    seeds = eval_seeds(int(config["eval_seed"]), args.episodes or int(config["eval_episodes"]))
    paths = np.stack([episode(module, s, wrap) for s in seeds])
    rate = float(np.mean(module.satisfied(paths)))
    print(f"{module.CHECKPOINT} (step {module.STEP}), seed {module.SEED}: success rate {rate:.3f} "
          f"over {len(seeds)} episodes with d_sc={D_SC}, d_ca={D_CA}")
    return rate


if __name__ == "__main__":
    main()
