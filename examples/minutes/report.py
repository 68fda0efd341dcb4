"""Time to a controller (issue 32): per variant of a sweep, the minutes and env steps from the start of
``stlc train`` to the first evaluation with success ≥ 0.95, and a figure of success against minutes.

    python examples/minutes/report.py ~/sweeps/levers            # print the table
    python examples/minutes/report.py examples/minutes/results --readme   # and put it in README.md, figures/

A trial is ``DIR/<variant>/seed<k>/`` with stlc's progress.csv: its ``wall_time_s`` counts from the start
of the run, warm-up and evaluations included, so "minutes to ≥ 0.95" is what a user waits for.  A seed
that never reaches 0.95 counts as "never" and makes the worst seed "–" (no time can be quoted for it).
"held" is each seed's lowest success at the evaluations after its first ≥ 0.95 (the confirmation
protocol asks ≥ 0.8 there); env-steps/s is a trial's steps over its wall time (evaluations included);
the peak RSS is run.json's high-water mark of the trial's process (a Ray worker: Ray's own share included).
"""
from __future__ import annotations

import argparse
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.sweep.report import write_results_block
from stlc.training.run_dir import read_progress

HERE = Path(__file__).resolve().parent
README = HERE / "README.md"
TARGET = 0.95
XLIM_MINUTES = 6
"""The figure's span: where the first successes are (later minutes only show them held)."""

ORDER = ("default", "paper", "hidden128", "hidden64", "utd1", "batch128_utd1", "warmup2k", "nstep1",
         "confirm_hidden128")
"""The table's rows in this order (this folder's sweeps: the baseline, then each lever); others after."""

Rows = list[dict[str, Any]]


@dataclass(frozen=True)
class Seed:
    """One trial's numbers: ``first`` is its first evaluation ≥ TARGET (None: never)."""

    seed: int
    rows: Rows
    first: dict[str, Any] | None
    cpu: str
    peak_mib: float

    @property
    def held(self) -> float | None:
        """The lowest success after the first ≥ TARGET (None: never got there, or no later evaluation)."""
        if self.first is None:
            return None
        later = [r["success_rate"] for r in self.rows if r["step"] > self.first["step"]]
        return min(later) if later else None

    @property
    def rate(self) -> float:
        last = self.rows[-1]
        return last["step"] / last["wall_time_s"] if last["wall_time_s"] > 0 else math.nan


def load(root: Path) -> dict[str, list[Seed]]:
    """variant → its seeds, each with rows sorted by step; trials without an evaluation are left out."""
    out: dict[str, list[Seed]] = {}
    for csv in sorted(root.glob("**/seed*/progress.csv")):
        match = re.fullmatch(r"seed(\d+)", csv.parent.name)
        rows = sorted(read_progress(csv), key=lambda r: r["step"])
        if not match or not rows or "checkpoints" in csv.parts:
            continue
        first = next((r for r in rows if r["success_rate"] >= TARGET), None)
        run_json = csv.parent / "run.json"
        info = json.loads(run_json.read_text(encoding="utf-8")) if run_json.exists() else {}
        variant = csv.parent.parent.relative_to(root).as_posix()
        out.setdefault(variant, []).append(Seed(int(match.group(1)), rows, first, str(info.get("cpu", "")),
                                                float(info.get("peak_rss_mib") or math.nan)))
    rank = {name: i for i, name in enumerate(ORDER)}
    return dict(sorted(out.items(), key=lambda item: (rank.get(item[0], len(ORDER)), item[0])))


def _median_worst(values: list[float], never: int, fmt: str) -> str:
    if not values:
        return "–"
    worst = "never" if never else format(max(values), fmt)
    return f"{format(float(np.median(values)), fmt)} [{worst}]"


def row(variant: str, seeds: list[Seed]) -> list[str]:
    firsts = [s.first for s in seeds if s.first is not None]
    never = len(seeds) - len(firsts)
    minutes = [first["wall_time_s"] / 60 for first in firsts]
    steps = [first["step"] / 1000 for first in firsts]
    held = [h for s in seeds if (h := s.held) is not None]
    last_step = min(s.rows[-1]["step"] for s in seeds)
    final = [next(r for r in reversed(s.rows) if r["step"] <= last_step)["success_rate"] for s in seeds]
    return [f"`{variant}`", f"{len(seeds)}",
            _median_worst(minutes, never, ".1f"), _median_worst(steps, never, ".0f"), f"{never}",
            "–" if not held else f"{min(held):.2f}",
            f"{np.mean(final):.2f} [{min(final):.2f}] @ {last_step / 1000:.0f}k",
            f"{np.nanmedian([s.rate for s in seeds]):.0f}",
            "–" if all(math.isnan(s.peak_mib) for s in seeds) else f"{np.nanmax([s.peak_mib for s in seeds]):.0f}"]


def table(results: dict[str, list[Seed]]) -> str:
    head = ["variant", "seeds", f"minutes to ≥ {TARGET}: median [worst]",
            f"k env steps to ≥ {TARGET}: median [worst]", "never", "held (worst seed)",
            "success: mean [worst] at the last step all reached", "env-steps/s (median)",
            "peak RSS, MiB (largest)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row(v, s)) + " |" for v, s in results.items()]
    cpus = sorted({s.cpu for seeds in results.values() for s in seeds if s.cpu})
    lines += ["", f"CPU: {', '.join(cpus) or 'unrecorded'}; one trial per core, 1 torch thread."]
    return "\n".join(lines)


def figure(results: dict[str, list[Seed]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for k, (variant, seeds) in enumerate(results.items()):
        for i, s in enumerate(seeds):
            ax.plot([r["wall_time_s"] / 60 for r in s.rows], [r["success_rate"] for r in s.rows],
                    color=f"C{k % 10}", alpha=0.5, lw=1, label=variant if i == 0 else None)
    ax.axvline(3, color="k", ls=":", lw=1)
    ax.axhline(TARGET, color="k", ls=":", lw=1)
    ax.set(xlabel="minutes since the start of stlc train (one core)", ylabel="success rate",
           ylim=(-0.02, 1.02), xlim=(0, XLIM_MINUTES), title="the paper's task: success against wall-clock time")
    ax.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("results", type=Path, help="DIR/<variant>/seed<k>/progress.csv")
    parser.add_argument("--readme", action="store_true",
                        help="also write the table into README.md between its report markers, the figure to figures/")
    args = parser.parse_args(argv)
    results = load(args.results)
    if not results:
        parser.error(f"{args.results}: no trials with an evaluation (no */seed<k>/progress.csv rows)")
    text = table(results)
    if args.readme:
        figure(results, HERE / "figures" / "minutes.png")
        text += "\n\n![success against minutes](figures/minutes.png)"
        write_results_block(README, text + "\n", name="report")
    print(text)
    return text


if __name__ == "__main__":
    main()
