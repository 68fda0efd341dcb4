"""What a person watching a run sees: a tqdm bar on a terminal, log lines elsewhere.

The bar is refreshed only at the trainer's host-sync points (every ~1000 steps), so
reporting never forces an extra device synchronisation.
"""
from __future__ import annotations

import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from stlc.errors import UsageError

TENSORBOARD_KEYS = ("return_mean", "success_rate", "robustness_mean", "alpha",
                    "critic_loss", "actor_loss", "steps_per_s")


def _fmt(value: float | None, spec: str = ".3g") -> str:
    return "-" if value is None or value != value else format(value, spec)


class Reporter:
    """Progress of one run; ``mode`` is "bar", "log" or "none" ("auto" picks by TTY)."""

    def __init__(self, mode: str | bool | None, total: int, initial: int, n_seeds: int,
                 tensorboard_dir: Path | None = None) -> None:
        if mode in (None, "auto"):
            mode = "bar" if sys.stderr.isatty() else "log"
        elif mode is True:
            mode = "bar"
        elif mode is False:
            mode = "none"
        self.mode = str(mode)
        self.n_seeds = n_seeds
        self.bar: Any = None
        if self.mode == "bar":
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, initial=initial, unit="step", dynamic_ncols=True,
                            file=sys.stderr)
        self._last_step = initial
        self._last_time = time.perf_counter()
        self.scalars = open_tensorboard(tensorboard_dir) if tensorboard_dir else None

    def message(self, text: str) -> None:
        """A line that does not break the bar, printed in every mode: "none" silences the
        progress (bar, evaluation lines), never what Ctrl-C did and how to resume."""
        if self.bar is not None:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def tick(self, step: int, stats: Mapping[str, float | None]) -> None:
        """Called at sync points with the latest alpha, recent return and success rate."""
        now = time.perf_counter()
        rate = (step - self._last_step) / max(now - self._last_time, 1e-9)
        self._last_step, self._last_time = step, now
        if self.bar is None:
            return
        self.bar.update(step - self.bar.n)
        self.bar.set_postfix_str(
            f"{rate * self.n_seeds:.0f} env-steps/s, return {_fmt(stats.get('recent_return'))}, "
            f"success {_fmt(stats.get('success_rate'), '.2f')}, α {_fmt(stats.get('alpha'))}",
            refresh=False)

    def evaluation(self, step: int, rows: Sequence[Mapping[str, Any]]) -> None:
        """One line per evaluation (mean over seeds when there are several)."""
        if self.scalars is not None:
            log_scalars(self.scalars, step, rows)
        if self.mode == "none" or not rows:
            return
        mean = {k: sum(float(r[k]) for r in rows) / len(rows)
                for k in ("return_mean", "success_rate", "alpha", "steps_per_s")}
        self.message(f"step {step}: return {mean['return_mean']:.2f}, success "
                     f"{mean['success_rate']:.2f}, α {_fmt(mean['alpha'])}, "
                     f"{mean['steps_per_s'] * self.n_seeds:.0f} env-steps/s"
                     + (f" ({len(rows)} seeds)" if len(rows) > 1 else ""))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.scalars is not None:
            self.scalars.close()


def open_tensorboard(directory: Path) -> Any:
    """A SummaryWriter, or a clear error naming the extra to install."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ModuleNotFoundError:
        raise UsageError("tensorboard logging needs the tensorboard package: "
                         "pip install 'stlc[tensorboard]'") from None
    return SummaryWriter(log_dir=str(directory))


def log_scalars(writer: Any, step: int, rows: Sequence[Mapping[str, Any]]) -> None:
    """One scalar per progress.csv column and seed (``success_rate/seed_0``), and their mean."""
    for key in TENSORBOARD_KEYS:
        values = [float(r[key]) for r in rows if r.get(key) not in (None, "")]
        for row, value in zip(rows, values):
            writer.add_scalar(f"{key}/seed_{row['seed']}", value, step)
        if values:
            writer.add_scalar(f"{key}/mean", sum(values) / len(values), step)
    writer.flush()
