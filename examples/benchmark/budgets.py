"""How long the full benchmark grid takes, at the env-steps/s its methods were measured at.

The budgets of ``tasks.toml`` are sized so that every task × method × seed fits 12 hours of a
2-core machine (issue 30).  The methods differ several-fold in speed (stlc's default two 128-unit
layers, the paper's 256, SB3's Python loop), so one rate for all would misplan the grid: each
method's rate is the median of its committed trials (final step / ``wall_time_s`` of
``results/<task>/<method>/seed<k>/progress.csv``, two trials side by side on the machine that ran
them), and a method with no trial yet is planned at stlc's default's rate times the ratio the
speed benchmark measured between them in one run (``docs/speed.md``).

    python examples/benchmark/budgets.py        # hours of 2 cores, and each method's rate
"""
from __future__ import annotations

import csv
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from tasks import HERE, Task, load_tasks

RESULTS = HERE / "results"
CORES = 2
HOURS = 12.0
SEEDS = {"default": 5, "paper": 3, "tau_mdp": 3, "sb3_taud": 3, "sb3_delayed": 3}
"""method → seeds a task (make_sweep.METHODS, baselines.py's seeds 0-2)."""
UNMEASURED_RATIO = {"sb3_taud": 76 / 292, "sb3_delayed": 76 / 292}
"""method → its env-steps/s over stlc's default's, until a trial of it is committed: SB3's SAC at
76 against the default's 292 in one run of tests/benchmarks/test_bench_defaults.py (AMD EPYC,
family 26, 2026-12-25; docs/speed.md)."""


def trial_rate(progress: Path) -> float | None:
    """Env steps per second of wall time of one finished-or-not trial, or None if it has no row."""
    with progress.open(encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows or not rows[-1].get("wall_time_s"):
        return None
    seconds = float(rows[-1]["wall_time_s"])
    return int(float(rows[-1]["step"])) / seconds if seconds > 0 else None


def measured_rates(results: Path = RESULTS) -> dict[str, float]:
    """method → the median env-steps/s of its committed trials (methods with none are absent)."""
    rates: dict[str, list[float]] = {}
    for progress in results.glob("*/*/seed*/progress.csv"):
        rate = trial_rate(progress)
        if rate is not None:
            rates.setdefault(progress.parent.parent.name, []).append(rate)
    return {method: statistics.median(values) for method, values in rates.items()}


def planning_rates(results: Path = RESULTS) -> dict[str, float]:
    """method → the env-steps/s the grid is planned at: measured, else derived from the default's."""
    measured = measured_rates(results)
    if "default" not in measured:
        raise ValueError(f"no committed trial of stlc's default under {results}: nothing to plan from")
    rates = {}
    for method in SEEDS:
        if method in measured:
            rates[method] = measured[method]
        elif method in UNMEASURED_RATIO:
            rates[method] = measured["default"] * UNMEASURED_RATIO[method]
        else:
            raise ValueError(f"method {method!r} has no committed trial and no planned ratio")
    return rates


def grid_hours(tasks: list[Task], rates: dict[str, float]) -> float:
    """Hours of ``CORES`` cores for every task × method × seed at ``rates``."""
    steps = sum(t.steps for t in tasks)
    core_seconds = sum(seeds * steps / rates[method] for method, seeds in SEEDS.items())
    return core_seconds / 3600 / CORES


def main() -> None:
    tasks = load_tasks()
    rates = planning_rates()
    measured = measured_rates()
    for method, rate in rates.items():
        how = "measured" if method in measured else "planned from the default's"
        print(f"{method:12s} {rate:6.0f} env-steps/s ({how}), {SEEDS[method]} seeds")
    print(f"{sum(t.steps for t in tasks):,} steps a run over {len(tasks)} tasks: "
          f"{grid_hours(tasks, rates):.1f} h of {CORES} cores (limit {HOURS:g} h)")


if __name__ == "__main__":
    main()
