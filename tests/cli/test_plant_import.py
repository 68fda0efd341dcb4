"""``--env module:EnvId`` and ``--env module:ClassName``: a user's plant from the folder stlc runs
in, and one line (exit 2) for every way it can fail to import or build (BAD-INPUTS.md 26)."""
from __future__ import annotations

import json
import shutil
import sys
import uuid
from pathlib import Path

import pytest

import stlc
from stlc.cli.main import main
from stlc.errors import UsageError

SPEC = "signal x, y\nspec G[0,6] (F[0,3] x >= 1 and F[0,3] y <= 2)\n"
TINY = ["--steps", "24", "--d-sc", "1", "--d-ca", "1", "--d-sc-max", "1", "--d-ca-max", "1",
        "--set", "hidden=32", "--set", "batch_size=8", "--set", "eval_episodes=3",
        "--set", "checkpoint_every=12", "--set", "threads=1", "--eval-every", "12",
        "--progress", "none"]
PLANT = '''
import gymnasium as gym
import numpy as np
from gymnasium import spaces


class Rover(gym.Env):
    """A point in the plane, unbounded, moved by its velocity input."""

    def __init__(self, speed=1.0):
        if speed < 0:
            raise RuntimeError("speed must be >= 0")
        self.observation_space = spaces.Box(-np.inf, np.inf, (2,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.speed = speed

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(0, 1, 2)
        return self.x.copy(), {}

    def step(self, u):
        self.x = self.x + 0.1 * self.speed * np.clip(u, -1, 1)
        return self.x.copy(), 0.0, False, False, {}


gym.register("ID", entry_point=Rover)
'''


def stlc_cli(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str]:
    rc = main([str(a) for a in args])
    captured = capsys.readouterr()
    err = captured.err + captured.out
    assert "Traceback" not in err
    return rc, err


@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The user's folder, the current one: spec.stl and nothing on sys.path or PYTHONPATH."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    monkeypatch.delenv("PYTHONPATH", raising=False)
    (tmp_path / "spec.stl").write_text(SPEC)
    return tmp_path


def write_plant(folder: Path, body: str = PLANT) -> tuple[str, str]:
    """A fresh module (a new name each time: imports are cached) and the id it registers."""
    tag = uuid.uuid4().hex[:8]
    module, env_id = f"plants_{tag}", f"Rover{tag}-v0"
    (folder / f"{module}.py").write_text(body.replace('"ID"', repr(env_id)))
    return module, env_id


def test_module_env_id_from_the_current_folder_trains_evaluates_and_records_its_plant(
        capsys: pytest.CaptureFixture[str], folder: Path) -> None:
    module, env_id = write_plant(folder)
    rc, err = stlc_cli(capsys, "train", "spec.stl", "--env", f"{module}:{env_id}", "--out", "run", *TINY)
    assert rc == 0, err
    info = json.loads((folder / "run" / "run.json").read_text())
    assert info["env_id"] == f"{module}:{env_id}"
    assert info["plant"] == {"env": f"{module}:{env_id}", "module": module}
    assert info["obs_scale"] == [[1.0, 2.0], [1.0, 1.0]]   # unbounded box: the spec's constants
    rc, err = stlc_cli(capsys, "eval", "run", "--out", "ev")
    assert rc == 0, err

    # the plant's module gone: eval says which module and how to fix it, in one line
    (folder / f"{module}.py").unlink()
    sys.modules.pop(module, None)
    shutil.rmtree(folder / "__pycache__", ignore_errors=True)
    rc, err = stlc_cli(capsys, "eval", "run", "--out", "ev2")
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert f"no module named {module!r}" in err and "PYTHONPATH" in err and "pip install -e" in err
    assert f"this run's plant '{module}:{env_id}' (recorded in its run.json)" in err and "--env" not in err

    # the policy needs no plant (export works); only rebuilding its env does
    policy = stlc.load_policy(folder / "run")
    with pytest.raises(UsageError, match=f"no module named {module!r}"):
        policy.make_env()
    rc, err = stlc_cli(capsys, "export", "run", "-o", "controller.py")
    assert rc == 0, err


