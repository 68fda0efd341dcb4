"""A stop cancels the trials still queued for a CPU: on a cluster shared with other sweeps they
would otherwise hold the stopping sweep until cores came free (seen on 2 cores, three sweeps).

Ray's scheduling is replaced by a fake cluster with no free CPU for the queued trials, so that
the driver's side, what it cancels and what it reports, is checked exactly and at once.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import stlc.sweep.engines as engines
from stlc.sweep.sweep_file import load
from stlc.sweep.trial import NOT_STARTED, STOP_FILE, TrialResult
from tests.sweep.conftest import TWO_VARIANTS, write_sweep


class TaskCancelledError(Exception):
    pass


class FakeCluster:
    """Two submitted trials begin (a worker writes their marker); the others wait for a CPU
    that never comes.  The begun ones return when the stop file appears, as real trials do."""

    class exceptions:
        TaskCancelledError = TaskCancelledError

    def __init__(self, out: Path, cpus: int) -> None:
        self.out, self.cpus = out, cpus
        self.submitted: list[Any] = []
        self.cancelled: list[str] = []
        self.waits = 0

    def remote(self, **_options: Any) -> Any:
        cluster = self

        class Task:
            @staticmethod
            def remote(trial: Any, out: str, command: str) -> Any:
                ref = len(cluster.submitted)
                cluster.submitted.append(trial)
                if ref < cluster.cpus:
                    engines.mark_started(Path(out), trial)
                return ref

        return lambda _fn: Task

    def cluster_resources(self) -> dict[str, float]:
        return {"CPU": 4.0}          # the driver may submit 4; only `cpus` of them get a core

    def wait(self, refs: list[int], num_returns: int, timeout: float) -> tuple[list, list]:
        self.waits += 1
        assert self.waits < 50, "the stopping driver still waits on trials queued for a CPU"
        if self.waits == 3:          # someone runs `long_sweeps.sh stop` while all four wait
            (self.out / STOP_FILE).touch()
        stopping = (self.out / STOP_FILE).exists()
        ready = [r for r in refs if (r < self.cpus and stopping) or
                 self.submitted[r].name in self.cancelled]
        return ready[:num_returns], [r for r in refs if r not in ready[:num_returns]]

    def cancel(self, ref: int, force: bool) -> None:
        assert not force, "a queued trial is taken back, never a worker killed"
        assert ref >= self.cpus, "a trial a worker began is never cancelled"
        self.cancelled.append(self.submitted[ref].name)

    def get(self, ref: int) -> TrialResult:
        name = self.submitted[ref].name
        if name in self.cancelled:
            raise TaskCancelledError(name)
        return TrialResult(name, "interrupted", 24, "")

    def shutdown(self) -> None:
        pass


def test_a_stop_cancels_the_queued_trials_and_lets_the_begun_ones_checkpoint(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    sweep = load(write_sweep(tmp_path, TWO_VARIANTS))
    out = tmp_path / "out"
    out.mkdir()
    stale = engines.started_marker(out, sweep.trials[3])
    stale.parent.mkdir()
    stale.touch()                    # left by an earlier sweep in this folder: not a begun trial
    cluster = FakeCluster(out, cpus=2)
    monkeypatch.setattr(engines, "init_ray", lambda address, say: cluster)
    said: list[str] = []
    results = engines.run_ray(sweep.trials, out, command="test", say=said.append, address=None,
                              max_concurrent=None)
    names = [t.name for t in sweep.trials]
    assert cluster.cancelled == names[2:]
    by_name = {r.name: r for r in results}
    assert set(by_name) == set(names)
    assert all(by_name[n].status == "interrupted" for n in names)
    assert [by_name[n].message for n in names[2:]] == [NOT_STARTED] * 2
    assert f"{names[3]}: {NOT_STARTED}" in said
