"""``stlc train`` / ``eval`` / ``plot`` on a shrunken robot spec: error paths and a tiny run.

Every user mistake exits 2 with one message and no traceback (BAD-INPUTS.md 19-24).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stlc.cli.main import main
from stlc.training import checkpoint
from tests.short_spec import SHORT_ROBOT_SPEC

ROOT = Path(__file__).resolve().parents[2]

# the paper's spec shrunk (T = 12): visit both regions within every 3-step window
SMALL = SHORT_ROBOT_SPEC
TINY = ["--steps", "24", "--d-sc", "1", "--d-ca", "1", "--d-sc-max", "1", "--d-ca-max", "1",
        "--set", "hidden=32", "--set", "batch_size=8", "--set", "eval_episodes=3",
        "--set", "checkpoint_every=12", "--set", "threads=1", "--eval-every", "12",
        "--progress", "none"]


def stlc(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str]:
    rc = main([str(a) for a in args])
    captured = capsys.readouterr()
    err = captured.err + captured.out
    assert "Traceback" not in err
    return rc, err


@pytest.fixture
def spec(tmp_path: Path) -> Path:
    path = tmp_path / "small.stl"
    path.write_text(SMALL)
    return path


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One tiny run shared by the read-only tests (24 steps, 2 episodes)."""
    base = tmp_path_factory.mktemp("trained")
    (base / "small.stl").write_text(SMALL)
    assert main(["train", str(base / "small.stl"), "--out", str(base / "run"), *TINY]) == 0
    return base / "run"


