"""Env-steps/s of ``stlc train``'s defaults against the presets they replaced, on the paper's task.

The real loop (``stlc.training.loop.train``: the robot's τd-MDP of the paper's spec, d_sc = 3, d_ca
= 4, bounds 5 + 5, one seed, 1 thread), past a short warm-up so that nearly every step updates. The
defaults take two critic steps and one actor step per env step (``updates_per_step = 2``,
``policy_delay = 2``) on two 128-unit layers (the presets: 256) with a critic that reads the plant's
state instead of ẑ, and shape the reward with the unmet potential over the flags of the spec and of
its 0.1 m tightening, and learn from 4-step returns with pink exploration noise
(``previous_default``: without these two), and the levers of time to success, each one change to
the defaults (``LEVERS``: examples/minutes/); the issue "Defaults that beat the paper" asks for no
worse than half the env-steps/s of the paper's algorithm. The ratios are printed from medians of
this run only.

Beside them SB3's SAC (stable-baselines3, the ``bench`` extra; skipped without it) with its own
two 256-unit layers and one update per env step, batch 64, on the same τd-MDP env
(``examples/benchmark/baselines.py``'s ``sb3_taud``): what most users would pick, and the issue
"Minutes to a controller" asks the defaults for ≥ 2.5× its env-steps/s.

Run: ``pytest tests/benchmarks/test_bench_defaults.py --benchmark-enable -s
--benchmark-columns=median,iqr,rounds`` (not ``--benchmark-only``, which skips the ratio test).
Disabled (the default addopts), each config trains a few hundred steps once, as a smoke test.
"""
from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any

import pytest

import stlc
from stlc.config import TrainConfig, preset
from stlc.training.envs import EnvFactory
from stlc.training.loop import train

ROOT = Path(__file__).resolve().parents[2]
STEPS, WARM_UP = 3_000, 200
CONFIGS = {"default": lambda: TrainConfig(), "authors": lambda: preset("authors"),
           "paper": lambda: preset("paper"),
           # the defaults before 4-step returns and pink noise (examples/beyond_paper/confirm_bonus.toml)
           "previous_default": lambda: TrainConfig().replace(n_step=1, noise_beta=0.0)}
# the levers of time to success (examples/minutes/levers.toml, levers128.toml), each one change to
# the defaults: their env-steps/s measured in one run, beside the steps to success of the screens
LEVERS = {"hidden256": dict(hidden=256), "hidden64": dict(hidden=64),
          "utd1": dict(updates_per_step=1, policy_delay=1),
          "batch128_utd1": dict(batch_size=128, updates_per_step=1, policy_delay=1),
          "nstep1": dict(n_step=1)}
CONFIGS.update({name: (lambda change=change: TrainConfig().replace(**change))
                for name, change in LEVERS.items()})
_SECONDS: dict[str, list[float]] = {}
SB3 = "sb3_sac"


def _train_once(name: str, tmp: Path, steps: int) -> None:
    cfg = CONFIGS[name]().replace(steps=steps, learning_starts=WARM_UP, eval_every=steps, eval_episodes=1,
                                  checkpoint_every=steps, threads=1, d_sc=3, d_ca=4, d_sc_max=5, d_ca_max=5)
    spec = stlc.load(ROOT / "specs" / "two_wheeled_robot.stl")
    result = train(EnvFactory(), spec, cfg, tmp, seeds=[0], progress="none", overwrite=True)
    assert result.status == "done" and result.step == steps


def _sb3_once(baselines: Any, steps: int) -> None:
    from stable_baselines3 import SAC

    trial = baselines.Trial(baselines.task("robot_paper"), "sb3_taud", 0)
    config = trial.config().replace(steps=steps)
    env = baselines.training_env(trial.task.env, trial.method, 0, baselines.spec_of(trial.task), config)
    model = SAC("MlpPolicy", env, seed=0, device="cpu", buffer_size=steps, learning_starts=WARM_UP,
                **baselines.SB3_SAC)
    model.learn(total_timesteps=steps)
    assert model.num_timesteps == steps
    env.close()


def test_env_steps_of_sb3_sac(benchmark: Any) -> None:
    pytest.importorskip("stable_baselines3")
    import torch

    from tests.examples.example_scripts import load_example

    baselines = load_example("examples/benchmark/baselines.py")   # once, outside the timed rounds
    benchmark.group = f"robot, paper spec, 1 seed, 1 thread, {STEPS} steps ({WARM_UP} warm-up)"
    steps = 300 if benchmark.disabled else STEPS
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        # a warm-up round: the first call imports SB3's modules (seconds)
        benchmark.pedantic(_sb3_once, args=(baselines, steps), rounds=3, iterations=1, warmup_rounds=1)
    finally:
        torch.set_num_threads(threads)
    if benchmark.stats is not None:
        _SECONDS[SB3] = list(benchmark.stats.stats.data)
        benchmark.extra_info["env_steps_per_s"] = round(steps / benchmark.stats.stats.median, 1)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_env_steps_of_a_config(benchmark: Any, tmp_path: Path, name: str) -> None:
    benchmark.group = f"robot, paper spec, 1 seed, 1 thread, {STEPS} steps ({WARM_UP} warm-up)"
    steps = 300 if benchmark.disabled else STEPS
    benchmark.pedantic(_train_once, args=(name, tmp_path / "run", steps), rounds=3, iterations=1)
    if benchmark.stats is not None:
        _SECONDS[name] = list(benchmark.stats.stats.data)
        benchmark.extra_info["env_steps_per_s"] = round(steps / benchmark.stats.stats.median, 1)


def test_ratios_to_the_presets() -> None:
    """The defaults' (and the previous defaults') env-steps/s over each preset's, medians of the runs above
    (same process)."""
    if not all(name in _SECONDS for name in CONFIGS):
        pytest.skip("needs the benchmarks above enabled, in the same run")
    median = {name: statistics.median(s) for name, s in _SECONDS.items()}
    for name in ("default", "previous_default"):
        for base in ("authors", "paper"):
            print(f"\n{name} / {base}: {median[base] / median[name]:.2f}× the env-steps/s "
                  f"({STEPS / median[name]:.0f} vs {STEPS / median[base]:.0f})")
    for name in LEVERS:
        print(f"\n{name} / default: {median['default'] / median[name]:.2f}× the env-steps/s "
              f"({STEPS / median[name]:.0f} vs {STEPS / median['default']:.0f})")
    if SB3 in median:
        for name in ("default", "paper"):
            print(f"\n{name} / SB3 SAC: {median[SB3] / median[name]:.2f}× the env-steps/s "
                  f"({STEPS / median[name]:.0f} vs {STEPS / median[SB3]:.0f})")
