"""``examples/long_sweeps.sh``: its chain names sweep files and results folders that exist, and
the script is valid bash (it runs unattended for hours: a typo would only show at the next start)."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "examples/long_sweeps.sh"


def chain() -> list[list[str]]:
    body = re.search(r"^chain=\(\n(.*?)^\)", SCRIPT.read_text(), re.S | re.M)
    assert body is not None
    return [line.strip().strip('"').split() for line in body.group(1).splitlines() if line.strip()]


def test_every_sweep_of_the_chain_exists_with_its_results_folder() -> None:
    entries = chain()
    assert [e[1] for e in entries] == ["s5", "beyond", "screen"]
    for file, _, results in entries:
        assert (ROOT / "examples" / file).is_file(), file
        assert (ROOT / "examples" / results).is_dir(), results


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_the_script_parses_and_prints_its_usage() -> None:
    subprocess.run(["bash", "-n", str(SCRIPT)], check=True)
    out = subprocess.run(["bash", str(SCRIPT)], capture_output=True, text=True)
    assert out.returncode == 2 and "long_sweeps.sh start" in out.stdout
