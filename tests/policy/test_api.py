"""``import stlc`` stays light and registers the envs; ``stlc.train`` behaves as ``stlc train``."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import stlc
from stlc.errors import UsageError

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tiny_run import SPEC, make_tiny_run


def python(code: str) -> str:
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return res.stdout.strip()


def test_import_stlc_imports_neither_gymnasium_nor_numpy():
    out = python("import sys, stlc; print(sorted(m for m in ('gymnasium', 'numpy', 'torch', 'stlc.env')"
                 " if m in sys.modules))")
    assert out == "[]"


@pytest.mark.parametrize("order", ["import stlc, gymnasium", "import gymnasium, stlc"])
def test_gymnasium_make_works_after_import_stlc(order):
    out = python(f"{order}\nimport sys\nbefore = 'stlc.env' in sys.modules\n"
                 "env = gymnasium.make('stlc/TwoWheeledRobot-v0')\n"
                 "print(env.observation_space.shape, before)")
    assert out == "(3,) False"          # registered by name; the env code loads at make()


def test_train_returns_a_run_and_refuses_to_clobber(tmp_path):
    run = make_tiny_run(tmp_path, seeds=(0,), steps=100)
    assert run.status == "done" and run.step >= 100
    assert {r["seed"] for r in run.progress()} == {0}
    assert run.info()["command"].startswith("stlc.train(")
    assert stlc.open_run(run.folder).policy("latest").step == run.step
    with pytest.raises(UsageError, match="already exists"):
        make_tiny_run(tmp_path, seeds=(0,), steps=100)
    with pytest.raises(UsageError, match="unknown key 'hiden'"):
        stlc.train(tmp_path / "reach.stl", out=tmp_path / "other", steps=10, hiden=3)
    with pytest.raises(UsageError, match="save it to a file"):
        stlc.train(SPEC, out=tmp_path / "text")
    with pytest.raises(UsageError, match="not an stlc run folder"):
        stlc.open_run(tmp_path)
