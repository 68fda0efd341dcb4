"""Ctrl-C on a real process: the first saves and prints the resume command, the second quits."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stlc.training import checkpoint

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

SCRIPT = """
import sys, time
sys.path.insert(0, {here!r})
from test_loop_fakes import BandEnv, FakeAgent
import dataclasses
from stlc.config import preset
from stlc.training.loop import train


class Announcing(BandEnv):
    steps = 0

    def step(self, action):
        Announcing.steps += 1
        if Announcing.steps == 1500:
            print("mid-episode", file=sys.stderr, flush=True)
        if Announcing.steps > 1500:
            time.sleep(0.004)  # the rest of this episode takes 2 s: time for a second Ctrl-C
        return super().step(action)


cfg = dataclasses.replace(preset("paper"), steps=10**7, buffer_size=1000, batch_size=8,
                          eval_every={eval_every}, eval_episodes=2, checkpoint_every={horizon})
try:
    r = train(lambda: Announcing(horizon={horizon}), None, cfg, {out!r}, make_agent=FakeAgent,
              progress="log")
except KeyboardInterrupt:
    print("quit without saving", file=sys.stderr)
    sys.exit(130)
sys.exit(130 if r.status == "interrupted" else 0)
"""


def _start(out: Path, horizon: int, eval_every: int) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code = SCRIPT.format(here=str(HERE), out=str(out), horizon=horizon, eval_every=eval_every)
    return subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True, env=env)


def _wait_for(proc: subprocess.Popen[str], start: str) -> list[str]:
    lines: list[str] = []
    deadline = time.time() + 60
    assert proc.stderr is not None
    while time.time() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith(start):
            return lines
    proc.kill()
    pytest.fail(f"training never printed {start!r}:\n" + "".join(lines))


def test_first_ctrl_c_saves_and_prints_the_resume_command(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = _start(out, horizon=10, eval_every=200)
    _wait_for(proc, "step 200:")   # the first evaluation
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert f"resume with: stlc train --resume {out}" in err
    latest = checkpoint.load_latest(out)
    assert latest is not None and latest.step % 10 == 0 and latest.meta["episode_boundary"]


def test_second_ctrl_c_quits_and_leaves_checkpoints_intact(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = _start(out, horizon=1000, eval_every=10**6)  # ckpt_1000, then Ctrl-C at step 1500
    _wait_for(proc, "mid-episode")
    proc.send_signal(signal.SIGINT)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "quit without saving" in err, err
    assert "resume with" not in err
    assert [p.name for p in checkpoint.list_steps(out)] == ["ckpt_1000"]
    assert checkpoint.load_latest(out).step == 1000  # type: ignore[union-attr]
