"""The grammar ships inside the wheel and is found by an installed, non-editable package.

``grammars/`` sits outside the ``stlc`` package in the repository; pyproject maps it to
``stlc/grammars/`` in the wheel.  This test builds the wheel, unpacks it, and parses a
spec in a fresh interpreter that sees only the unpacked wheel and lark (``-S``: no
site-packages, so the editable install of the checkout cannot leak in).  It is skipped,
not failed, when the wheel cannot be built (e.g. offline without hatchling installed).
"""
from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import lark
import pytest

ROOT = Path(__file__).resolve().parents[2]

CHILD = """
import importlib.resources, pathlib, sys
import stlc
from stlc.syntax import grammar
from stlc.syntax.parser import parse
site = pathlib.Path(sys.argv[1]).resolve()
assert pathlib.Path(stlc.__file__).resolve().is_relative_to(site), stlc.__file__
assert (importlib.resources.files("stlc") / "grammars" / "stl.lark").is_file()
assert not (pathlib.Path(grammar.__file__).resolve().parents[2] / "grammars").exists()
module = parse("signal x\\nspec G[0,3] x <= 1")
print(type(module.statements[1].body).__name__)
"""


def build_wheel(out: Path) -> Path:
    cmd = [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q", "-w", str(out)]
    if importlib.util.find_spec("hatchling") is not None:
        cmd.append("--no-build-isolation")  # works offline
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired) as exc:
        pytest.skip(f"cannot build the wheel: {exc}")
    wheels = sorted(out.glob("stlc-*.whl"))
    if done.returncode != 0 or not wheels:
        pytest.skip(f"cannot build the wheel here: {done.stderr.strip()[-500:]}")
    return wheels[0]


def test_installed_wheel_finds_its_grammar(tmp_path: Path) -> None:
    wheel = build_wheel(tmp_path / "dist")
    with zipfile.ZipFile(wheel) as archive:
        assert "stlc/grammars/stl.lark" in archive.namelist()
        site = tmp_path / "site"
        archive.extractall(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    lark_home = Path(lark.__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(lark_home)])}
    env.pop("PYTHONHOME", None)
    done = subprocess.run([sys.executable, "-S", "-c", CHILD, str(site)], cwd=elsewhere, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "Always"
