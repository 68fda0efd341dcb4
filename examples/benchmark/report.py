"""The benchmark's results as one markdown table and one figure per task (issue 30, deliverable 2).

    python examples/benchmark/report.py RESULTS_DIR            # print the tables
    python examples/benchmark/report.py RESULTS_DIR --readme   # and put them in README.md, figures/

``RESULTS_DIR/<task>/<method>/seed<k>/progress.csv`` is stlc's progress.csv (stlc's three methods
and the SB3 baselines of ``baselines.py`` write the same file); each task's budget is ``tasks.toml``'s.
A seed's success at a fraction f of the budget is its evaluation at the largest step ≤ f·budget,
counted only once the seed has run that far; means carry a 95 % bootstrap interval over seeds.
"""
from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from tasks import Task, load_tasks

from stlc.sweep.report import write_results_block
from stlc.training.run_dir import read_progress

HERE = Path(__file__).resolve().parent
README = HERE / "README.md"
METHODS = ("default", "paper", "tau_mdp", "sb3_taud", "sb3_delayed")
FRACTIONS = (0.25, 0.5, 0.75, 1.0)
TARGET = 0.9
RESAMPLES, RNG_SEED = 10_000, 0

Rows = list[dict[str, Any]]
Results = dict[str, dict[str, dict[int, Rows]]]   # task → method → seed → rows by step


@dataclass(frozen=True)
class Summary:
    """One method on one task: the numbers of its table row."""

    method: str
    finished: int
    seeds: int
    success: tuple[tuple[float, float, float, int] | None, ...]   # per fraction: mean, lo, hi, n seeds
    worst: tuple[float, int] | None                                 # success at the budget, seed
    steps_to_target: float | None                                   # medians over the seeds that got there
    minutes_to_target: float | None
    never: int


def load_results(root: Path) -> Results:
    results: Results = {}
    for csv in sorted(root.glob("*/*/seed*/progress.csv")):
        match = re.fullmatch(r"seed(\d+)", csv.parent.name)
        rows = read_progress(csv)
        if match and rows:
            task, method = csv.parent.parent.parent.name, csv.parent.parent.name
            rows.sort(key=lambda r: r["step"])
            results.setdefault(task, {}).setdefault(method, {})[int(match.group(1))] = rows
    return results


def bootstrap(values: list[float]) -> tuple[float, float, float]:
    """The mean and a 95 % percentile-bootstrap interval over ``values``."""
    x = np.asarray(values, dtype=float)
    idx = np.random.default_rng(RNG_SEED).integers(0, len(x), size=(RESAMPLES, len(x)))
    lo, hi = np.percentile(x[idx].mean(axis=1), [2.5, 97.5])
    return float(x.mean()), float(lo), float(hi)


def at_step(rows: Rows, limit: float) -> dict[str, Any] | None:
    """The evaluation at the largest step ≤ ``limit``, or None if the seed has not run that far."""
    if rows[-1]["step"] < limit:
        return None
    before = [r for r in rows if r["step"] <= limit]
    return before[-1] if before else None


def summarise(method: str, seeds: dict[int, Rows], budget: int) -> Summary:
    success: list[tuple[float, float, float, int] | None] = []
    for fraction in FRACTIONS:
        values = [row["success_rate"] for rows in seeds.values() if (row := at_step(rows, fraction * budget))]
        success.append((*bootstrap(values), len(values)) if values else None)
    final = [(row["success_rate"], seed) for seed, rows in seeds.items() if (row := at_step(rows, budget))]
    first = [next((r for r in rows if r["success_rate"] >= TARGET), None) for rows in seeds.values()]
    hit = [r for r in first if r is not None]
    return Summary(
        method=method, finished=sum(rows[-1]["step"] >= budget for rows in seeds.values()), seeds=len(seeds),
        success=tuple(success), worst=min(final) if final else None,
        steps_to_target=float(np.median([r["step"] for r in hit])) if hit else None,
        minutes_to_target=float(np.median([r["wall_time_s"] for r in hit])) / 60 if hit else None,
        never=len(first) - len(hit))


def table(task: Task, summaries: list[Summary], missing: list[str]) -> str:
    head = ["method", "seeds (finished/all)", *(f"success @ {f:.0%}" for f in FRACTIONS),
            "worst seed @ 100%", f"steps to ≥ {TARGET}", f"minutes to ≥ {TARGET}", "never"]
    lines = [f"### `{task.name}` (budget {task.steps:,} steps)", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summaries:
        cells = [f"`{s.method}`", f"{s.finished}/{s.seeds}"]
        for cell in s.success:
            if cell is None:
                cells.append("–")
            else:
                mean, lo, hi, n = cell
                cells.append(f"{mean:.2f} [{lo:.2f}, {hi:.2f}]" + (f" (n={n})" if n < s.seeds else ""))
        cells.append("–" if s.worst is None else f"{s.worst[0]:.2f} (seed {s.worst[1]})")
        cells.append("–" if s.steps_to_target is None else f"{s.steps_to_target:,.0f}")
        cells.append("–" if s.minutes_to_target is None else f"{s.minutes_to_target:.1f}")
        cells.append(f"{s.never}/{s.seeds}")
        lines.append("| " + " | ".join(cells) + " |")
    if missing:
        lines += ["", "No results for " + ", ".join(f"`{m}`" for m in missing) + "."]
    return "\n".join(lines)


def figure(task: Task, methods: dict[str, dict[int, Rows]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for k, (method, seeds) in enumerate(methods.items()):
        colour = f"C{k}"
        by_step: dict[int, list[float]] = {}
        for rows in seeds.values():
            ax.plot([r["step"] for r in rows], [r["success_rate"] for r in rows], color=colour, alpha=0.2, lw=1)
            for r in rows:
                by_step.setdefault(int(r["step"]), []).append(r["success_rate"])
        steps = sorted(by_step)
        ax.plot(steps, [np.mean(by_step[s]) for s in steps], color=colour, lw=2, label=method)
    ax.set(title=task.name, xlabel="env steps", ylabel="success rate", ylim=(-0.02, 1.02), xlim=(0, task.steps))
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def report(root: Path, tasks: list[Task], figures: Path | None = None) -> str:
    """The markdown of every task with results; with ``figures`` also ``figures/<task>.png``."""
    results = load_results(root)
    parts, absent = [], [t.name for t in tasks if t.name not in results]
    for t in tasks:
        if t.name not in results:
            continue
        found = results[t.name]
        order = [m for m in METHODS if m in found] + sorted(set(found) - set(METHODS))
        summaries = [summarise(m, found[m], t.steps) for m in order]
        parts.append(table(t, summaries, [m for m in METHODS if m not in found]))
        if figures is not None:
            figure(t, {m: found[m] for m in order}, figures / f"{t.name}.png")
            parts.append(f"\n![{t.name}](figures/{t.name}.png)")
    if absent:
        parts.append("No results for the tasks " + ", ".join(f"`{n}`" for n in absent) + ".")
    return "\n\n".join(parts)


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("results", type=Path, help="RESULTS_DIR/<task>/<method>/seed<k>/progress.csv")
    parser.add_argument("--readme", action="store_true",
                        help="also write the tables into README.md between its report markers, figures to figures/")
    args = parser.parse_args(argv)
    text = report(args.results, load_tasks(), README.parent / "figures" if args.readme else None)
    print(text)
    if args.readme:
        write_results_block(README, text + "\n", name="report")
    return text


if __name__ == "__main__":
    main()
