"""Is every benchmark task feasible under its delays?  Each task's controller (controllers.py,
balancers.py) drives the task's τd-MDP env from stlc's own evaluation states, and the spec as
stlc judges it (``info["is_success"]``) scores it.

The controller acts through the delayed loop exactly as the agent would: decision k has the
k-th sample x_k (the env's recorded trajectory) and its own past actions; it predicts the state
at step k + d through the d inputs in flight and chooses a_k for it, which the plant applies at
step k + d_sc + d_ca.  Under per-step random delays it assumes the nominal ``lag`` (what arrives
is unknown to it).

    python examples/benchmark/feasibility.py [--episodes 100] [--task NAME ...]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))   # the example's modules, run from anywhere

import balancers
import controllers
from tasks import Task, load_tasks

PAPER_REGIONS = [(3.75, 5.0, 3.75, 5.0), (3.75, 5.0, 1.25, 2.5)]
AUTHORS_REGIONS = [(3.5, 4.5, 3.5, 4.5), (3.5, 4.5, 1.5, 2.5)]
RING = [(12.5 + 1.5 * math.cos(a), 12.5 + 1.5 * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 11)[:-1]]

CONTROLLERS: dict[str, Callable[[Task], Any]] = {
    "robot_visit": lambda t: controllers.RobotVisit(PAPER_REGIONS if t.name == "robot_paper"
                                                    else AUTHORS_REGIONS),
    "robot_stay": lambda t: controllers.RobotStay(AUTHORS_REGIONS),
    "rover_waypoints": lambda t: controllers.RoverWaypoints([(2.6, 1.3), (3.4, 3.4)]),
    "double_integrator_sequence": lambda t: controllers.TimedWaypoints(
        [(round(x, 2), round(y, 2)) for x, y in RING], [20 + 25 * j for j in range(10)], 0.25),
    "pendulum_balance": lambda t: balancers.PendulumBalance(),
    "pendulum_swing_up": lambda t: balancers.PendulumSwingUp(),
    "cartpole_lqr": lambda t: balancers.CartPoleLQR(),
    "mujoco_lqr": lambda t: balancers.MujocoLQR(),
}
"""Each task's controller by the name tasks.toml gives it."""


def nominal_lag(task: Task) -> int:
    """The delay the predictor assumes: the true one when fixed, else the middle of the range."""
    if task.delay_model == "fixed":
        return task.d_sc + task.d_ca
    return (task.d_sc_max + task.d_ca_max) // 2


def decide(controller: Any, x_k: np.ndarray, sent: list[np.ndarray], lag: int, idle: np.ndarray) -> np.ndarray:
    """a_k: the law at the state predicted for step k + lag through the inputs in flight."""
    k, x = len(sent), np.asarray(x_k, dtype=np.float64)
    for t in range(k, k + lag):
        x = controller.predict(x, sent[t - lag] if t >= lag else idle)
    return np.asarray(controller.law(k + lag, x), dtype=np.float64)


def episode(task: Task, env: Any, controller: Any, seed: int, lag: int | None = None) -> tuple[bool, float]:
    """One evaluation episode from reset seed ``seed``: (satisfied, robustness)."""
    lag = nominal_lag(task) if lag is None else lag
    env.reset(seed=seed, options=dict(task.reset_options) or None)
    controller.reset(env)
    idle, sent = np.zeros(env.action_space.shape), []
    while True:
        action = decide(controller, env.trajectory[-1], sent, lag, idle)
        sent.append(action)
        _, _, terminated, truncated, info = env.step(action.astype(env.action_space.dtype))
        if terminated or truncated:
            return bool(info.get("is_success", False)), float(info.get("robustness", math.nan))


@dataclass(frozen=True)
class Score:
    """A controller's outcome on a task's evaluation states."""

    task: Task
    success: float
    robustness_median: float
    episodes: int
    seconds: float


def score(task: Task, episodes: int = 100, lag: int | None = None) -> Score:
    """The controller's success rate from the first ``episodes`` of stlc's evaluation states
    (``eval_seeds(eval_seed, episodes)`` of the default config, as ``stlc eval`` draws them)."""
    from stlc.config import TrainConfig
    from stlc.training.evaluate import eval_seeds

    start = time.perf_counter()
    env, controller = task.make_env(), CONTROLLERS[task.controller](task)
    outcomes = [episode(task, env, controller, s, lag) for s in eval_seeds(TrainConfig().eval_seed, episodes)]
    env.close()
    rho = np.array([r for _, r in outcomes])
    return Score(task, float(np.mean([ok for ok, _ in outcomes])),
                 float(np.nanmedian(rho)) if np.isfinite(rho).any() else math.nan,
                 episodes, time.perf_counter() - start)


def spec_shape(task: Task) -> tuple[int, int]:
    """(M, T) of the task's spec."""
    from stlc.training.run_setup import load_spec

    spec = load_spec(task.spec)[0]
    return int(spec.M), int(spec.horizon)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--task", action="append", help="only this task (repeatable)")
    args = parser.parse_args()
    print(f"{'task':28s} {'M':>3s} {'T':>4s} {'delays':>20s} {'success':>8s} {'median ρ':>9s}")
    for task in load_tasks():
        if args.task and task.name not in args.task:
            continue
        if task.missing():
            print(f"{task.name:28s} skipped: {task.missing()}")
            continue
        m, horizon = spec_shape(task)
        result = score(task, args.episodes)
        print(f"{task.name:28s} {m:3d} {horizon:4d} {task.delay_text:>20s} {result.success:8.2f} "
              f"{result.robustness_median:9.3f}   ({result.seconds:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
