"""How long the full benchmark grid takes, at the env-steps/s its methods were measured at.

The budgets of ``tasks.toml`` are sized so that every task × method × seed fits 12 hours of a
2-core machine (issue 30).  The methods differ several-fold in speed (stlc's default two 128-unit
layers, the paper's 256, SB3's Python loop), so one rate for all would misplan the grid: each
method's rate is the median of its committed trials on one CPU (final step / ``wall_time_s`` of
``results/<task>/<method>/seed<k>/progress.csv``, the CPU its run.json names, two trials side by
side), and a method with no trial yet on that CPU is planned at stlc's default's rate there times
the ratio the speed benchmark measured between them in one run on that CPU (``docs/speed.md``).
Machines differ about 2× (the two 'AMD EPYC' of docs/speed.md), so a plan names its CPU.

    python examples/benchmark/budgets.py        # hours of 2 cores on each CPU with default trials
"""
from __future__ import annotations

import csv
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from tasks import HERE, Task, load_tasks

RESULTS = HERE / "results"
CORES = 2
HOURS = 12.0
PLANNING_CPU = "AMD EPYC"
"""The CPU the plan is checked on: the one the benchmark's default, paper and τ-MDP trials first ran on
(AVX2; run.json's model name before stlc added the family to names without a model number)."""
SEEDS = {"default": 5, "paper": 3, "tau_mdp": 3, "sb3_taud": 3, "sb3_delayed": 3}
"""method → seeds a task (make_sweep.METHODS, baselines.py's seeds 0-2)."""
SPEED_RATIO = {
    "AMD EPYC": {"paper": 543 / 634, "sb3": 252 / 634},
    "AMD EPYC (family 26, model 2)": {"paper": 214 / 292, "sb3": 76 / 292},
}
"""CPU → a method's env-steps/s over stlc's default's in one run of tests/benchmarks/test_bench_defaults.py
on it (docs/speed.md): ``paper`` for --preset paper and the τ-MDP ablation (the same SAC), ``sb3`` for
SB3's SAC; used for a method until its trials land on that CPU."""
KIND = {"paper": "paper", "tau_mdp": "paper", "sb3_taud": "sb3", "sb3_delayed": "sb3"}
"""method → its row of :data:`SPEED_RATIO`."""


def trial_rate(progress: Path) -> float | None:
    """Env steps per second of wall time of one trial, or None if it has no timed row."""
    with progress.open(encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows or not rows[-1].get("wall_time_s") or not rows[-1].get("step"):
        return None
    seconds = float(rows[-1]["wall_time_s"])
    return int(float(rows[-1]["step"])) / seconds if seconds > 0 else None


def trial_cpu(folder: Path) -> str | None:
    """The CPU model name the trial's run.json records."""
    try:
        cpu = json.loads((folder / "run.json").read_text(encoding="utf-8")).get("cpu")
    except (OSError, ValueError):
        return None
    return cpu if isinstance(cpu, str) else None


def measured_rates(results: Path = RESULTS, cpu: str | None = PLANNING_CPU) -> dict[str, float]:
    """method → the median env-steps/s of its committed trials on ``cpu`` (None: on any CPU)."""
    rates: dict[str, list[float]] = {}
    for progress in results.glob("*/*/seed*/progress.csv"):
        rate = trial_rate(progress)
        if rate is not None and (cpu is None or trial_cpu(progress.parent) == cpu):
            rates.setdefault(progress.parent.parent.name, []).append(rate)
    return {method: statistics.median(values) for method, values in rates.items()}


def planning_rates(results: Path = RESULTS, cpu: str = PLANNING_CPU) -> dict[str, float]:
    """method → the env-steps/s the grid is planned at on ``cpu``: measured, else derived."""
    measured = measured_rates(results, cpu)
    if "default" not in measured:
        raise ValueError(f"no committed trial of stlc's default on {cpu!r} under {results}: nothing to plan from")
    rates = {}
    for method in SEEDS:
        if method in measured:
            rates[method] = measured[method]
        elif method in KIND and cpu in SPEED_RATIO:
            rates[method] = measured["default"] * SPEED_RATIO[cpu][KIND[method]]
        else:
            raise ValueError(f"method {method!r} has no committed trial on {cpu!r} and no planned ratio")
    return rates


def grid_hours(tasks: list[Task], rates: dict[str, float]) -> float:
    """Hours of ``CORES`` cores for every task × method × seed at ``rates``."""
    steps = sum(t.steps for t in tasks)
    core_seconds = sum(seeds * steps / rates[method] for method, seeds in SEEDS.items())
    return core_seconds / 3600 / CORES


def main() -> None:
    tasks = load_tasks()
    cpus = sorted({c for p in RESULTS.glob("*/default/seed*") if (c := trial_cpu(p))})
    for cpu in cpus:
        try:
            rates = planning_rates(cpu=cpu)
        except ValueError as exc:
            print(f"{cpu}: {exc}")
            continue
        measured = measured_rates(cpu=cpu)
        print(f"{cpu}{' (the plan)' if cpu == PLANNING_CPU else ''}:")
        for method, rate in rates.items():
            how = "measured" if method in measured else "planned from the default's"
            print(f"  {method:12s} {rate:6.0f} env-steps/s ({how}), {SEEDS[method]} seeds")
        print(f"  {sum(t.steps for t in tasks):,} steps a run over {len(tasks)} tasks: "
              f"{grid_hours(tasks, rates):.1f} h of {CORES} cores (limit {HOURS:g} h)")


if __name__ == "__main__":
    main()