def test_module_class_name_builds_the_class_with_the_env_options(
        capsys: pytest.CaptureFixture[str], folder: Path) -> None:
    from stlc.training.envs import env_factory

    module, _ = write_plant(folder)
    factory = env_factory(f"{module}:Rover")
    plant = factory.make_plant({"speed": 2.0})
    assert type(plant).__name__ == "Rover" and plant.speed == 2.0
    rc, err = stlc_cli(capsys, "train", "spec.stl", "--env", f"{module}:Rover", "--env-option", "sped=1",
                       "--out", "bad", *TINY)
    assert rc == 2 and "sped" in err and f"{module}:Rover" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("env, expected", [
    ("nosuchmodule_xyz:Rover-v0", ["no module named 'nosuchmodule_xyz'", "PYTHONPATH", "pip install -e"]),
    ("MyPlant-v0", ["--env MyPlant-v0: no gymnasium env has this id", "yourmodule:MyPlant-v0"]),
])
def test_a_plant_that_is_not_there_is_one_line_exit_2(
        capsys: pytest.CaptureFixture[str], folder: Path, env: str, expected: list[str]) -> None:
    rc, err = stlc_cli(capsys, "train", "spec.stl", "--env", env, "--out", "r", *TINY)
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert all(e in err for e in expected), err
    assert not (folder / "r" / "run.json").exists()


def test_a_module_that_raises_registers_nothing_or_builds_a_plant_that_raises(
        capsys: pytest.CaptureFixture[str], folder: Path) -> None:
    broken, _ = write_plant(folder, "import numpy\nraise RuntimeError('half-written plant')\n")
    rc, err = stlc_cli(capsys, "train", "spec.stl", "--env", f"{broken}:Rover-v0", "--out", "r", *TINY)
    assert rc == 2 and f"importing module {broken!r} failed: RuntimeError: half-written plant" in err
    missing_dep, _ = write_plant(folder, "import not_installed_dep_xyz\n")
    rc, err = stlc_cli(capsys, "train", "spec.stl", "--env", f"{missing_dep}:Rover-v0", "--out", "r", *TINY)
    assert rc == 2 and "not_installed_dep_xyz" in err and repr(missing_dep) in err
    module, env_id = write_plant(folder)
    rc, err = stlc_cli(capsys, "train", "spec.stl", "--env", f"{module}:Nope-v0", "--out", "r", *TINY)
    assert rc == 2 and f"module {module!r} registers no env 'Nope-v0'" in err
    rc, err = stlc_cli(capsys, "train", "spec.stl", "--env", f"{module}:{env_id}", "--env-option",
                       "speed=-1", "--out", "r", *TINY)
    assert rc == 2 and "building the plant failed: RuntimeError: speed must be >= 0" in err
    assert len(err.strip().splitlines()) == 1


def test_a_sweep_names_the_plant_that_does_not_import(capsys: pytest.CaptureFixture[str],
                                                      folder: Path) -> None:
    (folder / "sweep.toml").write_text('spec = "spec.stl"\nenv = "nosuchmodule_xyz:Rover-v0"\n[variants.a]\n')
    rc, err = stlc_cli(capsys, "sweep", "sweep.toml", "--out", "s", "--dry-run")
    assert rc == 2 and "[variants.a]" in err and "no module named 'nosuchmodule_xyz'" in err


def test_stlc_train_from_python_takes_an_instance_a_class_or_a_callable(folder: Path) -> None:
    """An instance is copied for every env; a callable is called; neither can be rebuilt from the
    run folder, which eval says; a class importable by name is ``module:ClassName``."""
    module, _ = write_plant(folder)
    sys.path.insert(0, str(folder))
    plants = __import__(module)
    args = dict(steps=24, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, hidden=32, batch_size=8,
                eval_episodes=3, checkpoint_every=12, threads=1, eval_every=12)
    run = stlc.train("spec.stl", out="by_instance", env=plants.Rover(speed=0.5), **args)
    assert run.info()["env_id"] == f"python:a {module}.Rover instance" and run.step == 24
    with pytest.raises(UsageError, match="given from Python"):
        from stlc.training.evaluate import evaluate_run
        evaluate_run(run.folder)
    run.policy().make_env(plants.Rover(speed=0.5)).reset(seed=0)   # the plant given again
    run = stlc.train("spec.stl", out="by_callable", env=lambda: plants.Rover(speed=0.5), **args)
    assert run.info()["env_id"].startswith("python:") and run.step == 24
    from stlc.training.envs import env_factory

    assert env_factory(plants.Rover).env_id == f"{module}:Rover"
    with pytest.raises(UsageError, match="env must be"):
        env_factory(3)
