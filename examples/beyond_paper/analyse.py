"""The ablation table and figure of the beyond-the-paper screen, from a sweep folder.

    python examples/beyond_paper/analyse.py ~/sweeps/screen                 # a live sweep folder
    python examples/beyond_paper/analyse.py examples/beyond_paper/results --readme

DIR holds ``<candidate>/seed<k>/progress.csv`` (what ``stlc sweep`` writes for ``screen.toml``, or
the committed ``results/``).  Per candidate: mean and worst-seed success at 50k … 300k, the first
evaluation at which every seed is ≥ 0.8 (and whether all stay there), each seed's first evaluation
≥ 0.8, how often a seed falls below 0.8 after it, env-steps/s and wall time per trial, the cost of
a step relative to the baseline arm, and
the issue's target — mean ≥ 0.95 with every seed ≥ 0.8 at an evaluation ≤ 150k, every seed ≥ 0.8
at every later one up to 300k.
``--readme`` rewrites the part of this folder's README between the ``results`` markers.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from stlc.sweep.report import Curves, evaluated_at, read_reference, read_sweep, write_results_block

HERE = Path(__file__).resolve().parent
BASELINE = "authors"
HEADLINE = HERE.parent / "minutes" / "results" / "confirm_hidden128"
"""Today's defaults on 10 fresh seeds (examples/minutes/confirm_hidden128.toml; this folder's own
confirmation of the defaults before, confirm_pink, is a row of its table): the headline figure's
stlc curve, drawn whichever folder is analysed."""
CONFIRM_SEEDS = 10
AUTHORS_RESULTS = HERE.parent / "paper_section5" / "authors_results" / "tau_delta_preprocess"
SECTION5_RESULTS = HERE.parent / "paper_section5" / "results"
CHECKS = {"confirm_tau_mdp": ("the τ-MDP ablation (no past actions in the state)", "authors/tau_mdp"),
          "confirm_random_delays": ("per-step random delays, d_sc, d_ca ∈ [0, 5]", "random_delays/proposed")}
"""checks.toml's arms, what each changes, and the Section V variant (authors' preset, same seeds and
setting, 600k) it is compared with."""
CHECK_SEEDS = 5
"""Seeds per arm of checks.toml (0–4, Section V's): a table of fewer says how many have finished."""
COLUMNS = (50_000, 100_000, 150_000, 200_000, 300_000)
FLOOR, MEAN, BY, UNTIL = 0.8, 0.95, 150_000, 300_000
"""The target: every seed ≥ FLOOR and the mean ≥ MEAN at an evaluation ≤ BY, then every seed ≥ FLOOR to UNTIL."""


def complete(c: Curves) -> np.ndarray:
    """Indices of the steps every seed has reached."""
    return np.flatnonzero(~np.isnan(c.success).any(axis=0))


def worst_after(c: Curves, step: int, until: int | None = None) -> float:
    """The lowest success of any seed at any evaluation after ``step`` (up to ``until``), counting
    the evaluations of seeds that are ahead of the others too; +inf if there are none."""
    later = (c.steps > step) & (c.steps <= (until if until is not None else c.steps.max(initial=0)))
    values = c.success[:, later]
    values = values[~np.isnan(values)]
    return float(values.min()) if values.size else float("inf")


def first_all_above(c: Curves, floor: float = FLOOR) -> tuple[int | None, bool]:
    """The first step (all seeds evaluated) at which every seed is ≥ ``floor``, and whether every
    seed stays ≥ it at every later evaluation (None, False if it never happens)."""
    idx = complete(c)
    ok = (c.success[:, idx] >= floor).all(axis=0)
    if not ok.any():
        return None, False
    first = int(c.steps[idx[int(np.argmax(ok))]])
    return first, worst_after(c, first) >= floor


def first_per_seed(c: Curves, floor: float = FLOOR) -> list[int | None]:
    """Each seed's first evaluation with success ≥ ``floor`` (None: not yet): where the seeds of a
    candidate learn, seed by seed, which a mean over five seeds hides."""
    out: list[int | None] = []
    for row in c.success:
        hit = np.flatnonzero(row >= floor)   # NaN compares False: evaluations not yet made
        out.append(int(c.steps[hit[0]]) if hit.size else None)
    return out


def falls(c: Curves, floor: float = FLOOR) -> tuple[int, int]:
    """(evaluations below ``floor`` after a seed's first one at or above it, seeds with any): how
    often learned seeds fall, the instability the target's "stays ≥ 0.8" asks to remove."""
    count, seeds = 0, 0
    for row, first in zip(c.success, first_per_seed(c, floor)):
        if first is None:
            continue
        below = int(np.sum(row[c.steps > first] < floor))   # NaN: not evaluated yet, not counted
        count, seeds = count + below, seeds + (below > 0)
    return count, seeds


def per_seed_cell(c: Curves) -> str:
    """``seed:step in k`` for each seed; ``never`` once a seed has reached its last step without,
    ``…`` while it is still training."""
    return " ".join(f"{seed}:" + (f"{step / 1000:g}" if step is not None else "never" if ended else "…")
                    for seed, ended, step in zip(c.seeds, c.finished(), first_per_seed(c)))


def target(c: Curves) -> str:
    """Whether the issue's target is met, and where; "open" while the seeds have not reached 300k."""
    idx = complete(c)
    steps, succ = c.steps[idx], c.success[:, idx]
    early = steps[(steps <= BY) & (succ.min(axis=0) >= FLOOR) & (succ.mean(axis=0) >= MEAN)]
    if early.size == 0:
        return "no" if steps.size and steps.max() >= BY else "open"
    kept = [int(s) for s in early if worst_after(c, int(s), UNTIL) >= FLOOR]
    if not kept:
        return f"no (met at {int(early[0]) // 1000}k, a seed fell below {FLOOR} later)"
    if steps.max() < UNTIL:
        return f"so far (met at {kept[0] // 1000}k)"
    if len(c.seeds) < CONFIRM_SEEDS:   # the target counts ≥ 10 seeds: fewer are a partial answer
        return f"so far (met at {kept[0] // 1000}k on {len(c.seeds)} of {CONFIRM_SEEDS} seeds)"
    return f"yes, at {kept[0] // 1000}k"


def cell(c: Curves, step: int) -> str:
    v = evaluated_at(c, step)
    if v.size == 0:
        return "–"
    few = "" if v.size == len(c.seeds) else f", n={v.size}"
    return f"{v.mean():.2f} [{v.min():.2f}{few}]"


def cost_cell(base: Curves | None, base_rate: float, c: Curves, rate: float) -> str:
    """The baseline's env-steps/s over the candidate's, where both ran on the same CPU (run.json's
    ``cpu``; trials from before stlc recorded it count as one unnamed CPU)."""
    if not (rate == rate and base_rate == base_rate) or base is None:
        return "–"
    if set(c.cpus) != set(base.cpus):
        return "– (other CPU: " + ", ".join(sorted({cpu or "unrecorded" for cpu in c.cpus})) + ")"
    return f"{base_rate / rate:.2f}×"


def ablation_table(curves: list[Curves]) -> str:
    base = next((c for c in curves if c.name == BASELINE), None)
    base_rate = float(np.nanmedian(base.rate)) if base is not None and base.rate.size else float("nan")
    head = ["candidate", "seeds"] + [f"{s // 1000}k" for s in COLUMNS] + [
        f"every seed ≥ {FLOOR} from", f"seed: first ≥ {FLOOR} (k steps)",
        f"falls below {FLOOR} after (evaluations, seeds)", "env-steps/s", "wall / trial", "cost per step", "target"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in curves:
        first, stays = first_all_above(c)
        rate = float(np.nanmedian(c.rate)) if c.rate.size else float("nan")
        wall = float(np.nanmedian(c.wall)) if c.wall.size else float("nan")
        row = [c.name, f"{c.done()}/{len(c.seeds)}", *(cell(c, s) for s in COLUMNS),
               "never" if first is None else f"{first // 1000}k" + ("" if stays else " (not kept)"),
               per_seed_cell(c), "{} ({})".format(*falls(c)),
               f"{rate:.0f}" if rate == rate else "–", f"{wall / 60:.0f} min" if wall == wall else "–",
               cost_cell(base, base_rate, c, rate), target(c)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def checks_table(curves: list[Curves], section5: list[Curves]) -> str:
    """checks.toml's arms beside the authors' preset on the same setting and seeds ("" if none ran)."""
    ours = {c.name: c for c in curves}
    theirs = {c.name: c for c in section5}
    head = ["setting", "learner", "seeds"] + [f"{s // 1000}k" for s in COLUMNS] + [
        f"seed: first ≥ {FLOOR} (k steps)", f"falls below {FLOOR} after (evaluations, seeds)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for arm, (setting, reference) in CHECKS.items():
        if arm not in ours:
            continue
        for label, c in (("stlc's default", ours[arm]), ("`--preset authors`", theirs.get(reference))):
            if c is None:
                continue
            planned = max(len(c.seeds), CHECK_SEEDS if c is ours[arm] else 0)
            lines.append("| " + " | ".join([setting, label, f"{c.done()}/{planned}",
                                            *(cell(c, s) for s in COLUMNS), per_seed_cell(c),
                                            "{} ({})".format(*falls(c))]) + " |")
    return "\n".join(lines) if len(lines) > 2 else ""


def figure(curves: list[Curves], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.8, 4.3))
    for i, c in enumerate(curves):
        idx = complete(c)
        if idx.size == 0:
            continue
        x, succ = c.steps[idx] / 1000, c.success[:, idx]
        ax.plot(x, succ.mean(axis=0), color=f"C{i}", lw=2 if c.name == BASELINE else 1.4,
                label=f"{c.name} ({len(c.seeds)} seeds): mean")
        ax.plot(x, succ.min(axis=0), ":", color=f"C{i}", lw=1)
    ax.axhline(MEAN, color="0.5", lw=0.8, ls="--")
    ax.axvline(BY / 1000, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("environment steps (×1000)")
    ax.set_ylabel("success rate (solid: mean, dotted: worst seed)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def seeds_figure(curves: list[Curves], path: Path) -> Path:
    """One panel per candidate, one line per seed, the baseline's mean in grey behind each: where
    a five-seed mean hides whether one seed lags or every seed is slow."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = next((c for c in curves if c.name == BASELINE), None)
    cols = min(4, max(1, len(curves)))
    rows = -(-len(curves) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.0 * cols, 2.3 * rows), sharex=True, sharey=True,
                             squeeze=False)
    for ax, c in zip(axes.flat, curves):
        if base is not None and base is not c and complete(base).size:
            idx = complete(base)
            ax.plot(base.steps[idx] / 1000, base.success[:, idx].mean(axis=0), color="0.7", lw=2.2,
                    label=f"{BASELINE}: mean")
        for k, (seed, row) in enumerate(zip(c.seeds, c.success)):
            have = ~np.isnan(row)
            ax.plot(c.steps[have] / 1000, row[have], color=f"C{k}", lw=1, label=f"seed {seed}")
        ax.axhline(FLOOR, color="0.5", lw=0.6, ls=":")
        ax.axvline(BY / 1000, color="0.5", lw=0.6, ls="--")
        ax.set_title(c.name, fontsize=9)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(curves):]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("env steps (×1000)", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("success rate", fontsize=8)
    axes.flat[0].legend(fontsize=6, loc="upper left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_seeds_and_mean(ax, c: Curves, colour: str, label: str, until: int) -> None:
    """Each seed of ``c`` a thin line, the mean over the seeds that have all been evaluated a thick
    one, up to ``until`` steps: a mean alone hides a seed that never learns."""
    keep = c.steps <= until
    for row in c.success[:, keep]:
        have = ~np.isnan(row)
        ax.plot(c.steps[keep][have] / 1000, row[have], color=colour, lw=0.6, alpha=0.45)
    idx = complete(c)
    idx = idx[c.steps[idx] <= until]
    ax.plot(c.steps[idx] / 1000, c.success[:, idx].mean(axis=0), color=colour, lw=2.4,
            label=f"{label}: mean of {len(c.seeds)} seed{'s' * (len(c.seeds) != 1)} (thin: each seed)")


def headline_figure(default: Curves, authors: Curves, path: Path, until: int = UNTIL) -> Path:
    """stlc's default (the confirmation's fresh seeds) beside the authors' published 15 seeds, each
    seed a thin line and the mean a thick one, to ``until`` steps: the one picture a user wants."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.8, 4.0))
    for c, colour, label in ((authors, "0.45", "the authors' code (published, Sec. V)"),
                             (default, "C0", "stlc's default")):
        draw_seeds_and_mean(ax, c, colour, label, until)
    ax.axhline(MEAN, color="0.5", lw=0.8, ls="--")
    ax.axvline(BY / 1000, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("environment steps (×1000)")
    ax.set_ylabel("success rate (100 evaluation episodes)")
    ax.set_title("two-wheeled robot, d_sc = 3, d_ca = 4 (the paper's task)", fontsize=10)
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def checks_figure(curves: list[Curves], section5: list[Curves], path: Path) -> Path | None:
    """One panel per check of checks.toml: the defaults' seeds beside the authors' preset on the
    same setting and seeds, each to where it ran (None if no check has run)."""
    ours = {c.name: c for c in curves}
    theirs = {c.name: c for c in section5}
    panels = [(setting, ours[arm], theirs.get(ref)) for arm, (setting, ref) in CHECKS.items() if arm in ours]
    if not panels:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 3.8), sharey=True, squeeze=False)
    for ax, (setting, default, authors) in zip(axes[0], panels):
        if authors is not None:
            draw_seeds_and_mean(ax, authors, "0.45", "--preset authors (Sec. V)", int(authors.steps.max()))
        draw_seeds_and_mean(ax, default, "C0", "stlc's default", int(default.steps.max(initial=0)))
        ax.axhline(FLOOR, color="0.5", lw=0.6, ls=":")
        ax.set_title(setting, fontsize=9)
        ax.set_xlabel("environment steps (×1000)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0, 0].set_ylabel("success rate (100 evaluation episodes)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def ordered(curves: list[Curves]) -> list[Curves]:
    """The baseline first, then the candidates by name."""
    return sorted(curves, key=lambda c: (c.name != BASELINE, c.name))


def on_main_task(curves: list[Curves]) -> list[Curves]:
    """The candidates of the paper's task: checks.toml's arms run other settings, so the target,
    the cost per step and the screen's figures do not apply to them."""
    return [c for c in curves if c.name not in CHECKS]


def report(curves: list[Curves], section5: list[Curves]) -> str:
    checks = checks_table(curves, section5)
    if checks:
        checks = ("\n\nOff the paper's main task ([`checks.toml`](checks.toml)), the defaults beside the "
                  "authors' preset of Section V on the same seeds and setting (its trials ran to 600k):\n\n"
                  + checks + "\n\n![the checks, seed by seed](figures/checks.png)\n")
    return ("Success rate at each evaluation: mean over seeds [worst seed]; env-steps/s and wall time "
            "are the median trial's (the machine is shared and noisy); \"cost per step\" is the "
            "baseline's env-steps/s over the candidate's (trials side by side on the same machine; "
            "none where they ran on different CPUs, as run.json's `cpu` records); "
            "\"falls\" counts the evaluations below 0.8 after a seed's first ≥ 0.8, and the seeds "
            "that had any.\n\n"
            f"{ablation_table(on_main_task(curves))}\n\n![success of each candidate](figures/screen_success.png)\n\n"
            "Each seed of each candidate (grey: the baseline's mean; dotted: 0.8; dashed: 150k):\n\n"
            "![each seed of each candidate](figures/screen_seeds.png)\n" + checks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--figure", type=Path, default=HERE / "figures" / "screen_success.png")
    parser.add_argument("--readme", action="store_true", help="write the table into README.md")
    args = parser.parse_args()
    curves = ordered(read_sweep(args.folder))
    section5 = read_sweep(SECTION5_RESULTS) if SECTION5_RESULTS.is_dir() else []
    text = report(curves, section5)
    screened = on_main_task(curves)
    print(figure(screened, args.figure))
    print(seeds_figure(screened, args.figure.with_name("screen_seeds.png")))
    checks = checks_figure(curves, section5, args.figure.with_name("checks.png"))
    if checks is not None:
        print(checks)
    default = next((c for c in read_sweep(HEADLINE.parent) if c.name == HEADLINE.name), None) \
        if HEADLINE.is_dir() else None
    if default is not None and len(default.success) >= CONFIRM_SEEDS and AUTHORS_RESULTS.is_dir():
        authors = read_reference("authors' code", AUTHORS_RESULTS)
        print(headline_figure(default, authors, args.figure.with_name("default_vs_paper.png")))
    print(text)
    if args.readme:
        write_results_block(HERE / "README.md", text)


if __name__ == "__main__":
    main()
