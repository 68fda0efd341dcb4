"""Section V from a sweep folder: Figs. 3-6 with the authors' curves, the interval table, the claims.

    python examples/paper_section5/analyse.py ~/sweeps/s5            # a live sweep folder
    python examples/paper_section5/analyse.py examples/paper_section5/results --readme

DIR holds ``<preset>/<variant>/seed<k>/progress.csv`` (what ``stlc sweep`` writes for
``section5.toml``, or the committed ``results/``); the trials of ``beyond.toml`` (per-step random
delays, the Pendulum) may sit in the same folder (``random_delays/…``, ``pendulum/…``) or in their
own, given with ``--beyond``.  The authors' per-seed data (15 seeds, an
evaluation every 10,000 steps, row i at i·10,000 steps) are read from ``authors_results/``.
``--readme`` rewrites the parts of this folder's README between the ``results`` and the ``beyond``
markers.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.sweep.report import Curves, bootstrap_ci, evaluated_at as at, read_reference, read_sweep, write_results_block

HERE = Path(__file__).resolve().parent
AUTHORS = HERE / "authors_results"
VARIANTS = {  # stlc variant → (the authors' folder, label)
    "proposed": ("tau_delta_preprocess", "τd-MDP + preprocessing (proposed)"),
    "no_preprocess": ("tau_delta_nopreprocess", "τd-MDP, no preprocessing"),
    "tau_mdp": ("tau_preprocess", "τ-MDP + preprocessing"),
}
PRESETS = {"authors": "stlc, preset authors (their code)", "paper": "stlc, preset paper (the text)"}
CHECKPOINTS = (100_000, 200_000, 300_000, 400_000, 500_000, 600_000)
FIGURES = (  # (file, metric, variants), the paper's Sec. V.A and V.B
    ("fig3_learning_curves_delay.png", "returns", ("proposed", "tau_mdp")),
    ("fig4_success_delay.png", "success", ("proposed", "tau_mdp")),
    ("fig5_learning_curves_preprocess.png", "returns", ("proposed", "no_preprocess")),
    ("fig6_success_preprocess.png", "success", ("proposed", "no_preprocess")),
)
EARLY = 150_000
"""Claim 3 (the τ-MDP's return rises faster early) is judged on the mean return up to here."""
PENDULUM_CHECKPOINTS = (20_000, 40_000, 60_000, 80_000, 100_000)
"""The Pendulum pair's table rows (its trials are 100k steps, evaluated every 5k)."""


@dataclass(frozen=True)
class Pair:
    """Two curves compared in the beyond-the-paper block."""

    title: str
    key_a: tuple[str, str]
    label_a: str
    key_b: tuple[str, str]
    label_b: str
    steps: tuple[int, ...]
    figure: str
    note: str   # what to say while there are no trials


BEYOND = (
    Pair("Per-step random delays (d_sc, d_ca redrawn from [0, 5] at every step) against the fixed 3 + 4, "
     "proposed method, preset authors",
     ("authors", "proposed"), "fixed delays 3 + 4", ("random_delays", "proposed"), "per-step random delays",
     CHECKPOINTS, "fig7_random_delays.png", ""),
    Pair("A second plant: Pendulum-v1 balancing from near-upright starts, τd-MDP + preprocessing against "
     "the τ-MDP, preset authors, d_sc = 3, d_ca = 4",
     ("pendulum", "proposed"), "τd-MDP + preprocessing", ("pendulum", "tau_mdp"), "τ-MDP + preprocessing",
     PENDULUM_CHECKPOINTS, "fig8_pendulum.png", ""),
)
"""Item 4 of the Section V issue: each a pair of curves, compared checkpoint by checkpoint and,
at the last evaluation both reached on every seed, by the difference of their means."""


def load_trials(folder: Path) -> dict[tuple[str, str], Curves]:
    """(group, variant) → curves of the trials under ``folder`` (``<group>/<variant>/seed<k>``)."""
    out = {}
    for c in read_sweep(folder):
        group, _, variant = c.name.partition("/")
        out[(group, variant)] = c
    return out


def load(folder: Path) -> dict[tuple[str, str], Curves]:
    """(source, variant) → curves; source is a preset name, a group of beyond.toml or ``"published"``."""
    out = load_trials(folder)
    for variant, (theirs, _) in VARIANTS.items():
        out[("published", variant)] = read_reference(variant, AUTHORS / theirs)
    return out


def cell(v: np.ndarray) -> str:
    if v.size == 0:
        return "–"
    lo, hi = bootstrap_ci(v)
    return f"{v.mean():.2f} [{lo:.2f}, {hi:.2f}] (n={v.size})"


def overlap(a: np.ndarray, b: np.ndarray) -> str:
    """Whether the two 95% intervals overlap ("agree"), else which side is higher."""
    if a.size < 2 or b.size < 2:
        return "–"
    (alo, ahi), (blo, bhi) = bootstrap_ci(a), bootstrap_ci(b)
    return "agree" if alo <= bhi and blo <= ahi else ("stlc higher" if alo > bhi else "stlc lower")


def interval_table(data: dict[tuple[str, str], Curves]) -> str:
    lines = ["| variant | steps | " + " | ".join(PRESETS[p] for p in PRESETS) +
             " | authors' published 15 seeds | " + " | ".join(f"{p} vs published" for p in PRESETS) + " |",
             "|---|---|" + "---|" * (2 * len(PRESETS) + 1)]
    for variant, (_, label) in VARIANTS.items():
        for step in CHECKPOINTS:
            ours = [at(data[(p, variant)], step) if (p, variant) in data else np.zeros(0) for p in PRESETS]
            theirs = at(data[("published", variant)], step - 0)
            if all(o.size == 0 for o in ours):
                continue
            lines.append(f"| {label} | {step // 1000}k | " + " | ".join(cell(o) for o in ours) +
                         f" | {cell(theirs)} | " + " | ".join(overlap(o, theirs) for o in ours) + " |")
    return "\n".join(lines)


def per_seed_table(data: dict[tuple[str, str], Curves]) -> str:
    lines = ["| source | variant | last step (all seeds) | success per seed |", "|---|---|---|---|"]
    for (source, variant), c in sorted(data.items()):
        if source not in PRESETS or not c.steps.size:   # Section V's own trials (beyond.toml's: below)
            continue
        full = ~np.isnan(c.success).any(axis=0)
        if not full.any():
            continue
        last = int(np.flatnonzero(full)[-1])
        seeds = ", ".join(f"{s}: {v:.2f}" for s, v in zip(c.seeds, c.success[:, last]))
        lines.append(f"| {source} | {variant} | {int(c.steps[last]) // 1000}k | {seeds} |")
    return "\n".join(lines)


def difference_ci(a: np.ndarray, b: np.ndarray, samples: int = 10_000, seed: int = 0) -> tuple[float, float, float]:
    """Mean of a − mean of b with a 95% bootstrap interval (independent resampling of each)."""
    gen = np.random.default_rng(seed)
    da = gen.choice(a, (samples, a.size)).mean(axis=1)
    db = gen.choice(b, (samples, b.size)).mean(axis=1)
    lo, hi = np.quantile(da - db, [0.025, 0.975])
    return float(a.mean() - b.mean()), float(lo), float(hi)


MIN_SEEDS = 3
"""Fewer seeds than this on either side give the difference but no verdict (a bootstrap of one or
two seeds is no interval)."""


def verdict(a: np.ndarray, b: np.ndarray) -> str:
    """mean(a) − mean(b), its interval and what it says; no verdict on too few seeds."""
    d, lo, hi = difference_ci(a, b)
    if min(a.size, b.size) < MIN_SEEDS:
        return f"{d:+.2f} (n = {a.size} vs {b.size}: too few seeds for a verdict)"
    word = "holds" if lo > 0 else ("reversed" if hi < 0 else "not resolved (interval spans 0)")
    return f"{d:+.2f} [{lo:+.2f}, {hi:+.2f}]: {word} (n = {a.size} vs {b.size})"


def last_common(a: Curves, b: Curves) -> int | None:
    steps = [int(s) for s in set(a.steps) & set(b.steps)
             if not np.isnan(a.success[:, a.steps == s]).any() and not np.isnan(b.success[:, b.steps == s]).any()]
    return max(steps) if steps else None


def early_return(c: Curves) -> np.ndarray:
    """Per seed: the mean of the return curve over the evaluations up to EARLY steps."""
    keep = (c.steps > 0) & (c.steps <= EARLY)
    if not keep.any() or np.isnan(c.returns[:, keep]).any():
        return np.zeros(0)
    return c.returns[:, keep].mean(axis=1)


def claims(data: dict[tuple[str, str], Curves]) -> str:
    lines = ["| source | claim | difference of means [95% bootstrap interval] | at |", "|---|---|---|---|"]
    for source in (*PRESETS, "published"):
        p = data.get((source, "proposed"))
        for other, text in (("tau_mdp", "1. τd-MDP + preprocessing beats the τ-MDP in success"),
                            ("no_preprocess", "2. τd-MDP + preprocessing beats τd-MDP without preprocessing")):
            o = data.get((source, other))
            if p is None or o is None or (step := last_common(p, o)) is None:
                continue
            lines.append(f"| {source} | {text} | {verdict(at(p, step), at(o, step))} "
                         f"| {step // 1000}k |")
        t = data.get((source, "tau_mdp"))
        if p is not None and t is not None and early_return(t).size and early_return(p).size:
            lines.append(f"| {source} | 3. the τ-MDP's return rises faster early (mean return over "
                         f"the evaluations ≤ {EARLY // 1000}k) | "
                         f"{verdict(early_return(t), early_return(p))} | ≤ {EARLY // 1000}k |")
    return "\n".join(lines)


def figures(data: dict[tuple[str, str], Curves], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    styles = {"authors": "-", "paper": ":", "published": "--"}
    names = {"authors": "stlc (authors' code)", "paper": "stlc (paper's text)", "published": "authors' data"}
    written = []
    for name, metric, variants in FIGURES:
        fig, ax = plt.subplots(figsize=(6.6, 4.3))
        for i, variant in enumerate(variants):
            for source in ("authors", "paper", "published"):
                c = data.get((source, variant))
                if c is None or not c.steps.size:
                    continue
                band(ax, c, metric, f"C{i}", styles[source],
                     f"{names[source]}: {VARIANTS[variant][1]} ({len(c.seeds)} seeds)")
        written.append(save(fig, ax, out / name, metric, legend_size=6.5))
    return written


def band(ax: Any, c: Curves, metric: str, color: str, style: str, label: str) -> None:
    """Mean over seeds as a line, ± one std as a band (a success rate's kept inside [0, 1])."""
    values = c.success if metric == "success" else c.returns
    with np.errstate(all="ignore"):
        mean, std = np.nanmean(values, axis=0), np.nanstd(values, axis=0)
    ax.plot(c.steps / 1000, mean, style, color=color, label=label)
    lo, hi = mean - std, mean + std
    if metric == "success":
        lo, hi = np.clip(lo, 0, 1), np.clip(hi, 0, 1)
    ax.fill_between(c.steps / 1000, lo, hi, color=color, alpha=0.1)


def save(fig: Any, ax: Any, path: Path, metric: str, legend_size: float) -> Path:
    import matplotlib.pyplot as plt

    ax.set_xlabel("environment steps (×1000)")
    ax.set_ylabel("success rate" if metric == "success" else "mean discounted return")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend_size)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def per_seed(c: Curves, step: int) -> str:
    """``seed: success [best so far]`` for each seed of ``c`` at ``step``: a learned seed that dips
    at the one evaluation read shows as such, not as a seed that never learned."""
    upto = c.steps <= step
    col = int(np.flatnonzero(c.steps == step)[0])
    best = np.nanmax(c.success[:, upto], axis=1)
    return ", ".join(f"{s}: {v:.2f} [{b:.2f}]" for s, v, b in zip(c.seeds, c.success[:, col], best))


def beyond_report(data: dict[tuple[str, str], Curves]) -> str:
    """One table per pair of :data:`BEYOND` that has trials: success per checkpoint, the difference."""
    parts = []
    for pair in BEYOND:
        a, b = data.get(pair.key_a), data.get(pair.key_b)
        if b is None or a is None:
            parts.append(f"**{pair.title}.** No trials yet." + (f" {pair.note}" if pair.note else ""))
            continue
        lines = [f"**{pair.title}.**", "", f"| steps | {pair.label_a} | {pair.label_b} |", "|---|---|---|"]
        for s in pair.steps:
            va, vb = at(a, s), at(b, s)
            if va.size or vb.size:
                lines.append(f"| {s // 1000}k | {cell(va)} | {cell(vb)} |")
        common = last_common(a, b)
        if common is not None:
            lines += ["", f"{pair.label_a} − {pair.label_b}, success at {common // 1000}k: "
                          f"{verdict(at(a, common), at(b, common))}.", ""]
            lines += [f"Per seed, success at {common // 1000}k [best evaluation up to there]: "
                      + "; ".join(f"{label}: {per_seed(c, common)}" for label, c in
                                  ((pair.label_a, a), (pair.label_b, b))) + "."]
        parts.append("\n".join(lines))
    return "\n\n".join(parts) + "\n"


def beyond_figures(data: dict[tuple[str, str], Curves], out: Path) -> list[Path]:
    """Success of each :data:`BEYOND` pair, mean ± std over seeds (pairs without trials: none)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for pair in BEYOND:
        sides = [(data.get(pair.key_a), pair.label_a), (data.get(pair.key_b), pair.label_b)]
        if any(c is None or not c.steps.size for c, _ in sides):
            continue
        fig, ax = plt.subplots(figsize=(6.6, 4.3))
        for i, (c, label) in enumerate(sides):
            band(ax, c, "success", f"C{i}", "-", f"{label} ({len(c.seeds)} seeds)")
        ax.set_title(pair.title.split(",")[0].split(":")[0], fontsize=9)
        written.append(save(fig, ax, out / pair.figure, "success", legend_size=7))
    return written


def report(data: dict[tuple[str, str], Curves]) -> str:
    return (f"### Success rate: stlc's mean [95% bootstrap interval] beside the authors'\n\n"
            f"{interval_table(data)}\n\n### Per-seed success at the last step all seeds reached\n\n"
            f"{per_seed_table(data)}\n\n### The paper's three claims, on each source's data\n\n"
            f"{claims(data)}\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--figures", type=Path, default=HERE / "figures")
    parser.add_argument("--beyond", type=Path, help="beyond.toml's trials, if not in FOLDER")
    parser.add_argument("--readme", action="store_true", help="write the tables into README.md")
    args = parser.parse_args()
    data = load(args.folder)
    if args.beyond is not None:
        data.update(load_trials(args.beyond))
    text, beyond = report(data), beyond_report(data)
    for path in figures(data, args.figures) + beyond_figures(data, args.figures):
        print(path)
    print(text)
    print(beyond)
    if args.readme:
        write_results_block(HERE / "README.md", text)
        write_results_block(HERE / "README.md", beyond, name="beyond")


if __name__ == "__main__":
    main()