def test_missing_spec(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    rc, err = stlc(capsys, "train", tmp_path / "nope.stl", "--out", tmp_path / "r")
    assert rc == 2 and "spec file" in err and "not found" in err
    assert not (tmp_path / "r").exists()


def test_spec_outside_the_fragment(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "until.stl"
    path.write_text("signal x, y, theta\nspec (x <= 1) U[0,600] (y >= 2)\n")   # unrolls past M = 512
    rc, err = stlc(capsys, "train", path, "--out", tmp_path / "r")
    assert rc == 2 and "until.stl:2" in err and "fragment" in err


def test_bad_config_key(capsys: pytest.CaptureFixture[str], spec: Path, tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[train]\nhiden = 32\n")
    rc, err = stlc(capsys, "train", spec, "--config", cfg, "--out", tmp_path / "r")
    assert rc == 2 and "unknown key 'hiden'" in err
    rc, err = stlc(capsys, "train", spec, "--set", "gamma=2", "--out", tmp_path / "r")
    assert rc == 2 and "gamma must be in [0, 1)" in err
    rc, err = stlc(capsys, "train", spec, "--set", "buffer_size=10", "--out", tmp_path / "r")
    assert rc == 2 and "batch_size = 64 exceeds buffer_size = 10" in err


def test_existing_folder(capsys: pytest.CaptureFixture[str], spec: Path, tmp_path: Path) -> None:
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "notes.txt").write_text("mine")
    rc, err = stlc(capsys, "train", spec, "--out", tmp_path / "r")
    assert rc == 2 and "already exists; pass --resume" in err
    rc, err = stlc(capsys, "train", spec, "--out", tmp_path / "r", "--overwrite")
    assert rc == 2 and "not an stlc run folder" in err
    assert (tmp_path / "r" / "notes.txt").exists()


def test_train_writes_the_run_folder(trained: Path) -> None:
    names = sorted(p.name for p in trained.iterdir())
    assert names == ["checkpoints", "config.toml", "progress.csv", "run.json", "spec.stl"]
    assert [p.name for p in checkpoint.list_steps(trained)] == ["ckpt_12", "ckpt_24"]
    assert "hidden = 32" in (trained / "config.toml").read_text()


def test_a_run_folder_is_portable(capsys: pytest.CaptureFixture[str], trained: Path,
                                  tmp_path: Path) -> None:
    """The run keeps its spec; run.json names no absolute path; a moved folder evaluates."""
    import json

    spec = trained.parent / "small.stl"
    info = json.loads((trained / "run.json").read_text())
    assert info["spec_path"] == "spec.stl"
    assert (trained / "spec.stl").read_text() == spec.read_text()
    for key, value in info.items():
        if key not in ("command", "resumed_by"):  # the command is the user's own text
            assert str(trained.parent) not in json.dumps(value), key
    moved = _copy(trained, tmp_path / "elsewhere" / "run")
    spec.rename(spec.with_suffix(".gone"))  # the original spec is no longer there
    try:
        rc, out = stlc(capsys, "eval", moved, "--episodes", "2", "--out-dir", tmp_path / "ev")
    finally:
        spec.with_suffix(".gone").rename(spec)
    assert rc == 0, out


def test_the_thread_choice_is_recorded(trained: Path) -> None:
    import json

    assert json.loads((trained / "run.json").read_text())["threads"] == {"threads": 1, "how": "config"}


def test_eval_and_plot(capsys: pytest.CaptureFixture[str], trained: Path, tmp_path: Path) -> None:
    rc, out = stlc(capsys, "eval", trained, "--episodes", "4", "--out-dir", tmp_path / "ev")
    assert rc == 0 and "success rate" in out and "robustness: mean" in out
    for name in ("summary.json", "robustness.png", "trajectories.png"):
        assert (tmp_path / "ev" / name).stat().st_size > 0
    import json

    summary = json.loads((tmp_path / "ev" / "summary.json").read_text())
    failed = round((1 - summary["success_rate"]) * 4 * len(summary["per_seed"]))
    assert summary["failures"]["failed"] == failed          # every failing episode explained
    assert (f"why {failed} episode(s) failed" in out) == (failed > 0)
    rc, _ = stlc(capsys, "eval", trained, "--checkpoint", "best", "--out-dir", tmp_path / "ev2")
    assert rc == 0
    rc, err = stlc(capsys, "eval", trained, "--checkpoint", "13")
    assert rc == 2 and "available steps: 12, 24" in err
    rc, _ = stlc(capsys, "plot", trained, trained, "--label", "a", "--label", "b",
                 "--out", tmp_path / "fig.png")
    assert rc == 0 and (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"



def test_eval_s_mistakes_are_named_before_the_evaluation(capsys: pytest.CaptureFixture[str],
                                                        trained: Path, tmp_path: Path) -> None:
    spec_file = trained.parent / "small.stl"
    for args, message in (
            (("eval", spec_file), f"{spec_file} is a file, not a run folder"),
            (("eval", trained, "--paths", "-1"), "--paths must be ≥ 0"),
            (("eval", trained, "--seed", "9"), "--seed 9: the run's seeds are [0]"),
            (("eval", trained, "--gif", tmp_path / "a.gif", "--episode", "3"),
             "--episode 3: the evaluation runs episodes 0..2")):
        rc, err = stlc(capsys, *args)
        assert rc == 2 and message in err, err
    rc, _ = stlc(capsys, "eval", trained, "--paths", "0", "--out-dir", tmp_path / "ev")
    assert rc == 0 and (tmp_path / "ev" / "robustness.png").exists()
    assert not (tmp_path / "ev" / "trajectories.png").exists()


def test_a_flag_and_set_that_disagree_are_refused(capsys: pytest.CaptureFixture[str], spec: Path,
                                                  tmp_path: Path) -> None:
    for args, message in ((("--steps", "300", "--set", "steps=100000"),
                           "--set steps=100000 and --steps 300 disagree"),
                          (("--no-preprocess", "--set", "preprocess=true"),
                           "--set preprocess=true and --no-preprocess disagree"),
                          (("--d-sc", "2", "--set", "d-sc=3"), "--set d-sc=3 and --d-sc 2 disagree"),
                          (("--preset", "paper", "--set", "preset=authors"),
                           "--set preset=authors and --preset paper disagree")):
        rc, err = stlc(capsys, "train", spec, "--out", tmp_path / "r", *args)
        assert rc == 2 and message in err, err
        assert not (tmp_path / "r").exists()

def _copy(run: Path, dest: Path) -> Path:
    import shutil

    shutil.copytree(run, dest)
    return dest


def test_corrupt_checkpoint_is_refused(capsys: pytest.CaptureFixture[str], trained: Path,
                                       tmp_path: Path) -> None:
    run = _copy(trained, tmp_path / "run")
    weights = run / "checkpoints" / "ckpt_24" / "weights.safetensors"
    data = weights.read_bytes()   # flip the last 8 bytes (zeros may already be there: untouched Adam moments)
    weights.write_bytes(data[:-8] + bytes(b ^ 0xFF for b in data[-8:]))
    for args in (("train", "--resume", run, "--steps", "36"), ("eval", run)):
        rc, err = stlc(capsys, *args)
        assert rc == 2, err
        assert "ckpt_24 is corrupt (weights.safetensors: sha256 mismatch); last good is ckpt_12" in err



def test_a_config_toml_that_no_longer_describes_the_checkpoint_is_refused(
        capsys: pytest.CaptureFixture[str], trained: Path, tmp_path: Path) -> None:
    """A line lost from config.toml reads as the paper's value: eval built another agent (a bare
    "SAC state does not match") and export wrote a controller with the wrong flags, silently."""
    run = _copy(trained, tmp_path / "run")
    config = run / "config.toml"
    lines = config.read_text().splitlines(keepends=True)
    dropped = next(line for line in lines if line.startswith("actor_average"))
    config.write_text("".join(line for line in lines if line != dropped))
    for args in (("eval", run), ("export", run, "-o", tmp_path / "ctrl.py")):
        rc, err = stlc(capsys, *args)
        assert rc == 2, err
        assert f"{config} does not describe" in err      # ckpt_24 for eval, best for export
        assert "actor_average:" in err and "config.toml 0.0" in err
    assert not (tmp_path / "ctrl.py").exists()

def test_mismatched_checkpoint_is_refused(capsys: pytest.CaptureFixture[str], trained: Path,
                                          tmp_path: Path) -> None:
    run = _copy(trained, tmp_path / "run")
    rc, err = stlc(capsys, "train", "--resume", run, "--set", "hidden=64")
    assert rc == 2 and "hidden: ckpt_24 has 32, now 64" in err
    other = tmp_path / "other.stl"
    other.write_text(SMALL.replace("1.25 <= y", "1.5 <= y"))
    rc, err = stlc(capsys, "train", other, "--resume", run)
    assert rc == 2 and f"{other} is not the spec {run} was trained on" in err and "and no spec" in err
    fewer = tmp_path / "fewer.stl"           # another signal count: still named as another spec,
    fewer.write_text("signal x, y\nspec G[0,12] (F[0,2] x >= 1)\n")   # not as an env that does not fit
    rc, err = stlc(capsys, "train", fewer, "--resume", run)
    assert rc == 2 and f"{fewer} is not the spec" in err and "--env" not in err
    rc, err = stlc(capsys, "eval", run, "--spec", other)
    assert rc == 2 and f"{other} is not the spec {run} was trained on" in err


def test_resume_continues(capsys: pytest.CaptureFixture[str], trained: Path, tmp_path: Path) -> None:
    run = _copy(trained, tmp_path / "run")
    rc, err = stlc(capsys, "train", "--resume", run, "--steps", "36")
    assert rc == 0, err
    assert "resuming" in err and checkpoint.load_latest(run).step == 36  # type: ignore[union-attr]


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl_c", "sigterm"])
def test_ctrl_c_or_sigterm_saves_and_prints_the_resume_command(tmp_path: Path, stop: int) -> None:
    """SIGTERM is what kill, a scheduler or a container's stop sends first: it saves as Ctrl-C does."""
    (tmp_path / "small.stl").write_text(SMALL)
    out = tmp_path / "run"
    args = [*TINY, "--steps", "100000", "--progress", "log"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "stlc.cli.main", "train",
                             str(tmp_path / "small.stl"), "--out", str(out), *args],
                            stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stderr is not None
    deadline = time.time() + 90
    while time.time() < deadline and not (out / "progress.csv").exists():
        time.sleep(0.1)
    proc.send_signal(stop)
    _, err = proc.communicate(timeout=90)
    assert proc.returncode == 128 + stop, err          # 130 for Ctrl-C, 143 for SIGTERM
    assert f"resume with: stlc train --resume {out}" in err and "Traceback" not in err
    assert checkpoint.load_latest(out) is not None


def test_tensorboard_logs_each_evaluation(capsys: pytest.CaptureFixture[str], spec: Path,
                                          tmp_path: Path) -> None:
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    rc, _ = stlc(capsys, "train", spec, "--out", tmp_path / "tb", "--tensorboard", *TINY)
    assert rc == 0
    events = EventAccumulator(str(tmp_path / "tb" / "tensorboard"))
    events.Reload()
    steps = [e.step for e in events.Scalars("success_rate/mean")]
    assert steps == [12, 24]
    assert "critic_loss/seed_0" in events.Tags()["scalars"]


def test_tensorboard_missing_package_is_a_clean_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    from stlc.errors import UsageError
    from stlc.training.reporting import open_tensorboard

    real_import = builtins.__import__

    def no_tensorboard(name: str, *args: object, **kwargs: object) -> object:
        if name == "torch.utils.tensorboard":
            raise ModuleNotFoundError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tensorboard)
    with pytest.raises(UsageError, match="stlc\\[tensorboard\\]"):
        open_tensorboard(Path("unused"))


def test_config_toml_keeps_the_env_options_each_plant_got(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The robot's own wrap_angle lands in its config.toml; Pendulum-v1 gets none of it; each run
    says how its observations are scaled."""
    from stlc.training.run_dir import read_config, read_run_json

    rc, err = stlc(capsys, "train", ROOT / "specs" / "pendulum_swing_up.stl", "--env", "Pendulum-v1",
                   "--out", tmp_path / "p", *TINY, "--progress", "log")
    assert rc == 0, err
    assert dict(read_config(tmp_path / "p").env_options) == {}
    assert "observations scaled as (x − shift)/scale" in err and "the observation box" in err
    assert read_run_json(tmp_path / "p")["obs_scale"] == [[0.0, 0.0, 0.0], [1.0, 1.0, 8.0]]
    (tmp_path / "small.stl").write_text(SMALL)
    rc, err = stlc(capsys, "train", tmp_path / "small.stl", "--out", tmp_path / "r", *TINY, "--progress", "log")
    assert rc == 0 and "declared by the plant" in err
    assert dict(read_config(tmp_path / "r").env_options) == {"wrap_angle": True}
    assert read_run_json(tmp_path / "r")["obs_scale"] == [[2.5, 2.5, 0.0], 1.0]
