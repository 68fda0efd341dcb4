"""run.json names the CPU a run trained on (and each CPU it moved to): training is deterministic
per seed on one CPU only, and env-steps/s compare only on the same one."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from stlc.training import session as session_module
from stlc.training.loop import train
from stlc.training.threads import cpu_model
from tests.paper_config import paper_config

from test_loop_fakes import BandEnv

CFG = paper_config(steps=20, hidden=8, buffer_size=50, batch_size=4, learning_starts=5, eval_every=10,
                   eval_episodes=1, checkpoint_every=10, threads=1)


def test_the_model_name_is_read_from_cpuinfo(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 9B14\n"
                    "processor\t: 1\nmodel name\t: AMD EPYC 9B14\n")
    assert cpu_model(str(info)) == "AMD EPYC 9B14"
    assert cpu_model(str(tmp_path / "absent")) not in ("", None)       # platform's word instead


def test_a_name_that_hides_the_generation_gets_the_family_and_model(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\ncpu family\t: 26\nmodel\t\t: 2\nmodel name\t: AMD EPYC\n\n"
                    "processor\t: 1\ncpu family\t: 26\nmodel\t\t: 2\nmodel name\t: AMD EPYC\n")
    assert cpu_model(str(info)) == "AMD EPYC (family 26, model 2)"


def test_a_run_records_its_cpu_and_a_resume_elsewhere_adds_the_new_one(tmp_path: Path,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "run"
    monkeypatch.setattr(session_module, "cpu_model", lambda: "Xeon A")
    train(BandEnv, None, CFG.replace(steps=10), out, seeds=[0], progress="none")  # type: ignore[arg-type]
    assert json.loads((out / "run.json").read_text())["cpu"] == "Xeon A"
    train(BandEnv, None, CFG.replace(steps=20), out, seeds=[0], progress="none", resume=True)  # type: ignore[arg-type]
    assert json.loads((out / "run.json").read_text())["cpu"] == "Xeon A"            # same CPU: once
    monkeypatch.setattr(session_module, "cpu_model", lambda: "EPYC B")
    train(BandEnv, None, CFG.replace(steps=30), out, seeds=[0], progress="none", resume=True)  # type: ignore[arg-type]
    assert json.loads((out / "run.json").read_text())["cpu"] == "Xeon A, then EPYC B"
