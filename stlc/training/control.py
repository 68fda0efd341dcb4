"""How a training run is steered from outside: Ctrl-C, the stop flag, the result, divergence.

Shared by the loop (``loop.py``), the session that runs it (``session.py``) and sweeps, so
that none of them has to import another to learn these names.
"""
from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stlc.errors import UsageError

CHECK_EVERY = 1000
"""Steps between host syncs (finite-flag test, progress bar); also at evals and checkpoints."""


class NonFiniteError(UsageError):
    """A loss, Q value or α became NaN/inf: the run stops, the last good checkpoint stays."""


@dataclass
class TrainResult:
    """How a run ended: ``status`` is "done" or "interrupted" (Ctrl-C, checkpoint saved)."""

    out_dir: Path
    step: int
    status: str
    checkpoint: Path | None
    stopped_by: int | None = None
    """The signal that stopped an "interrupted" run (None: a stop request, or not stopped)."""


class StopFlag:
    """Set by the first Ctrl-C or SIGTERM; a second one raises KeyboardInterrupt (quit, no save)."""

    def __init__(self) -> None:
        self.requested = False
        self.signum: int | None = None
        self.note: Callable[[str], None] = lambda text: print(text, file=sys.stderr, flush=True)

    def handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested, self.signum = True, signum
        again = "Ctrl-C" if signum == signal.SIGINT else "another SIGTERM"
        what = "interrupt" if signum == signal.SIGINT else "terminate (SIGTERM)"
        self.note(f"{what}: finishing the current episode to save a checkpoint "
                  f"({again} quits at once; the last checkpoint stays intact)")


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""Ctrl-C, and what a scheduler, ``kill`` or a container's stop sends first: both end a run with a
checkpoint at the next episode boundary instead of losing the steps since the last one."""


@contextmanager
def stop_signals_to(flag: StopFlag, signals: Sequence[int] = STOP_SIGNALS) -> Iterator[None]:
    """Route ``signals`` to ``flag`` while training (main thread only; restored afterwards)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, flag.handle) for sig in signals}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def now() -> float:
    return time.perf_counter()
