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
    assert [e[1] for e in entries] == ["s5", "beyond", "screen", "combos", "margin", "margin_small", "timing"]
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
    be trials of their sweep (else a new machine's seeding would not count them as finished)."""
    from stlc.sweep.sweep_file import load

    file, _, results = entry
    sweep = load(ROOT / "examples" / file)
    names = {t.name for t in sweep.trials}
    assert len(names) == len(sweep.trials) > 0
    committed = {p.parent.relative_to(ROOT / "examples" / results).as_posix()
                 for p in (ROOT / "examples" / results).rglob("run.json")}
    mine = {n for n in committed if n.split("/")[0] in {t.variant.split("/")[0] for t in sweep.trials}}
    assert mine <= names, f"committed trials that {file} does not define: {sorted(mine - names)}"
