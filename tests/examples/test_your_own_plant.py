"""docs/your-own-plant.md runs as written, from a folder outside the project, at a small budget.

The tutorial's code blocks are the files of examples/your_own_plant/ (so text and code cannot
drift), and every command it shows runs in a copy of that folder elsewhere, through real
processes of the installed ``stlc`` entry point: check, train (--env plants:Rover-v0, found in
the current folder without PYTHONPATH), eval, export, then the exported controller driven by
``drive.py`` under the network's delays.  The budget is a few hundred steps, so only that the
path works is checked here; what the full budget reaches is in the tutorial (measured).
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "your-own-plant.md"
FILES = ROOT / "examples" / "your_own_plant"


def code_blocks(text: str) -> list[str]:
    return [m.group(2) for m in re.finditer(r"```(python|text)\n(.*?)```", text, re.S)]


def test_the_tutorial_shows_the_example_files_as_they_are() -> None:
    blocks = code_blocks(DOC.read_text(encoding="utf-8"))
    for name in ("plants.py", "rover.stl", "drive.py"):
        assert (FILES / name).read_text(encoding="utf-8") in blocks, f"{name} differs from the tutorial"


def stlc_bin() -> str:
    found = shutil.which("stlc", path=str(Path(sys.executable).parent)) or shutil.which("stlc")
    assert found, "the stlc entry point is not installed"
    return found


def run(folder: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}   # found from the current folder
    env["OMP_NUM_THREADS"] = "1"
    return subprocess.run(list(argv), cwd=folder, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_every_command_of_the_tutorial_runs_from_a_folder_of_its_own(tmp_path: Path) -> None:
    folder = tmp_path / "my_rover"
    folder.mkdir()
    for name in ("plants.py", "rover.stl", "drive.py"):
        shutil.copy(FILES / name, folder / name)
    stlc = stlc_bin()
    checked = run(folder, stlc, "check", "rover.stl")
    assert checked.returncode == 0 and "in the τd-MDP fragment" in checked.stdout, checked.stderr
    trained = run(folder, stlc, "train", "rover.stl", "--env", "plants:Rover-v0", "--steps", "480",
                  "--eval-every", "240", "--set", "learning_starts=240", "--set", "eval_episodes=4",
                  "--set", "hidden=16", "--set", "threads=1", "--out", "runs/rover", "--progress", "log")
    assert trained.returncode == 0, trained.stderr
    assert "x: shift 2, scale 2" in trained.stderr and "fractions of each predicate's span" in trained.stderr
    evaluated = run(folder, stlc, "eval", "runs/rover", "--episodes", "4")
    assert evaluated.returncode == 0 and "success rate" in evaluated.stdout + evaluated.stderr, evaluated.stderr
    exported = run(folder, stlc, "export", "runs/rover", "-o", "rover_controller.py")
    assert exported.returncode == 0 and (folder / "rover_controller.py").is_file(), exported.stderr
    driven = run(folder, sys.executable, "drive.py")
    assert driven.returncode == 0 and re.fullmatch(r"\d+ of 20 episodes satisfy the spec\n", driven.stdout), \
        driven.stderr
    missing = run(folder, stlc, "train", "rover.stl", "--env", "plantz:Rover-v0", "--out", "runs/x")
    assert missing.returncode == 2 and "Traceback" not in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1 and "no module named 'plantz'" in missing.stderr
