"""Figures of a run: the paper's learning curves (Figs. 3–6), robustness histograms, paths.

Everything draws with matplotlib's Agg backend into PNG files, so it works on a
headless machine.  Regions on the trajectory plot come from the spec itself: every
conjunction of predicates ``c <= signal`` / ``signal <= c`` on the first two signals
is a box (the paper's robot spec gives its two target regions); boxes under a
negation are drawn as regions to avoid.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.syntax import ast


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


@dataclass
class Curve:
    """Mean ± std over runs of the two indices at each evaluation step."""

    label: str
    steps: np.ndarray
    returns: list[np.ndarray]     # one array per run/seed, aligned to ``steps`` (NaN: missing)
    success: list[np.ndarray]

    @staticmethod
    def from_series(label: str, series: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> Curve:
        """Align (steps, returns, success) series of different lengths on the union of steps."""
        steps = np.unique(np.concatenate([s for s, _, _ in series])) if series else np.zeros(0)
        rets, succ = [], []
        for s, r, c in series:
            idx = np.searchsorted(steps, s)
            rets.append(np.full(len(steps), np.nan))
            succ.append(np.full(len(steps), np.nan))
            rets[-1][idx], succ[-1][idx] = r, c
        return Curve(label, steps, rets, succ)


def runs_curve(label: str, run_dirs: Sequence[Path]) -> Curve:
    """One curve from the progress.csv of several run folders, each seed one series."""
    from stlc.training.run_dir import read_progress

    series = []
    for run in run_dirs:
        rows = read_progress(Path(run) / "progress.csv")
        for seed in sorted({r["seed"] for r in rows}):
            mine = [r for r in rows if r["seed"] == seed]
            series.append((np.array([r["step"] for r in mine]),
                           np.array([r["return_mean"] for r in mine]),
                           np.array([r["success_rate"] for r in mine])))
    return Curve.from_series(label, series)


def csv_curve(label: str, folder: Path, every: int = 10_000) -> Curve:
    """The authors' per-seed files (``returns<k>.csv``, ``success<k>.csv``; row i = evaluation i).

    Row i is taken to be the evaluation after (i + 1)·``every`` steps.
    """
    def column(path: Path) -> np.ndarray:
        data = np.genfromtxt(path, delimiter=",", skip_header=1)
        return np.atleast_2d(data)[:, -1]

    series = []
    for succ in sorted(Path(folder).glob("success*.csv")):
        rets = succ.with_name("returns" + succ.name[len("success"):])
        if rets.exists():
            s, r = column(succ), column(rets)
            n = min(len(s), len(r))
            series.append((every * np.arange(1, n + 1), r[:n], s[:n]))
    if not series:
        from stlc.errors import UsageError

        raise UsageError(f"{folder}: no success<k>.csv / returns<k>.csv pairs to overlay")
    return Curve.from_series(label, series)


def _band(values: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    stack = np.vstack(values)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(stack, 0), np.nanstd(stack, 0)


def plot_curves(curves: Sequence[Curve], out: Path, title: str | None = None) -> Path:
    """Learning curve (mean discounted return) and success rate vs steps, mean ± std."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for curve in curves:
        n = len(curve.returns)
        for ax, values, clip in zip(axes, (curve.returns, curve.success), (None, (0.0, 1.0))):
            mean, std = _band(values)
            lo, hi = mean - std, mean + std
            if clip is not None:  # a rate's band stays within [0, 1]
                lo, hi = np.clip(lo, *clip), np.clip(hi, *clip)
            line, = ax.plot(curve.steps, mean, label=f"{curve.label} (n={n})",
                            marker="." if len(curve.steps) < 20 else None)
            ax.fill_between(curve.steps, lo, hi, alpha=0.2, color=line.get_color())
    axes[0].set_ylabel("mean discounted return")
    axes[1].set_ylabel("success rate")
    axes[1].set_ylim(-0.02, 1.02)
    for ax in axes:
        ax.set_xlabel("steps")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    if title:
        fig.suptitle(title)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def plot_robustness(rho: np.ndarray, out: Path, title: str) -> Path:
    """Histogram of the trajectories' robustness, with ρ = 0 (satisfaction) marked."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    finite = rho[np.isfinite(rho)]
    ax.hist(finite, bins=min(40, max(5, len(finite) // 3)), color="tab:blue", alpha=0.8)
    ax.axvline(0.0, color="k", lw=1, ls="--", label="ρ = 0")
    ax.set_xlabel("robustness ρ(x, Φ)")
    ax.set_ylabel("episodes")
    ax.set_title(title)
    ax.legend()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


# ---------------------------------------------------------------------------- regions
@dataclass(frozen=True)
class Region:
    """A box over signals 0 and 1 (±inf where unbounded); ``avoid`` if under a negation."""

    x: tuple[float, float]
    y: tuple[float, float]
    avoid: bool = False


def _comparison_bound(node: ast.Comparison) -> tuple[int, str, float] | None:
    """``signal op c`` or ``c op signal`` → (signal index, "lo"|"hi", c)."""
    left, right, op = node.left, node.right, node.op
    if isinstance(left, ast.SignalRef) and isinstance(right, ast.Number):
        return left.index, "hi" if op in ("<=", "<") else "lo", float(right.value)
    if isinstance(left, ast.Number) and isinstance(right, ast.SignalRef):
        return right.index, "lo" if op in ("<=", "<") else "hi", float(left.value)
    return None


def _box(node: Any) -> dict[int, list[float]] | None:
    """Bounds per signal of an And-tree of single-signal comparisons; None otherwise."""
    if isinstance(node, ast.Comparison):
        bound = _comparison_bound(node)
        if bound is None:
            return None
        index, side, value = bound
        return {index: [value, math.inf] if side == "lo" else [-math.inf, value]}
    if isinstance(node, ast.And):
        a, b = _box(node.left), _box(node.right)
        if a is None or b is None:
            return None
        for k, (lo, hi) in b.items():
            old = a.setdefault(k, [-math.inf, math.inf])
            a[k] = [max(old[0], lo), min(old[1], hi)]
        return a
    return None


def regions_of(formula: Any) -> list[Region]:
    """The boxes a (checked, resolved) formula names on its first two signals."""
    found: list[Region] = []

    def visit(node: Any, negated: bool) -> None:
        box = _box(node)
        if box is not None and (0 in box or 1 in box):
            inf = [-math.inf, math.inf]
            region = Region(tuple(box.get(0, inf)), tuple(box.get(1, inf)), negated)  # type: ignore[arg-type]
            if region not in found:
                found.append(region)
            return
        for f in dataclasses.fields(node) if dataclasses.is_dataclass(node) else ():
            child = getattr(node, f.name)
            if dataclasses.is_dataclass(child) and not isinstance(child, ast.Interval):
                flip = isinstance(node, ast.Not) or (isinstance(node, ast.Implies) and f.name == "left")
                visit(child, negated ^ flip)

    visit(formula, False)
    return found


def _limits(paths: Sequence[np.ndarray], regions: Sequence[Region],
            arena: tuple[float, float, float, float] | None) -> tuple[float, ...]:
    """Axis limits: the arena (if any) grown to every path, else paths and finite region sides."""
    xs = [p[:, 0] for p in paths] + [np.array([v for v in r.x if math.isfinite(v)]) for r in regions]
    ys = [p[:, 1] for p in paths] + [np.array([v for v in r.y if math.isfinite(v)]) for r in regions]
    x, y = np.concatenate([*xs, np.zeros(0)]), np.concatenate([*ys, np.zeros(0)])
    if arena is not None:
        x, y = np.concatenate([x, arena[:2]]), np.concatenate([y, arena[2:]])
    if not len(x):
        return 0.0, 1.0, 0.0, 1.0
    pad_x = 0.0 if arena is not None else 0.05 * (float(np.ptp(x)) or 1.0)
    pad_y = 0.0 if arena is not None else 0.05 * (float(np.ptp(y)) or 1.0)
    return x.min() - pad_x, x.max() + pad_x, y.min() - pad_y, y.max() + pad_y


def plot_trajectories(paths: Sequence[np.ndarray], success: Sequence[bool], regions: Sequence[Region],
                      out: Path, *, signals: Sequence[str] = ("x", "y"),
                      arena: tuple[float, float, float, float] | None = None,
                      title: str = "") -> Path:
    """Plant paths in the plane of the first two signals, coloured by time, over the regions."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 5.5), constrained_layout=True)
    x0, x1, y0, y1 = _limits(paths, regions, arena)
    for i, r in enumerate(regions):
        lo_x, hi_x = max(r.x[0], x0 - 1e3), min(r.x[1], x1 + 1e3)
        lo_y, hi_y = max(r.y[0], y0 - 1e3), min(r.y[1], y1 + 1e3)
        ax.add_patch(Rectangle((lo_x, lo_y), hi_x - lo_x, hi_y - lo_y, alpha=0.25,
                               color="tab:red" if r.avoid else "tab:green",
                               label=("avoid" if r.avoid else "region") + f" {i + 1}"))
    t_max = max((len(p) for p in paths), default=1) - 1
    norm = plt.Normalize(0, max(t_max, 1))
    for path, ok in zip(paths, success):
        seg = np.stack([path[:-1, :2], path[1:, :2]], axis=1)
        # (the stub asks for a Sequence; matplotlib documents an (n, points, 2) array too)
        lc = LineCollection(seg, cmap="viridis", norm=norm, linewidths=1.0, alpha=0.8)  # type: ignore[arg-type]
        lc.set_array(np.arange(len(seg)))
        ax.add_collection(lc)
        ax.plot(*path[0, :2], "o", color="k", ms=3)
        ax.plot(*path[-1, :2], "*" if ok else "x", color="tab:green" if ok else "tab:red", ms=6)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax, label="time step")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel(signals[0])
    ax.set_ylabel(signals[1] if len(signals) > 1 else "")
    ax.set_title(title or "trajectories (o start; * satisfied, x violated)")
    if regions:
        ax.legend(loc="upper left", fontsize="small")
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
