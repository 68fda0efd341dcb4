"""``stlc eval --gif``: one evaluation episode as an animation (matplotlib + the Pillow writer).

The episode is redrawn from the true plant path alone: the controller's view at wall time t is
the sample x_{t−d_sc} (Algorithm 2, line 8), and its flags are the online tracker's f̂ of that
sample's window; the plant's input at t is the decision taken d_sc + d_ca steps earlier.  Robot
specs show the path over the regions the spec names; other specs a time plot of the signals.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.training.plots import Region, pyplot

#: at most this many frames (long episodes are subsampled)
MAX_FRAMES = 120


@dataclass(frozen=True)
class Episode:
    """What the animation shows, per wall-time step t = 0..T."""

    true: np.ndarray          # (T+1, n) plant states x_t
    flags: np.ndarray         # (T+1, M) f̂ of the window ending at x_t
    d_sc: int
    d_ca: int
    success: bool
    signals: tuple[str, ...]
    subformulas: tuple[str, ...]

    def seen(self, t: int) -> int:
        """Index of the newest sample the controller has at wall time t (−1: none yet)."""
        return t - self.d_sc


def episode_of(trajectory: np.ndarray, spec: Any, d_sc: int, d_ca: int, success: bool) -> Episode:
    """Flags of every window along a plant path (the tracker the τd-MDP uses)."""
    traj = np.asarray(trajectory, dtype=np.float64)
    tracker = spec.flag_tracker(1)
    flags = [tracker.reset(traj[:1])[0].copy()]
    flags += [tracker.update(traj[k:k + 1])[0].copy() for k in range(1, len(traj))]
    return Episode(traj, np.array(flags), int(d_sc), int(d_ca), bool(success),
                   tuple(spec.signals), tuple(spec.subformulas or ()))


def _frames(T: int) -> list[int]:
    step = max(1, math.ceil((T + 1) / MAX_FRAMES))
    frames = list(range(0, T + 1, step))
    return frames if frames[-1] == T else [*frames, T]


def _draw_regions(ax: Any, regions: Sequence[Region], limits: tuple[float, ...]) -> None:
    from matplotlib.patches import Rectangle

    x0, x1, y0, y1 = limits
    for i, r in enumerate(regions):
        lo_x, hi_x = max(r.x[0], x0 - 1e3), min(r.x[1], x1 + 1e3)
        lo_y, hi_y = max(r.y[0], y0 - 1e3), min(r.y[1], y1 + 1e3)
        ax.add_patch(Rectangle((lo_x, lo_y), hi_x - lo_x, hi_y - lo_y, alpha=0.25,
                               color="tab:red" if r.avoid else ("tab:green", "tab:olive", "tab:cyan")[i % 3],
                               label=("avoid" if r.avoid else "region") + f" {i + 1}"))


def _path_panel(ax: Any, ep: Episode, regions: Sequence[Region],
                arena: tuple[float, float, float, float] | None) -> Any:
    """Path over the regions; returns update(t)."""
    xy = ep.true[:, :2]
    if arena is not None:
        limits = (min(arena[0], xy[:, 0].min()), max(arena[1], xy[:, 0].max()),
                  min(arena[2], xy[:, 1].min()), max(arena[3], xy[:, 1].max()))
    else:
        pad = 0.05 * max(float(np.ptp(xy)), 1.0)
        limits = (xy[:, 0].min() - pad, xy[:, 0].max() + pad, xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    _draw_regions(ax, regions, limits)
    ax.plot(xy[:, 0], xy[:, 1], color="0.85", lw=0.8)
    (done,) = ax.plot([], [], color="tab:blue", lw=1.2)
    (now,) = ax.plot([], [], "o", color="tab:blue", ms=7, label="true state $x_t$")
    (seen,) = ax.plot([], [], "o", mfc="none", mec="tab:orange", mew=2, ms=10,
                      label=f"controller's sample $x_{{t-{ep.d_sc}}}$")
    heading = len(ep.signals) >= 3
    arrow = ax.quiver([xy[0, 0]], [xy[0, 1]], [1.0], [0.0], color="tab:blue", scale=18,
                      width=0.006) if heading else None
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal")
    ax.set_xlabel(ep.signals[0])
    ax.set_ylabel(ep.signals[1])
    ax.legend(loc="upper left", fontsize="x-small")

    def update(t: int) -> None:
        done.set_data(xy[:t + 1, 0], xy[:t + 1, 1])
        now.set_data([xy[t, 0]], [xy[t, 1]])
        k = ep.seen(t)
        seen.set_data(([xy[k, 0]], [xy[k, 1]]) if k >= 0 else ([], []))
        if arrow is not None:
            arrow.set_offsets([xy[t]])
            arrow.set_UVC([math.cos(ep.true[t, 2])], [math.sin(ep.true[t, 2])])

    return update


def _signals_panel(ax: Any, ep: Episode) -> Any:
    """Signals against time, true (solid) and as the controller has them (dashed)."""
    T = len(ep.true) - 1
    lines = []
    for j, name in enumerate(ep.signals):
        (true,) = ax.plot([], [], color=f"C{j}", lw=1.2, label=f"{name} (true)")
        (seen,) = ax.plot([], [], color=f"C{j}", lw=1.2, ls="--", label=f"{name} seen (−{ep.d_sc})")
        lines.append((true, seen))
    ax.set_xlim(0, max(T, 1))
    lo, hi = float(ep.true.min()), float(ep.true.max())
    ax.set_ylim(lo - 0.05 * (hi - lo or 1.0), hi + 0.05 * (hi - lo or 1.0))
    ax.set_xlabel("time step t")
    ax.legend(loc="upper left", fontsize="x-small", ncol=2)
    steps = np.arange(T + 1)

    def update(t: int) -> None:
        for j, (true, seen) in enumerate(lines):
            true.set_data(steps[:t + 1], ep.true[:t + 1, j])
            k = ep.seen(t)
            seen.set_data(steps[ep.d_sc:t + 1], ep.true[:max(k + 1, 0), j])

    return update


def _flags_panel(ax: Any, ep: Episode) -> Any:
    """The controller's flags f̂ⁱ (of its newest sample's window) against wall time."""
    T = len(ep.true) - 1
    steps = np.arange(T + 1)
    lines = []
    for i, text in enumerate(ep.subformulas or [f"φ{i + 1}" for i in range(ep.flags.shape[1])]):
        label = text if len(text) <= 40 else text[:37] + "..."
        (line,) = ax.plot([], [], color=f"C{i + 2}", lw=2.0 if i == 0 else 1.4, ls=("-", "--", ":", "-.")[i % 4],
                          label=f"$\\hat f^{i + 1}$: {label}")
        lines.append(line)
    cursor = ax.axvline(0, color="0.5", lw=0.8)
    ax.set_xlim(0, max(T, 1))
    ax.set_ylim(-0.55, 0.6)
    ax.set_xlabel("time step t (flags of the sample the controller has)")
    ax.set_ylabel("flag")
    ax.legend(loc="upper left", fontsize="x-small")

    def update(t: int) -> None:
        k = ep.seen(t)
        for i, line in enumerate(lines):
            line.set_data(steps[ep.d_sc:t + 1], ep.flags[:max(k + 1, 0), i])
        cursor.set_xdata([t, t])

    return update


def animate_episode(ep: Episode, out: Path, *, regions: Sequence[Region] = (),
                    path_view: bool = True, arena: tuple[float, float, float, float] | None = None,
                    title: str = "", fps: int = 12) -> Path:
    """Write ``out`` (GIF): the path (or signals), the flags and the delayed sample, frame by frame."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.6), constrained_layout=True,
                                      gridspec_kw={"width_ratios": [1, 1.2]})
    show = _path_panel(left, ep, regions, arena) if path_view else _signals_panel(left, ep)
    flags = _flags_panel(right, ep)
    D = ep.d_sc + ep.d_ca
    outcome = "satisfied" if ep.success else "violated"
    head = fig.suptitle("")

    def frame(t: int) -> list[Any]:
        show(t)
        flags(t)
        k = t - ep.d_sc
        seen = f"decision k = {k} on $x_{{{k}}}$" if k >= 0 else "no sample yet"
        applied = f"$u_t = a_{{{t - D}}}$" if t >= D else "$u_t$ = idle"
        head.set_text(f"{title}  t = {t}: {seen}, {applied}  (spec {outcome})")
        return []

    anim = FuncAnimation(fig, frame, frames=_frames(len(ep.true) - 1), blit=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out
