"""Algorithm 2 as an importable function: act, step, store, sample, update, evaluate.

    >>> from stlc.train.loop import train                       # doctest: +SKIP
    >>> result = train(EnvFactory(), stlc.load("specs/two_wheeled_robot.stl"),
    ...                TrainConfig(steps=20_000), "runs/robot", seeds=range(4))

S seeds train together: one :class:`SACAgent` holding S independent networks, S envs
stepped in lock-step, each seed with its own buffer ring, env reset seeds and
random-action stream, so that seed k's run does not depend on which other seeds
share the process.  A time-out (``truncated``) is bootstrapped: only ``terminated``
reaches the buffer.

Checkpoints are taken at episode boundaries (every T steps for the τd-MDP, where all
S episodes end together): envs are reseeded at every reset from (seed, episode), so
the env state at a boundary needs no saving and a resumed run replays exactly the
run it continues.  A checkpoint that had to be taken mid-episode (the very last one
of a run whose length is not a multiple of T) resumes with fresh episodes.
"""
from __future__ import annotations

import signal
import sys
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from stlc.errors import UsageError
from stlc.train.config import TrainConfig
from stlc.train.run_dir import ProgressLog, prepare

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


class StopFlag:
    """Set by the first Ctrl-C; the second one raises KeyboardInterrupt (quit, no save)."""

    def __init__(self) -> None:
        self.requested = False
        self.note: Callable[[str], None] = lambda text: print(text, file=sys.stderr, flush=True)

    def handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        self.note("interrupt: finishing the current episode to save a checkpoint "
                  "(Ctrl-C again quits at once; the last checkpoint stays intact)")


@contextmanager
def sigint_to(flag: StopFlag) -> Iterator[None]:
    """Route SIGINT to ``flag`` while training (main thread only; restored afterwards)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, flag.handle)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def train(env_factory: Any, spec: Any, config: TrainConfig, out_dir: str | Path,
          seeds: Sequence[int] = (0,), resume: bool = False,
          progress: str | bool | None = "auto", *, overwrite: bool = False,
          run_info: dict[str, Any] | None = None, make_agent: Callable[..., Any] | None = None,
          make_buffer: Callable[..., Any] | None = None) -> TrainResult:
    """Train S = len(seeds) SAC agents on the τd-MDP of ``spec``; write a run folder.

    ``env_factory`` is an :class:`~stlc.train.envs.EnvFactory` or a zero-argument
    callable returning a gymnasium env (a plant, wrapped here when ``spec`` is given;
    a finished episode env when ``spec`` is None).  ``run_info`` (spec path, env id,
    command line) goes into ``run.json``; ``make_agent``/``make_buffer`` replace
    :class:`SACAgent`/:class:`ReplayBuffer` (tests inject fakes).  ``progress`` is
    "auto" (bar on a terminal, log lines otherwise), "bar", "log" or "none".
    """
    from stlc.train.session import Session

    out = prepare(out_dir, resume=resume, overwrite=overwrite)
    session = Session(env_factory, spec, config, out, list(seeds), run_info or {},
                      make_agent, make_buffer)
    flag = StopFlag()
    try:
        session.open(resume)
        with sigint_to(flag):
            return session.run(flag, progress)
    finally:
        session.close()


def progress_log(out: Path) -> ProgressLog:
    return ProgressLog(out / "progress.csv")


def now() -> float:
    return time.perf_counter()
