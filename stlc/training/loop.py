"""Algorithm 2 as an importable function: act, step, store, sample, update, evaluate.

    >>> from stlc.training.loop import train                       # doctest: +SKIP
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

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import torch

from stlc.config import TrainConfig
from stlc.training.control import STOP_SIGNALS, StopFlag, TrainResult, stop_signals_to
from stlc.training.denormals import denormals_flushed
from stlc.training.run_dir import prepare
from stlc.training.session import Session


def train(env_factory: Any, spec: Any, config: TrainConfig, out_dir: str | Path,
          seeds: Sequence[int] = (0,), resume: bool = False,
          progress: str | bool | None = "auto", *, overwrite: bool = False,
          run_info: dict[str, Any] | None = None, make_agent: Callable[..., Any] | None = None,
          make_buffer: Callable[..., Any] | None = None, spec_text: str | None = None,
          stop_when: Callable[[], bool] | None = None,
          stop_signals: Sequence[int] = STOP_SIGNALS) -> TrainResult:
    """Train S = len(seeds) SAC agents on the τd-MDP of ``spec``; write a run folder.

    ``env_factory`` is an :class:`~stlc.training.envs.EnvFactory` or a zero-argument
    callable returning a gymnasium env (a plant, wrapped here when ``spec`` is given;
    a finished episode env when ``spec`` is None).  ``run_info`` (spec path, env id,
    command line) goes into ``run.json``; ``make_agent``/``make_buffer`` replace
    :class:`SACAgent`/:class:`ReplayBuffer` (tests inject fakes).  ``spec_text`` is kept as the
    run's ``spec.stl``; ``stop_when`` is polled every 1,000 steps and, once true, stops the run
    at the next episode boundary with a checkpoint, as Ctrl-C does (sweeps use it).  ``stop_signals``
    do the same (Ctrl-C and SIGTERM; a sweep's trial takes SIGINT only, so that a worker its
    scheduler terminates dies and is retried from its checkpoint).  ``progress`` is
    "auto" (bar on a terminal, log lines otherwise), "bar", "log" or "none".
    """
    out = prepare(out_dir, resume=resume, overwrite=overwrite)
    if not resume:   # a resumed run keeps the ranges its config.toml saved
        from stlc.training.spec_units import resolve_for

        config = resolve_for(env_factory, spec, config)
    session = Session(env_factory, spec, config, out, list(seeds), run_info or {},
                      make_agent, make_buffer, spec_text, stop_when)
    flag = StopFlag()
    threads = torch.get_num_threads()  # the run may change it; the caller's process keeps its own
    try:
        with denormals_flushed(config.flush_denormal):   # what the caller's thread had comes back
            session.open(resume)
            with stop_signals_to(flag, stop_signals):
                return session.run(flag, progress)
    finally:
        session.close()
        torch.set_num_threads(threads)
