"""How to use the cores: a 2-trial local Ray sweep against one process training the same 2
seeds batched, and the trainer's measured thread choice against ``threads = 1``.

Paper's task and networks (robot, spec, 2×256, batch 64, one update per env step).  The
figure is the trainer's own env-steps/s (``progress.csv``, training time only), summed over
the trials that ran side by side; the ratio is reported in ``extra_info`` and checked
(≥ 1.5 for the sweep; the auto thread choice ≥ 0.9 of 1 thread, i.e. never clearly slower).

    pytest tests/benchmarks/test_bench_sweep.py --benchmark-enable -s

Needs an idle machine (both cores); skipped when benchmarks are disabled (the default), since
one round trains for about a minute.
"""
from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
STEPS = 3000

SWEEP = f"""\
spec = "{ROOT / 'specs' / 'two_wheeled_robot.stl'}"
seeds = [0, 1]
steps = {STEPS}
[base]
eval_every = {STEPS}
eval_episodes = 5
checkpoint_every = {STEPS}
threads = 1
[variants.proposed]
"""


def rate(folder: Path) -> float:
    """Env-steps/s summed over the seeds of the run in ``folder`` (last evaluation row)."""
    with open(folder / "progress.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    last = max(int(r["step"]) for r in rows)
    return sum(float(r["steps_per_s"]) for r in rows if int(r["step"]) == last)


def stlc(*args: object) -> None:
    subprocess.run([sys.executable, "-m", "stlc.cli.main", *map(str, args)], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)


@pytest.fixture
def enabled(benchmark) -> None:
    if benchmark.disabled:
        pytest.skip("trains for a minute: run with --benchmark-enable on an idle machine")


def batched(out: Path, threads: int) -> float:
    stlc("train", "specs/two_wheeled_robot.stl", "--seeds", "0-1", "--steps", STEPS,
         "--eval-every", STEPS, "--set", "eval_episodes=5", "--set", f"threads={threads}",
         "--progress", "none", "--out", out, "--overwrite")
    return rate(out)


def test_two_trial_sweep_beats_one_batched_process(enabled, benchmark, tmp_path: Path) -> None:
    pytest.importorskip("ray")
    (tmp_path / "sweep.toml").write_text(SWEEP)
    one = batched(tmp_path / "one", 0)

    def sweep() -> float:
        out = tmp_path / "sweep"
        stlc("sweep", tmp_path / "sweep.toml", "--out", out, "--resume")
        return rate(out / "proposed" / "seed0") + rate(out / "proposed" / "seed1")

    two = benchmark.pedantic(sweep, rounds=1, iterations=1)
    benchmark.extra_info.update(sweep_steps_per_s=two, batched_steps_per_s=one, ratio=two / one)
    print(f"\n2-trial sweep {two:.0f} env-steps/s vs one process, 2 seeds batched {one:.0f}: "
          f"{two / one:.2f}x")
    assert two / one >= 1.5


@pytest.mark.parametrize("seeds", ["0", "0-7"])
def test_the_measured_thread_choice_is_never_slower_than_one(enabled, benchmark, tmp_path: Path,
                                                             seeds: str) -> None:
    def train(threads: int) -> float:
        out = tmp_path / f"t{threads}"
        stlc("train", "specs/two_wheeled_robot.stl", "--seeds", seeds, "--steps", 2000,
             "--eval-every", 2000, "--set", "eval_episodes=5", "--set", f"threads={threads}",
             "--progress", "none", "--out", out, "--overwrite")
        return rate(out)

    one = train(1)
    auto = benchmark.pedantic(lambda: train(0), rounds=1, iterations=1)
    benchmark.extra_info.update(auto_steps_per_s=auto, one_thread_steps_per_s=one, ratio=auto / one)
    print(f"\nseeds {seeds}: threads=0 (measured) {auto:.0f} vs threads=1 {one:.0f} env-steps/s")
    assert auto >= 0.9 * one
