"""A sweep folder → per-variant tables (markdown and CSV) and learning-curve figures.

Reads only the trials' small files (``run.json``, ``progress.csv``), so a report can be made
from committed results on any machine.  Reference results (e.g. the paper authors' per-seed
CSVs: ``success<k>.csv`` / ``returns<k>.csv``, row i = the i-th evaluation) are set beside the
variant they name, in the table and, dashed, in the figures.
"""
from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stlc.errors import UsageError
from stlc.training.run_dir import read_progress

EVERY = 100_000
"""Table columns: mean success at each multiple of this many steps."""
REFERENCE_EVAL_EVERY = 10_000
"""Steps between the rows of a reference CSV (the paper's evaluation interval)."""


@dataclass
class Curves:
    """One variant's evaluations: ``success``/``returns`` of shape (seeds, steps), NaN where a
    seed has no evaluation at that step (it has not got there yet)."""

    name: str
    seeds: list[int]
    steps: np.ndarray
    success: np.ndarray
    returns: np.ndarray
    rate: np.ndarray = field(default_factory=lambda: np.zeros(0))      # env-steps/s per seed
    wall: np.ndarray = field(default_factory=lambda: np.zeros(0))      # wall seconds per seed
    target: int | None = None          # the steps each trial is to reach (None: unknown)
    reference: bool = False
    cpus: list[str] = field(default_factory=list)  # per seed: run.json's CPU ("" where unrecorded)

    def finished(self) -> list[bool]:
        """Per seed: whether it has reached the steps its trial is to reach (unknown target: yes)."""
        if self.target is None:
            return [True] * len(self.seeds)
        return [bool(self.steps[np.flatnonzero(~np.isnan(row))].max(initial=0) >= self.target)
                for row in self.success]

    def done(self) -> int:
        return sum(self.finished())


def _grid(per_seed: dict[int, dict[int, tuple[float, float]]]) -> tuple[list[int], np.ndarray,
                                                                       np.ndarray, np.ndarray]:
    seeds = sorted(per_seed)
    steps = np.array(sorted({s for rows in per_seed.values() for s in rows}), dtype=np.int64)
    index = {int(s): i for i, s in enumerate(steps)}
    succ = np.full((len(seeds), len(steps)), np.nan)
    ret = np.full_like(succ, np.nan)
    for i, seed in enumerate(seeds):
        for step, (s, r) in per_seed[seed].items():
            succ[i, index[step]], ret[i, index[step]] = s, r
    return seeds, steps, succ, ret


def read_sweep(folder: Path) -> list[Curves]:
    """Every trial under ``folder`` grouped by variant (its path relative to the folder); a
    run.json that is not JSON (a copy cut short) is a UsageError that names it."""
    from stlc.training.run_dir import read_run_json

    groups: dict[str, dict[int, Path]] = {}
    infos: dict[Path, dict[str, Any]] = {}
    for run_json in sorted(folder.rglob("run.json")):
        trial = run_json.parent
        if "checkpoints" in trial.relative_to(folder).parts:
            continue
        infos[trial] = info = read_run_json(trial)
        match = re.fullmatch(r"seed(\d+)", trial.name)
        variant = trial.parent.relative_to(folder).as_posix() if match else trial.relative_to(folder).as_posix()
        # a sweep trial holds one seed (its folder's); a plain run folder may hold several
        try:
            seeds = [int(match.group(1))] if match else [int(s) for s in info["seeds"]]
        except (KeyError, TypeError, ValueError):
            raise UsageError(f"{run_json}: no list of seeds in it (\"seeds\"); is it an stlc run?") from None
        for seed in seeds:
            groups.setdefault(variant, {})[seed] = trial
    if not groups:
        raise UsageError(f"{folder}: no trials found (no */seed<k>/run.json)")
    out = []
    for variant, trials in groups.items():
        per_seed: dict[int, dict[int, tuple[float, float]]] = {}
        rate, wall, target, cpus = [], [], None, []
        for seed, trial in sorted(trials.items()):
            cpus.append(str(infos[trial].get("cpu", "")))
            path = trial / "progress.csv"
            rows = [r for r in (read_progress(path) if path.exists() else [])
                    if len(set(trials.values())) == len(trials) or r["seed"] == seed]
            per_seed[seed] = {r["step"]: (r["success_rate"], r["return_mean"]) for r in rows}
            rates = [r["steps_per_s"] for r in rows if r["steps_per_s"] == r["steps_per_s"]]
            rate.append(float(np.median(rates)) if rates else math.nan)
            wall.append(rows[-1]["wall_time_s"] if rows else math.nan)
            target = _target_steps(trial) or target
        seeds, steps, succ, ret = _grid(per_seed)
        out.append(Curves(variant, seeds, steps, succ, ret, np.array(rate), np.array(wall), target, cpus=cpus))
    return out


def _target_steps(trial: Path) -> int | None:
    from stlc.training.run_dir import read_config

    try:
        return read_config(trial).steps
    except UsageError:
        return None


