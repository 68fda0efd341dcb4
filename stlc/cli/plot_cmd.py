"""``stlc plot DIR... --out fig.png``: learning curves and success rates, mean ± std.

Each DIR is a run folder (all its seeds pooled); DIRs given the same ``--label``
pool into one curve, as the paper's Figs. 3–6 pool their seeds.  ``--overlay
FOLDER[=LABEL]`` adds per-seed CSVs from elsewhere (the authors' published
``success<k>.csv``/``returns<k>.csv``, one evaluation per row).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stlc.errors import UsageError


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "plot", help="learning curves and success rates of runs (PNG)",
        description="Plot the mean discounted return and the success rate against steps, "
                    "mean ± std over seeds and runs.")
    p.add_argument("runs", nargs="+", metavar="DIR", help="run folders (with progress.csv)")
    p.add_argument("--out", default="learning_curves.png", metavar="PNG")
    p.add_argument("--label", action="append", default=[], metavar="NAME",
                   help="one per DIR (repeat); DIRs with the same label are pooled")
    p.add_argument("--overlay", action="append", default=[], metavar="FOLDER[=LABEL]",
                   help="per-seed CSVs to overlay (e.g. ../shared/paper-results/tau_delta_preprocess)")
    p.add_argument("--overlay-every", type=int, default=10_000, metavar="STEPS",
                   help="steps between the overlay's rows (default 10000, the paper's)")
    p.add_argument("--title")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stlc.training.plots import csv_curve, plot_curves, runs_curve

    if args.label and len(args.label) != len(args.runs):
        raise UsageError(f"--label given {len(args.label)} times for {len(args.runs)} run folders; "
                         "give one per DIR or none")
    labels = args.label or [Path(d).name or str(d) for d in args.runs]
    groups: dict[str, list[Path]] = {}
    for label, run_dir in zip(labels, args.runs):
        path = Path(run_dir)
        if not (path / "progress.csv").is_file():
            raise UsageError(f"{path}: no progress.csv (not a run folder, or no evaluation yet)")
        groups.setdefault(label, []).append(path)
    curves = [runs_curve(label, dirs) for label, dirs in groups.items()]
    for item in args.overlay:
        folder, _, label = item.partition("=")
        if not Path(folder).is_dir():
            raise UsageError(f"--overlay {folder}: not a folder")
        curves.append(csv_curve(label or Path(folder).name, Path(folder), args.overlay_every))
    out = plot_curves(curves, Path(args.out), args.title)
    print(f"wrote {out}", file=sys.stderr)
    return 0
