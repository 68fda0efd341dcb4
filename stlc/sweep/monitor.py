"""What a sweep prints while it runs: one line per trial evaluation, and the overall ETA.

It reads the trials' own ``progress.csv`` files (polling, every few seconds), so it works
the same whether the trials run in this process, in local Ray workers or on other nodes
of a cluster that share the output folder.
"""
from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

from stlc.training.run_dir import read_progress


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = int(seconds)
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}h{m:02d}m" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


class Monitor:
    """Poll the trials' progress files in a thread; print new evaluations and the ETA."""

    def __init__(self, trials: Sequence[Any], out: Path, *, every_s: float = 5.0,
                 stream: TextIO | None = None) -> None:
        self.trials, self.out, self.every_s = list(trials), out, every_s
        self.stream = stream or sys.stderr
        self.seen: dict[str, int] = {}
        self.steps: dict[str, int] = {}
        self.total = sum(t.config.steps for t in self.trials)
        self.t0 = time.monotonic()
        self.start_steps: int | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._polling = threading.Lock()

    def say(self, text: str) -> None:
        with self._lock:
            print(text, file=self.stream, flush=True)

    def note(self, text: str) -> None:
        """Print a message after the evaluations that came before it."""
        self.poll()
        self.say(text)

    def poll(self) -> None:
        """Read every trial's progress.csv once; print the rows not printed yet."""
        with self._polling:
            self._poll()

    def _poll(self) -> None:
        fresh: list[tuple[Any, dict[str, Any]]] = []
        for trial in self.trials:
            path = trial.folder(self.out) / "progress.csv"
            try:
                rows = read_progress(path) if path.exists() else []
            except OSError:
                continue
            if rows:
                self.steps[trial.name] = rows[-1]["step"]
            if self.start_steps is None:  # what earlier sessions did is not this one's speed
                self.seen[trial.name] = rows[-1]["step"] if rows else 0
            fresh += [(trial, r) for r in rows if r["step"] > self.seen.get(trial.name, 0)]
        if self.start_steps is None:
            self.start_steps = self.done_steps()
        for trial, row in fresh:
            self.seen[trial.name] = row["step"]
            self.say(self.line(trial, row))

    def done_steps(self) -> int:
        return sum(min(self.steps.get(t.name, 0), t.config.steps) for t in self.trials)

    def eta(self) -> str:
        done, elapsed = self.done_steps(), time.monotonic() - self.t0
        gained = done - (self.start_steps or 0)
        rate = gained / elapsed if elapsed > 0 else 0.0
        left = self.total - done
        pct = 100.0 * done / self.total if self.total else 100.0
        when = _duration(left / rate) if rate > 0 else "?"
        return f"{pct:5.1f}% of {self.total:,} steps, {rate:,.0f} steps/s, ETA {when}"

    def line(self, trial: Any, row: dict[str, Any]) -> str:
        def num(key: str, fmt: str) -> str:
            v = row.get(key, math.nan)
            return format(v, fmt) if v == v else "–"

        return (f"{trial.name:<24} step {row['step']:>9,}/{trial.config.steps:,}  "
                f"success {num('success_rate', '.2f')}  return {num('return_mean', '8.2f')}  "
                f"α {num('alpha', '.3g')}  {num('steps_per_s', '.0f')} steps/s  | {self.eta()}")

    def start(self) -> Monitor:
        def loop() -> None:
            while not self._stop.wait(self.every_s):
                self.poll()

        self.poll()
        self._thread = threading.Thread(target=loop, name="stlc-sweep-monitor", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
        self.poll()

    def __enter__(self) -> Monitor:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.stop()


Printer = Callable[[str], None]