def read_reference(name: str, folder: Path, every: int = REFERENCE_EVAL_EVERY) -> Curves:
    """Per-seed CSVs ``success<k>.csv`` and ``returns<k>.csv`` (pandas layout: index, value)."""
    def column(path: Path) -> list[float]:
        with open(path, encoding="utf-8", newline="") as fh:
            rows = list(csv.reader(fh))
        return [float(r[-1]) for r in rows[1:] if r]

    files = sorted(folder.glob("success*.csv"), key=lambda p: int(re.sub(r"\D", "", p.stem) or 0))
    if not files:
        raise UsageError(f"--reference {name}: no success<k>.csv files in {folder}")
    per_seed = {}
    for path in files:
        seed = int(re.sub(r"\D", "", path.stem) or 0)
        succ = column(path)
        ret_path = folder / path.name.replace("success", "returns")
        ret = column(ret_path) if ret_path.exists() else [math.nan] * len(succ)
        per_seed[seed] = {i * every: (s, r) for i, (s, r) in enumerate(zip(succ, ret))}
    seeds, steps, s, r = _grid(per_seed)
    return Curves(name, seeds, steps, s, r, reference=True)


def bootstrap_ci(values: np.ndarray, *, level: float = 0.95, samples: int = 10_000,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` (NaNs dropped)."""
    v = np.asarray(values, dtype=np.float64)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return math.nan, math.nan
    gen = np.random.default_rng(seed)
    means = gen.choice(v, size=(samples, v.size), replace=True).mean(axis=1)
    lo, hi = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def checkpoints(curves: Sequence[Curves], every: int = EVERY) -> list[int]:
    """The table's step columns: multiples of ``every`` up to the longest run (or, for runs
    shorter than that, up to six of their evaluation steps)."""
    top = max((int(c.steps.max()) for c in curves if c.steps.size and not c.reference), default=0)
    if top >= every:
        return list(range(every, top + 1, every))
    steps = sorted({int(s) for c in curves if not c.reference for s in c.steps if s > 0})
    if len(steps) <= 6:
        return steps
    pick = np.linspace(0, len(steps) - 1, 6).round().astype(int)
    return [steps[i] for i in pick]


def evaluated_at(c: Curves, step: int, metric: str = "success") -> np.ndarray:
    """The seeds' ``metric`` (success or returns) at evaluation ``step``, seeds that have not got
    there left out (empty if none has)."""
    values = c.success if metric == "success" else c.returns
    hit = np.flatnonzero(c.steps == step)
    column = values[:, hit[0]] if hit.size else np.zeros(0)
    return column[~np.isnan(column)]


@dataclass(frozen=True)
class Row:
    """One table row; numbers kept for the CSV, text for the markdown."""

    cells: dict[str, str]
    numbers: dict[str, float]


def summarise(c: Curves, columns: Sequence[int]) -> Row:
    cells: dict[str, str] = {"variant": c.name + (" (reference)" if c.reference else "")}
    nums: dict[str, float] = {}
    cells["seeds"] = f"{len(c.seeds)}" if c.reference or c.target is None else f"{c.done()}/{len(c.seeds)}"
    for step in columns:
        v = evaluated_at(c, step)
        n = v.size
        key = f"{step // 1000}k" if step >= 1000 else str(step)
        if n == 0:
            cells[key] = "–"
            continue
        mean, std = float(np.nanmean(v)), float(np.nanstd(v))
        nums[f"{key}_mean"], nums[f"{key}_std"], nums[f"{key}_n"] = mean, std, n
        cells[key] = f"{mean:.2f} ± {std:.2f}" + ("" if n == len(c.seeds) else f" (n={n})")
    means = np.nanmean(np.where(np.isnan(c.success).all(axis=0, keepdims=True), 0, c.success), axis=0) \
        if c.success.size else np.zeros(0)
    if means.size:
        # best and final over the steps every seed *with an evaluation* has reached (a seed that
        # has not evaluated yet is counted in "seeds", not as a hole in every column)
        started = ~np.isnan(c.success).all(axis=1)
        full = ~np.isnan(c.success[started]).any(axis=0)
        pool = np.where(full, means, -np.inf) if full.any() else means
        best = int(np.argmax(pool))
        nums["best_mean"], nums["best_step"] = float(means[best]), float(c.steps[best])
        cells["best mean"] = f"{means[best]:.3f} @ {_k(c.steps[best])}"
        last = int(np.flatnonzero(full)[-1]) if full.any() else len(c.steps) - 1
        final = c.success[:, last]
        nums["final_mean"], nums["final_std"] = float(np.nanmean(final)), float(np.nanstd(final))
        nums["final_step"] = float(c.steps[last])
        few = "" if started.all() else f" (n={int(started.sum())})"
        cells["best mean"] += few
        cells["final (mean ± std)"] = (f"{np.nanmean(final):.2f} ± {np.nanstd(final):.2f} "
                                       f"@ {_k(c.steps[last])}{few}")
        worst = int(np.nanargmin(final))
        nums["worst_seed"], nums["worst_success"] = float(c.seeds[worst]), float(final[worst])
        cells["worst seed (final)"] = f"{final[worst]:.2f} (seed {c.seeds[worst]})"
    if c.rate.size and not np.isnan(c.rate).all():
        nums["steps_per_s"] = float(np.nanmean(c.rate))
        cells["env-steps/s (per trial)"] = f"{np.nanmean(c.rate):.0f}"
    if c.wall.size and not np.isnan(c.wall).all():
        nums["wall_s_mean"] = float(np.nanmean(c.wall))
        cells["wall time (per trial)"] = _hours(float(np.nanmean(c.wall)))
    return Row(cells, nums)


def _k(step: float) -> str:
    return f"{int(step) // 1000}k" if step >= 1000 else str(int(step))


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.1f} h" if seconds >= 3600 else f"{seconds / 60:.1f} min"


def ordered(curves: list[Curves], references: list[Curves]) -> list[Curves]:
    """Variants in order, each followed by the references that name it; the rest last."""
    out: list[Curves] = []
    refs = list(references)
    for c in curves:
        out.append(c)
        out += [r for r in refs if r.name == c.name]
        refs = [r for r in refs if r.name != c.name]
    return out + refs


def table(rows: Sequence[Row]) -> str:
    head: list[str] = []
    for row in rows:
        head += [k for k in row.cells if k not in head]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r.cells.get(k, "–") for k in head) + " |" for r in rows]
    return "\n".join(lines)


def table_csv(rows: Sequence[Row]) -> str:
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row.numbers if k not in keys]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["variant", *keys])
    for r in rows:
        writer.writerow([r.cells["variant"], *(f"{r.numbers[k]:.6g}" if k in r.numbers else ""
                                              for k in keys)])
    return buf.getvalue()


def figure(curves: Sequence[Curves], path: Path) -> None:
    """Learning curve and success rate, mean ± std over seeds; references dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    colours: dict[str, str] = {}
    for c in curves:
        base = c.name
        colour = colours.setdefault(base, f"C{len(colours) % 10}")
        for ax, values, label in ((axes[0], c.returns, "mean discounted return"),
                                  (axes[1], c.success, "success rate")):
            if not values.size or np.isnan(values).all():
                continue
            with np.errstate(all="ignore"):
                mean, std = np.nanmean(values, axis=0), np.nanstd(values, axis=0)
            x = c.steps / 1000
            style = "--" if c.reference else "-"
            name = c.name + (" (reference)" if c.reference else "") + f", {len(c.seeds)} seeds"
            ax.plot(x, mean, style, color=colour, label=name, lw=1.6)
            lo, hi = mean - std, mean + std
            if values is c.success:  # a rate: the band stays inside [0, 1]
                lo, hi = np.clip(lo, 0, 1), np.clip(hi, 0, 1)
            ax.fill_between(x, lo, hi, color=colour, alpha=0.12 if c.reference else 0.2)
            ax.set_xlabel("environment steps (×1000)")
            ax.set_ylabel(label)
    axes[1].set_ylim(-0.02, 1.02)
    axes[0].set_title("learning curve (mean ± std over seeds)")
    axes[1].set_title("success rate (mean ± std over seeds)")
    axes[1].legend(fontsize=8, loc="best")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_results_block(readme: Path, text: str, name: str = "results") -> None:
    """Replace what lies between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->`` in a README by
    ``text`` (an example's analysis keeps its tables there, regenerated from committed results)."""
    body = readme.read_text(encoding="utf-8")
    pattern = re.compile(rf"(<!-- {re.escape(name)}:start -->\n).*?(<!-- {re.escape(name)}:end -->)", re.S)
    if not pattern.search(body):
        raise UsageError(f"{readme}: no <!-- {name}:start --> … <!-- {name}:end --> markers to write between")
    readme.write_text(pattern.sub(lambda m: m.group(1) + text + m.group(2), body), encoding="utf-8")


def write_report(folder: Path, references: Sequence[tuple[str, Path]] = (),
                 every: int = EVERY) -> str:
    """Write ``report.md``, ``report.csv`` and ``report.png`` into ``folder``; return the table."""
    if not folder.is_dir():
        raise UsageError(f"--report {folder}: not a folder")
    curves = read_sweep(folder)
    refs = [read_reference(name, path) for name, path in references]
    rows_in = ordered(curves, refs)
    columns = checkpoints(curves, every)
    rows = [summarise(c, columns) for c in rows_in]
    md = table(rows)
    try:
        (folder / "report.md").write_text(f"# Sweep report: {folder.name}\n\nSuccess rate, mean ± std "
                                          f"over seeds.\n\n{md}\n\n![curves](report.png)\n",
                                          encoding="utf-8")
        (folder / "report.csv").write_text(table_csv(rows), encoding="utf-8")
        figure(rows_in, folder / "report.png")
    except OSError as exc:
        raise UsageError(f"cannot write the report into {folder}: {exc.strerror or exc}") from None
    return md
