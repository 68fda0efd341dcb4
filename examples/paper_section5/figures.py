"""Draw the paper's Figs. 3-6 from stlc runs, with the authors' published curves overlaid.

    python examples/paper_section5/figures.py RUNS_DIR [--out FIG_DIR]

RUNS_DIR holds one run folder per variant (``tau_delta_preprocess``,
``tau_delta_nopreprocess``, ``tau_preprocess``), each with the ``progress.csv``
that ``stlc train --seeds ...`` writes (one row per evaluation and seed).
The authors' per-seed results (15 seeds, one evaluation every 10,000 steps) are
read from ``authors_results/`` next to this file, a copy of their repository's
data (pondbooks/STL_SAC_NCSs_Ver2, MIT licence); row i is taken to be the
evaluation at i·10,000 steps (row 0: the untrained policy), as in their README's table.
"""
from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
AUTHORS = HERE / "authors_results"
VARIANTS = {
    "tau_delta_preprocess": "τd-MDP + preprocessing (proposed)",
    "tau_delta_nopreprocess": "τd-MDP, no preprocessing",
    "tau_preprocess": "τ-MDP + preprocessing",
}
# (figure file, metric, variants compared) following the paper's Sec. V.A and V.B
FIGURES = (
    ("fig3_learning_curves_delay.png", "return", ("tau_delta_preprocess", "tau_preprocess")),
    ("fig4_success_delay.png", "success", ("tau_delta_preprocess", "tau_preprocess")),
    ("fig5_learning_curves_preprocess.png", "return", ("tau_delta_preprocess", "tau_delta_nopreprocess")),
    ("fig6_success_preprocess.png", "success", ("tau_delta_preprocess", "tau_delta_nopreprocess")),
)


def read_authors(variant: str, metric: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values[seed, eval]) from the authors' ``success<k>.csv``/``returns<k>.csv``."""
    prefix = "success" if metric == "success" else "returns"
    runs = []
    for path in sorted((AUTHORS / variant).glob(f"{prefix}*.csv")):
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))[1:]
        runs.append([float(r[1]) for r in rows])
    values = np.array(runs)
    steps = np.arange(values.shape[1]) * 10_000
    return steps, values


def read_stlc(run_dir: Path, metric: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values[seed, eval]) from an stlc run's ``progress.csv``."""
    column = "success_rate" if metric == "success" else "return_mean"
    per_seed: dict[str, dict[int, float]] = defaultdict(dict)
    with open(run_dir / "progress.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            per_seed[row.get("seed", "0")][int(row["step"])] = float(row[column])
    steps = sorted(set.intersection(*(set(v) for v in per_seed.values())))
    values = np.array([[per_seed[s][k] for k in steps] for s in sorted(per_seed)])
    return np.array(steps), values


def band(ax, steps, values, label, style) -> None:
    mean, std = values.mean(axis=0), values.std(axis=0)
    ax.plot(steps, mean, style, label=f"{label} (n={values.shape[0]})")
    ax.fill_between(steps, mean - std, mean + std, alpha=0.15, color=ax.lines[-1].get_color())


def draw(runs: Path, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, metric, variants in FIGURES:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for variant in variants:
            if (runs / variant / "progress.csv").exists():
                band(ax, *read_stlc(runs / variant, metric), f"stlc: {VARIANTS[variant]}", "-")
            band(ax, *read_authors(variant, metric), f"authors: {VARIANTS[variant]}", "--")
        ax.set_xlabel("environment steps")
        ax.set_ylabel("success rate" if metric == "success" else "mean discounted return")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        written.append(out / name)
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    for path in draw(args.runs, args.out or args.runs / "figures"):
        print(path)


if __name__ == "__main__":
    main()
