"""Where the trials run: in this process one after another, or as Ray tasks.

Ray (``pip install 'stlc[ray]'``) is the engine for parallel sweeps: with no address it
starts a local Ray sized to the machine (one trial per core, one torch thread each);
``--address auto`` or ``ray://host:port`` joins an existing cluster, whose nodes must all
see the output folder (a shared file system) and have stlc installed.  Ray retries a trial
whose worker or node dies, and the retried trial resumes from its newest checkpoint (see
``trial.py``); stlc schedules nothing itself.

Ctrl-C (either engine) asks every running trial to stop at its next episode boundary with a
checkpoint; a second Ctrl-C quits at once (the checkpoints already written stay intact).  On Ray
the trials still queued for a CPU (behind another sweep's, on a shared cluster) are cancelled, so
that a stop does not wait for cores to come free.
The same command with ``--resume`` carries on and skips the finished trials.
"""
from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from stlc.errors import UsageError
from stlc.sweep.trial import NOT_STARTED, STOP_FILE, TrialResult, finished_step, run_trial

Say = Callable[[str], None]


def ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


class Interrupt:
    """First Ctrl-C: write the stop file (trials checkpoint and return); second: quit.

    The handler only sets a flag and writes the file: printing from a signal handler could
    wait on a lock the interrupted code holds.  :meth:`check` says it, from the loop.  A stop
    file written by someone else (another shell, a cluster job script) counts the same.
    """

    def __init__(self, out: Path, say: Say) -> None:
        self.out, self.say, self.requested, self._said = out, say, False, False

    def handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        with contextlib.suppress(OSError):
            (self.out / STOP_FILE).touch()

    def check(self) -> bool:
        """True once a stop was asked for (Ctrl-C or the stop file); says so once."""
        if not self.requested and (self.out / STOP_FILE).exists():
            self.requested = True
        if self.requested and not self._said:
            self._said = True
            self.say("stop requested: every running trial stops at its next checkpoint "
                     "(Ctrl-C again quits at once; the checkpoints written stay intact)")
        return self.requested

    def __enter__(self) -> Interrupt:
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, self.handle)
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


def _ended(result: TrialResult, say: Say) -> TrialResult:
    minutes = result.wall_s / 60
    text = {"done": f"finished at step {result.step:,} ({minutes:.1f} min)",
            "skipped": f"already finished (step {result.step:,}); skipped",
            "interrupted": result.message or f"stopped at step {result.step:,} with a checkpoint",
            "failed": f"FAILED at step {result.step:,}: {result.message}"}[result.status]
    say(f"{result.name}: {text}")
    return result


def run_serial(trials: Sequence[Any], out: Path, *, command: str, say: Say,
               max_retries: int = 3) -> list[TrialResult]:
    """One trial after another in this process (no Ray); Ctrl-C is the trainer's own."""
    results: list[TrialResult] = []
    for trial in trials:
        for attempt in range(max_retries + 1):
            try:
                result = run_trial(trial, out, command=command)
                break
            except (KeyboardInterrupt, MemoryError):
                raise
            except Exception as exc:  # a crash, not a user error: resume from the checkpoint
                if attempt == max_retries:
                    result = TrialResult(trial.name, "failed", finished_step(trial.folder(out)) or 0,
                                         f"{type(exc).__name__}: {exc} (after {max_retries} retries)")
                else:
                    say(f"{trial.name}: crashed ({type(exc).__name__}: {exc}); retrying from "
                        f"its newest checkpoint ({attempt + 1}/{max_retries})")
        results.append(_ended(result, say))
        if result.status == "interrupted":
            break
    return results


STARTED = ".started"
"""The sweep folder's record of which submitted trials a worker has begun (one empty file each)."""


def started_marker(out: Path, trial: Any) -> Path:
    """Written by the worker as it begins ``trial``: until then the trial is only queued, and a
    stop may cancel it outright (Ray tells the driver no such thing cheaply)."""
    name: str = trial.name
    return out / STARTED / name.replace("/", "__")


def mark_started(out: Path, trial: Any) -> None:
    """The worker's first act on a trial (see :func:`started_marker`)."""
    marker = started_marker(out, trial)
    marker.parent.mkdir(exist_ok=True)
    marker.touch()


def _ray_task(trial: Any, out: str, command: str) -> TrialResult:
    """The body of a Ray task: one torch thread, idle threads that sleep."""
    import os

    mark_started(Path(out), trial)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    return run_trial(trial, out, command=command, threads=trial.config.threads or 1)


