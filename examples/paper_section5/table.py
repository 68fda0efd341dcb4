"""Print the results table (mean success over seeds at 100k, 200k, ... steps, best, final).

    python examples/paper_section5/table.py RUNS_DIR

One row per variant for stlc (from RUNS_DIR/<variant>/progress.csv) and one for the
authors' published results (``authors_results/``), in Markdown.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from figures import VARIANTS, read_authors, read_stlc

CHECKPOINTS = (100_000, 200_000, 300_000, 400_000, 500_000, 600_000)


def summarise(steps: np.ndarray, values: np.ndarray) -> list[str]:
    mean = values.mean(axis=0)
    cells = []
    for step in CHECKPOINTS:
        hit = np.flatnonzero(steps == step)
        cells.append(f"{mean[hit[0]]:.2f}" if hit.size else "–")
    best = int(mean.argmax())
    cells.append(f"{mean[best]:.3f} @ {steps[best] // 1000}k")
    final = values[:, -1]
    cells.append(f"{final.mean():.2f} ± {final.std():.2f} @ {steps[-1] // 1000}k")
    cells.append(f"{final.min():.2f}")
    return cells


def table(runs: Path) -> str:
    head = ["variant", "source", "seeds"] + [f"{s // 1000}k" for s in CHECKPOINTS] + [
        "best mean", "final (mean ± std)", "worst seed (final)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for variant, label in VARIANTS.items():
        sources = [("authors", read_authors(variant, "success"))]
        if (runs / variant / "progress.csv").exists():
            sources.insert(0, ("stlc", read_stlc(runs / variant, "success")))
        for source, (steps, values) in sources:
            row = [label, source, str(values.shape[0])] + summarise(steps, values)
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    print(table(parser.parse_args().runs))


if __name__ == "__main__":
    main()
