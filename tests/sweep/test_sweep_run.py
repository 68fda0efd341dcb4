"""Sweeps end to end: serial and on local Ray; a killed worker and a Ctrl-C lose nothing.

The comparisons are exact: a trial resumed from a checkpoint replays the run it continues
(see stlc.training.loop), so every progress.csv column but the timings must equal an
uninterrupted sweep's.
"""
from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stlc.cli.main import main
from tests.sweep.conftest import TWO_VARIANTS, write_sweep

TIMING = ("wall_time_s", "steps_per_s")
TRIALS = ("proposed/seed0", "proposed/seed1", "tau_mdp/seed0", "tau_mdp/seed1")


def progress(out: Path) -> dict[str, list[dict[str, str]]]:
    table = {}
    for name in TRIALS:
        with open(out / name / "progress.csv", newline="") as fh:
            table[name] = [{k: v for k, v in row.items() if k not in TIMING}
                           for row in csv.DictReader(fh)]
    return table


def sweep_cli(*args: object) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "stlc.cli.main", "sweep", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)


def wait_for_rows(out: Path, timeout: float = 120.0) -> None:
    """Until some trial has written an evaluation (and so has trained a while)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for name in TRIALS:
            path = out / name / "progress.csv"
            if path.exists() and len(path.read_text().splitlines()) >= 2:
                return
        time.sleep(0.1)
    raise AssertionError("no trial wrote an evaluation in time")


def trial_workers(driver: int) -> list[int]:
    """Ray worker processes running a trial *of this driver's* local cluster (its descendants;
    another sweep on the machine has workers of its own, which must be left alone)."""
    parent: dict[int, int] = {}
    title: dict[int, str] = {}
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            stat = (proc / "stat").read_text()
            title[int(proc.name)] = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        parent[int(proc.name)] = int(stat.rsplit(")", 1)[1].split()[1])

    def descends(pid: int) -> bool:
        while pid > 1:
            pid = parent.get(pid, 0)
            if pid == driver:
                return True
        return False

    return sorted(p for p, t in title.items() if "ray::_ray_task" in t and descends(p))


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """The uninterrupted sweep, serial and in-process: what every other way must reproduce."""
    folder = tmp_path_factory.mktemp("reference")
    path = write_sweep(folder, TWO_VARIANTS, steps=1200)
    assert main(["sweep", str(path), "--out", str(folder / "out"), "--serial"]) == 0
    return path, progress(folder / "out")


def test_serial_sweep_writes_ordinary_run_folders(reference: tuple[Path, dict],
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    path, table = reference
    out = path.parent / "out"
    for name in TRIALS:
        trial = out / name
        assert {"run.json", "config.toml", "progress.csv", "spec.stl", "checkpoints"} <= \
            {p.name for p in trial.iterdir()}
        assert [int(r["step"]) for r in table[name]] == [48 * k for k in range(1, 26)]
    assert main(["eval", str(out / "tau_mdp" / "seed1"), "--episodes", "2",
                 "--out-dir", str(path.parent / "ev")]) == 0
    capsys.readouterr()
    # re-running a finished sweep with --resume is a no-op
    before = {p: p.stat().st_mtime_ns for p in out.rglob("progress.csv")}
    assert main(["sweep", str(path), "--out", str(out), "--resume"]) == 0
    assert "all 4 trials are finished; nothing to do" in capsys.readouterr().err
    assert before == {p: p.stat().st_mtime_ns for p in out.rglob("progress.csv")}
    # and without --resume the folder is not reused by accident
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert "pass --resume" in capsys.readouterr().err


ray = pytest.importorskip("ray", reason="the Ray extra is not installed")


def test_ray_sweep_equals_the_serial_one(reference: tuple[Path, dict], tmp_path: Path) -> None:
    path, table = reference
    proc = sweep_cli(path, "--out", tmp_path / "out")
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, log
    assert "ray: local, " in log and "sweep finished: 4 trials" in log
    assert "tau_mdp/seed1" in log and "ETA" in log  # one line per trial evaluation
    assert progress(tmp_path / "out") == table


def test_a_killed_worker_is_retried_from_its_checkpoint(reference: tuple[Path, dict],
                                                        tmp_path: Path) -> None:
    path, table = reference
    out = tmp_path / "out"
    proc = sweep_cli(path, "--out", out)
    wait_for_rows(out)
    pids = trial_workers(proc.pid)
    assert pids, "no running trial worker found"
    os.kill(pids[0], signal.SIGKILL)
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, log
    assert progress(out) == table


def test_ctrl_c_then_resume_gives_the_uninterrupted_result(reference: tuple[Path, dict],
                                                           tmp_path: Path) -> None:
    path, table = reference
    out = tmp_path / "out"
    proc = sweep_cli(path, "--out", out)
    wait_for_rows(out)
    proc.send_signal(signal.SIGINT)
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode == 130, log
    assert "stops at its next checkpoint" in log and "--resume" in log
    assert "Traceback" not in log and "stopped; carry on with:" in log
    assert "stopped at step" in log  # a trial was caught mid-run and checkpointed
    proc = sweep_cli(path, "--out", out, "--resume")
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, log
    assert progress(out) == table


def test_collect_copies_the_small_files_of_finished_trials(reference: tuple[Path, dict],
                                                           tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    path, _table = reference
    out = path.parent / "out"
    assert main(["sweep", "--collect", str(out), str(tmp_path / "res")]) == 0
    assert "copied 4 trial(s)" in capsys.readouterr().out
    files = sorted(p.relative_to(tmp_path / "res").as_posix() for p in (tmp_path / "res").rglob("*")
                   if p.is_file())
    assert files == sorted(f"{t}/{n}" for t in TRIALS
                           for n in ("config.toml", "progress.csv", "run.json", "spec.stl"))
    assert main(["sweep", "--report", str(tmp_path / "res")]) == 0  # a report from the copy
    assert "proposed" in capsys.readouterr().out


def test_without_ray_the_trials_run_in_process_and_it_says_how_to_parallelise(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    import stlc.sweep.engines as engines

    monkeypatch.setattr(engines, "ray_available", lambda: False)
    path = write_sweep(tmp_path, "[variants.only]\n", steps=24, seeds="[3]")
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err
    assert "(serial)" in err and "pip install 'stlc[ray]'" in err
    assert (tmp_path / "o" / "only" / "seed3" / "progress.csv").exists()
    assert main(["sweep", str(path), "--out", str(tmp_path / "o2"), "--address", "auto"]) == 2
    assert "--address needs Ray" in capsys.readouterr().err
    assert not (tmp_path / "o2").exists()  # nothing started


def test_collected_results_copied_back_count_as_finished(reference: tuple[Path, dict],
                                                         tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    """On a new machine: copy the committed small files into the sweep folder; --resume skips them."""
    path, _ = reference
    assert main(["sweep", "--collect", str(path.parent / "out"), str(tmp_path / "again")]) == 0
    assert main(["sweep", str(path), "--out", str(tmp_path / "again"), "--resume"]) == 0
    assert "all 4 trials are finished; nothing to do" in capsys.readouterr().err


def test_a_cluster_worker_gets_the_drivers_python_path() -> None:
    """Workers of a ``ray start`` cluster inherit that command's environment, not the driver's."""
    from stlc.sweep.engines import worker_env

    assert worker_env({"PYTHONPATH": "/frozen/code", "HOME": "/h"}) == {
        "OMP_WAIT_POLICY": "PASSIVE", "OMP_NUM_THREADS": "1", "PYTHONPATH": "/frozen/code"}
    assert "PYTHONPATH" not in worker_env({"PYTHONPATH": ""})
    assert "PYTHONPATH" not in worker_env({})
    # the driver's folder after it: a user's plants.py where `stlc sweep` runs (--env plants:Rover-v0)
    assert worker_env({"PYTHONPATH": "/frozen/code"}, "/home/me/rover")["PYTHONPATH"] == \
        os.pathsep.join(["/frozen/code", "/home/me/rover"])
    assert worker_env({}, "/home/me/rover")["PYTHONPATH"] == "/home/me/rover"


def test_a_trial_queued_behind_a_stop_does_not_start(two_by_two: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """A stop reaches the trials that Ray has not started yet too: they end at once, no folder
    made, no buffer loaded and saved again (the next --resume starts them)."""
    from stlc.sweep.engines import run_serial
    from stlc.sweep.sweep_file import load
    from stlc.sweep.trial import STOP_FILE, run_trial

    out = tmp_path / "out"
    out.mkdir()
    (out / STOP_FILE).touch()
    trials = load(two_by_two).trials
    result = run_trial(trials[0], out, command="test")
    assert (result.status, result.step, result.message) == (
        "interrupted", 0, "not started: the sweep is stopping")
    assert not trials[0].folder(out).exists()
    run_serial(trials, out, command="test", say=print)
    assert "proposed/seed0: not started: the sweep is stopping" in capsys.readouterr().out
    assert not any(t.folder(out).exists() for t in trials)


def test_a_trial_leaves_sigterm_to_its_worker(two_by_two: Path, tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """`stlc train` saves on SIGTERM; a sweep's trial must not: a worker its scheduler terminates
    dies, and Ray retries it from its checkpoint (a trial that returned "interrupted" would not be)."""
    from stlc.sweep.sweep_file import load
    from stlc.sweep.trial import run_trial
    from stlc.training import loop
    from stlc.training.control import TrainResult

    seen = {}

    def fake_train(*args, **kwargs):  # type: ignore[no-untyped-def]
        seen.update(kwargs)
        return TrainResult(Path(args[3]), 0, "done", None)

    monkeypatch.setattr(loop, "train", fake_train)
    run_trial(load(two_by_two).trials[0], tmp_path / "out", command="test")
    assert tuple(seen["stop_signals"]) == (signal.SIGINT,)
