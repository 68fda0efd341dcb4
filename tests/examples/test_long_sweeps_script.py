"""``examples/long_sweeps.sh``: its table names sweep files and results folders that exist, and
the script is valid bash (it runs unattended for hours: a typo would only show at the next start)."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "examples/long_sweeps.sh"


def sweep_table() -> list[list[str]]:
    body = re.search(r"^sweep_table=\(\n(.*?)^\)", SCRIPT.read_text(), re.S | re.M)
    assert body is not None
    return [line.strip().strip('"').split() for line in body.group(1).splitlines() if line.strip()]


def test_every_sweep_of_the_table_exists_with_its_results_folder() -> None:
    entries = sweep_table()
    assert [e[1] for e in entries] == ["s5", "beyond", "screen", "combos", "margin", "margin_small", "timing",
                                    "stability", "delayed", "bonus",
                                    "average", "bonus_time", "steady", "confirm", "checks",
                                    "discovery", "confirm_unmet",
                                    "discovery_sum", "confirm_sum", "discovery_bonus",
                                    "confirm_bonus", "floor", "rescue", "confirm_nstep",
                                    "floor_nstep", "pink", "confirm_pink", "horizon_terminal",
                                    "bench", "levers", "confirm_hidden128", "levers128",
                                    "width_paired", "confirm_hidden256", "warmup"]
    for file, _, results in entries:
        assert (ROOT / "examples" / file).is_file(), file
        assert (ROOT / "examples" / results).is_dir(), results


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_the_script_parses_and_prints_its_usage() -> None:
    subprocess.run(["bash", "-n", str(SCRIPT)], check=True)
    out = subprocess.run(["bash", str(SCRIPT)], capture_output=True, text=True)
    assert out.returncode == 2 and "long_sweeps.sh start" in out.stdout


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_start_and_stop_refuse_an_unknown_sweep_before_doing_anything(tmp_path: Path) -> None:
    import os
    import sys

    env = {**os.environ, "SWEEPS": str(tmp_path / "sweeps"), "PYTHON": sys.executable}
    for command in ("start", "stop"):
        out = subprocess.run(["bash", str(SCRIPT), command, "combos", "nosuch"], capture_output=True,
                             text=True, env=env, timeout=60)
        assert out.returncode == 2 and "no sweep folder 'nosuch'" in out.stderr
        assert "combos" in out.stderr and list((tmp_path / "sweeps").iterdir()) == []


@pytest.mark.parametrize("entry", sweep_table(), ids=lambda e: e[1])
def test_every_sweep_of_the_table_loads_with_the_trials_its_results_folder_expects(entry: list[str]) -> None:
    """A broken sweep file would only fail hours into an unattended run; the committed trials must
    be trials of their sweep (else a new machine's seeding would not count them as finished).  The
    benchmark's SB3 baselines share its results folder but are baselines.py's trials (their run.json
    names the stable_baselines3 version), not a sweep's."""
    import json

    from stlc.sweep.sweep_file import load

    file, _, results = entry
    sweep = load(ROOT / "examples" / file)
    names = {t.name for t in sweep.trials}
    assert len(names) == len(sweep.trials) > 0
    committed = {p.parent.relative_to(ROOT / "examples" / results).as_posix()
                 for p in (ROOT / "examples" / results).rglob("run.json")
                 if "stable_baselines3" not in json.loads(p.read_text(encoding="utf-8"))}
    mine = {n for n in committed if n.split("/")[0] in {t.variant.split("/")[0] for t in sweep.trials}}
    assert mine <= names, f"committed trials that {file} does not define: {sorted(mine - names)}"


FAKE_PYTHON = """#!/usr/bin/env bash
# Stands in for the venv's python: the cluster is "up", a sweep's dry run lists no trials, a driver
# exits at once; every call is logged.
echo "$*" >> "$FAKE_LOG"
case "$*" in
  *"ray.scripts.scripts status"*) exit 0 ;;
  *available_cores*) echo 2 ;;
esac
exit 0
"""


def fake_python_env(tmp_path: Path, text: str = FAKE_PYTHON, **extra: str) -> tuple[dict[str, str], Path, Path]:
    """The environment that runs the script with ``text`` as its python (every call logged), the
    sweeps under tmp_path, no start wait and no CORES of the caller's; and the log and sweeps paths."""
    import os

    fake, log, sweeps = tmp_path / "python", tmp_path / "calls.log", tmp_path / "sweeps"
    fake.write_text(text)
    fake.chmod(0o755)
    env = {**os.environ, "SWEEPS": str(sweeps), "PYTHON": str(fake), "FAKE_LOG": str(log),
           "START_WAIT": "0"}
    env.pop("CORES", None)
    return {**env, **extra}, log, sweeps


@pytest.mark.skipif(shutil.which("bash") is None or shutil.which("git") is None, reason="needs bash, git")
def test_start_with_names_starts_and_freezes_only_those(tmp_path: Path) -> None:
    """Regression: `start timing margin_small` stopped on an unset array entry of the sweeps it
    was not given, and froze them to today's code."""
    env, log, sweeps = fake_python_env(tmp_path)
    out = subprocess.run(["bash", str(SCRIPT), "start", "combos"], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "beyond_paper/archive/combos.toml: from" in out.stdout and "screen.toml" not in out.stdout
    assert sorted(p.name for p in sweeps.iterdir() if not p.name.startswith(".")) == [
        "code", "combos", "logs"]                  # no other sweep folder made or frozen
    assert (sweeps / "combos" / ".code").read_text().strip()
    drivers = driver_calls(log)
    assert len(drivers) == 1 and "combos.toml" in drivers[0]


def driver_calls(log: Path, wait_s: float = 30.0) -> list[str]:
    """The drivers the script started in the background; they may log their call after the script
    has returned (START_WAIT=0), so wait for the first one (CI once read the log before it did)."""
    import time

    def calls() -> list[str]:
        return [line for line in log.read_text().splitlines()
                if "stlc.cli.main sweep" in line and "--resume" in line]

    deadline = time.monotonic() + wait_s
    while not calls() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(1.0)  # a wrongly started second driver would log about as soon as the first
    return calls()


@pytest.mark.skipif(shutil.which("bash") is None or shutil.which("git") is None, reason="needs bash, git")
def test_start_with_only_passes_each_pattern_unexpanded_to_the_driver(tmp_path: Path) -> None:
    """ONLY='a/* */seed2' reaches `stlc sweep` as two --only patterns, not as the files a shell glob
    of the current folder would give."""
    (tmp_path / "plant_avg_time").mkdir()
    (tmp_path / "plant_avg_time" / "seed0").mkdir()         # what an expanded glob would find
    env, log, _ = fake_python_env(tmp_path, ONLY="plant_avg_time/*  */seed2")
    out = subprocess.run(["bash", str(SCRIPT), "start", "timing"], capture_output=True, text=True,
                         env=env, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    drivers = driver_calls(log)
    assert len(drivers) == 1 and drivers[0].endswith("--only plant_avg_time/* --only */seed2")


# As FAKE_PYTHON, but no cluster is up until the script has started one.
FAKE_PYTHON_NO_CLUSTER = FAKE_PYTHON.replace(
    '*"ray.scripts.scripts status"*) exit 0 ;;',
    '*"ray.scripts.scripts status"*) grep -q "scripts start --head" "$FAKE_LOG"; exit $? ;;')


def _start_without_a_cluster(tmp_path: Path, cores: str | None) -> tuple[subprocess.CompletedProcess[str], Path]:
    env, log, _ = fake_python_env(tmp_path, FAKE_PYTHON_NO_CLUSTER,
                                  **({} if cores is None else {"CORES": cores}))
    out = subprocess.run(["bash", str(SCRIPT), "start", "timing"], capture_output=True, text=True,
                         env=env, timeout=120)
    return out, log


def _cluster_starts(log: Path) -> list[str]:
    return [line for line in log.read_text().splitlines() if "scripts start --head" in line]


@pytest.mark.skipif(shutil.which("bash") is None or shutil.which("git") is None, reason="needs bash, git")
@pytest.mark.parametrize(("cores", "expected"), [(None, "2"), ("3", "3")])
def test_start_sizes_its_cluster_by_cores_or_the_machine(tmp_path: Path, cores: str | None,
                                                         expected: str) -> None:
    out, log = _start_without_a_cluster(tmp_path, cores)
    assert out.returncode == 0, out.stderr
    starts = _cluster_starts(log)
    assert len(starts) == 1 and f"--num-cpus {expected} " in starts[0]
    assert f"({expected} CPUs" in out.stdout


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
@pytest.mark.parametrize("cores", ["0", "two", "-1", "1.5"])
def test_start_refuses_a_bad_cores_before_doing_anything(tmp_path: Path, cores: str) -> None:
    out, log = _start_without_a_cluster(tmp_path, cores)
    assert out.returncode == 2 and f"CORES must be a whole number of CPUs ≥ 1, got '{cores}'" in out.stderr
    assert not (tmp_path / "sweeps" / "logs").exists() and not log.exists()