def worker_env(driver_env: Mapping[str, str], folder: str | None = None) -> dict[str, str]:
    """The environment variables every trial's Ray worker gets.

    Workers of a cluster started by ``ray start`` inherit that command's environment, not the
    driver's: the driver's ``PYTHONPATH`` is passed on so that its trials run the code the driver
    runs (a frozen snapshot of the repository, say) and not whatever stlc the cluster started with.
    ``folder``, the driver's current folder, goes after it: ``stlc train`` finds a user's
    ``--env plants:Rover-v0`` there, and a worker runs in a folder of Ray's.  On a multi-node
    cluster these paths must exist on every node (or the packages be installed there).
    """
    env = {"OMP_WAIT_POLICY": "PASSIVE", "OMP_NUM_THREADS": "1"}
    path = [p for p in (driver_env.get("PYTHONPATH"), folder) if p]
    if path:
        env["PYTHONPATH"] = os.pathsep.join(path)
    return env


def init_ray(address: str | None, say: Say) -> Any:
    """Start a local Ray sized to this machine, or connect to ``address``."""
    import logging

    import ray

    from stlc.training.threads import available_cores

    env = {"env_vars": worker_env(os.environ, os.getcwd())}
    try:
        if address is None:
            ray.init(address="local", num_cpus=available_cores(), include_dashboard=False,
                     log_to_driver=False,
                     logging_level=logging.WARNING, runtime_env=env)
        else:
            ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING,
                     runtime_env=env)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        where = "a local Ray" if address is None else f"the Ray cluster at {address}"
        raise UsageError(f"could not start {where}: {exc}") from None
    cpus = int(ray.cluster_resources().get("CPU", 1))
    say(f"ray: {'local, ' if address is None else address + ', '}{cpus} CPUs")
    return ray


def run_ray(trials: Sequence[Any], out: Path, *, command: str, say: Say, address: str | None,
            max_concurrent: int | None, max_retries: int = 3) -> list[TrialResult]:
    """Every trial as a Ray task (num_cpus=1), at most ``max_concurrent`` at once."""
    ray = init_ray(address, say)
    task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=True)(_ray_task)
    capacity = max_concurrent or max(1, int(ray.cluster_resources().get("CPU", 1)))
    pending = list(trials)
    running: dict[Any, Any] = {}  # Ray's ObjectRef → its trial (submitted: queued or begun)
    cancelled: set[Any] = set()   # queued ones a stop took back before a worker began them
    results: list[TrialResult] = []
    try:
        with Interrupt(out, say) as interrupt:
            while pending or running:
                while pending and len(running) < capacity and not interrupt.check():
                    trial = pending.pop(0)
                    started_marker(out, trial).unlink(missing_ok=True)  # from an earlier sweep
                    running[task.remote(trial, str(out), command)] = trial
                if not running:
                    break
                done, _ = ray.wait(list(running), num_returns=1, timeout=1.0)
                if interrupt.check():
                    for ref, trial in running.items():
                        if ref not in cancelled and not started_marker(out, trial).exists():
                            ray.cancel(ref, force=False)
                            cancelled.add(ref)
                for ref in done:
                    trial = running.pop(ref)
                    results.append(_ended(_result_of(ray, ref, trial, out, max_retries,
                                                     cancelled=ref in cancelled), say))
    except KeyboardInterrupt:
        for ref in running:
            ray.cancel(ref, force=True)
        raise
    finally:
        ray.shutdown()
    return results


def _result_of(ray: Any, ref: Any, trial: Any, out: Path, retries: int, *,
               cancelled: bool = False) -> TrialResult:
    """The trial's own result; ``cancelled``: a stop took it back while it was queued (one a
    worker began in the meantime still reports itself)."""
    try:
        result: TrialResult = ray.get(ref)
        return result
    except Exception as exc:  # retries exhausted: the worker kept dying or crashing
        if cancelled and isinstance(exc, ray.exceptions.TaskCancelledError):
            return TrialResult(trial.name, "interrupted", finished_step(trial.folder(out)) or 0,
                               NOT_STARTED)
        cause = getattr(exc, "cause", None) or exc
        return TrialResult(trial.name, "failed", finished_step(trial.folder(out)) or 0,
                           f"{type(cause).__name__}: {cause} (Ray retries a dying worker or a "
                           f"crash up to {retries} times; see the Ray logs for each attempt)")


def iter_unfinished(trials: Sequence[Any], out: Path) -> Iterator[Any]:
    from stlc.sweep.trial import is_finished

    for trial in trials:
        if not is_finished(trial.folder(out), trial.config.steps):
            yield trial
