"""The training loop's bookkeeping on a toy env and agent: progress.csv, resume, NaN stop."""
from __future__ import annotations

import csv
import functools
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from stlc.config import TrainConfig
from stlc.errors import UsageError
from stlc.training import checkpoint
from stlc.training.control import NonFiniteError, StopFlag
from stlc.training.loop import train
from stlc.training.run_dir import PROGRESS_COLUMNS
from tests.paper_config import paper_config

from test_loop_fakes import BandEnv, FakeAgent

CFG = paper_config(steps=60, hidden=32, buffer_size=200, batch_size=8, learning_starts=20,
                  eval_every=20, eval_episodes=5, checkpoint_every=20, keep_checkpoints=2,
                  threads=1)


def run(out: Path, cfg: TrainConfig = CFG, **kw):  # type: ignore[no-untyped-def]
    kw.setdefault("make_agent", FakeAgent)
    kw.setdefault("progress", "none")
    return train(BandEnv, None, cfg, out, **kw)


def test_progress_csv_has_the_documented_columns(tmp_path: Path) -> None:
    result = run(tmp_path / "r", seeds=[3, 5])
    assert result.status == "done" and result.step == 60
    with open(tmp_path / "r" / "progress.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == PROGRESS_COLUMNS
    assert [(int(r["step"]), int(r["seed"])) for r in rows] == \
        [(s, k) for s in (20, 40, 60) for k in (3, 5)]
    assert all(0.0 <= float(r["success_rate"]) <= 1.0 for r in rows)
    assert rows[0]["critic_loss"] != "" and float(rows[-1]["steps_per_s"]) > 0
    run_json = json.loads((tmp_path / "r" / "run.json").read_text())
    assert run_json["seeds"] == [3, 5] and run_json["obs_dim"] == 2
    assert (tmp_path / "r" / "config.toml").read_text().startswith("[train]")
    resource = pytest.importorskip("resource")
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024     # this test process, KiB → MiB
    assert 10 < run_json["peak_rss_mib"] <= own + 1                     # the run's process is this one


def test_checkpoints_are_pruned_and_best_is_kept(tmp_path: Path) -> None:
    run(tmp_path / "r")
    names = sorted(p.name for p in (tmp_path / "r" / "checkpoints").iterdir())
    assert names == ["best", "ckpt_40", "ckpt_60"]
    ck = checkpoint.load(tmp_path / "r" / "checkpoints" / "ckpt_60")
    assert ck.step == 60 and ck.buffer is not None and ck.meta["episode_boundary"]
    assert checkpoint.load(tmp_path / "r" / "checkpoints" / "best").buffer is None


def test_evaluation_is_the_same_at_every_evaluation(tmp_path: Path) -> None:
    """learning_starts > steps: the policy never changes, so every evaluation agrees."""
    run(tmp_path / "r", CFG.replace(learning_starts=1000))
    with open(tmp_path / "r" / "progress.csv") as fh:
        returns = {r["return_mean"] for r in csv.DictReader(fh)}
    assert len(returns) == 1


def _final_weights(out: Path) -> dict[str, torch.Tensor]:
    return checkpoint.load(checkpoint.list_steps(out)[-1]).weights


def _progress_fields(out: Path) -> list[list[str]]:
    """progress.csv's rows but for wall time and speed, which differ between runs."""
    with open(out / "progress.csv") as fh:
        return [r[:8] for r in csv.reader(fh)]


def test_resume_matches_an_uninterrupted_run(tmp_path: Path) -> None:
    run(tmp_path / "full", CFG.replace(steps=80), seeds=[0, 1])
    run(tmp_path / "half", CFG.replace(steps=40), seeds=[0, 1])
    run(tmp_path / "half", CFG.replace(steps=80), seeds=[0, 1], resume=True)
    full, half = _final_weights(tmp_path / "full"), _final_weights(tmp_path / "half")
    assert full.keys() == half.keys()
    for key in full:
        assert torch.equal(full[key], half[key]), key
    assert _progress_fields(tmp_path / "full") == _progress_fields(tmp_path / "half")



@pytest.mark.parametrize("cut", ["mid_number", "field_count", "garbage"])
def test_a_torn_progress_csv_resumes_with_the_file_kept(tmp_path: Path, cut: str,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """A crash mid-append leaves a last line cut inside a number ("0.170352" as "0.1": the field
    count alone cannot tell); a hand edit leaves a line with too few fields or a word.  The resumed
    run drops such a line, never reads it as data, and keeps the file as it was beside it."""
    run(tmp_path / "full", CFG.replace(steps=80), seeds=[0])
    run(tmp_path / "half", CFG.replace(steps=40), seeds=[0])
    path = tmp_path / "half" / "progress.csv"
    before = path.read_text()
    lines = before.splitlines(keepends=True)
    if cut == "mid_number":
        broken = before[:-2]                                 # the last row's last digit and newline
    elif cut == "field_count":
        broken = "".join(lines[:-1]) + ",".join(lines[-1].split(",")[:5]) + "\n"
    else:
        broken = "".join(lines[:-1]) + lines[-1].replace(lines[-1].split(",")[2], "oops", 1)
    path.write_text(broken)
    run(tmp_path / "half", CFG.replace(steps=80), seeds=[0], resume=True)
    assert (tmp_path / "half" / "progress.csv.torn").read_text() == broken
    assert "progress.csv.torn" in capsys.readouterr().err
    full, half = _progress_fields(tmp_path / "full"), _progress_fields(tmp_path / "half")
    assert half == [r for r in full if r[0] != "40"]         # the torn row (step 40) is dropped


def test_a_whole_progress_csv_resumes_without_a_torn_copy(tmp_path: Path) -> None:
    run(tmp_path / "r", CFG.replace(steps=40), seeds=[0])
    run(tmp_path / "r", CFG.replace(steps=60), seeds=[0], resume=True)
    assert not (tmp_path / "r" / "progress.csv.torn").exists()


def test_a_second_tear_keeps_its_own_copy_and_readers_survive_odd_lines(tmp_path: Path) -> None:
    from stlc.training.run_dir import read_progress

    run(tmp_path / "r", CFG.replace(steps=40), seeds=[0])
    path = tmp_path / "r" / "progress.csv"
    for steps in (60, 80):
        path.write_text(path.read_text() + '1,"oops\n')       # a stray quote: the rows after it stay rows
        run(tmp_path / "r", CFG.replace(steps=steps), seeds=[0], resume=True)
    assert (tmp_path / "r" / "progress.csv.torn").exists() and (tmp_path / "r" / "progress.csv.torn2").exists()
    assert [r["step"] for r in read_progress(path)] == [20, 40, 60, 80]
    text = path.read_text()
    path.write_text(text.rstrip("\n") + "\n" + "9," * 3000 + "\0" * 200000)   # NUL bytes, a huge field
    assert [r["step"] for r in read_progress(path)] == [20, 40, 60, 80]
    path.write_text(text.rstrip("\n"))       # an editor dropped the last newline: a reader keeps the row
    assert [r["step"] for r in read_progress(path)] == [20, 40, 60, 80]


def test_resuming_a_finished_run_trains_nothing_and_leaves_its_files(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run(tmp_path / "r", CFG.replace(steps=40), seeds=[0])
    files = {name: (tmp_path / "r" / name).read_bytes() for name in ("run.json", "config.toml", "progress.csv")}
    result = run(tmp_path / "r", CFG.replace(steps=40), seeds=[0], resume=True)
    assert result.status == "done" and result.step == 40 and result.checkpoint is not None
    assert "already finished at step 40" in capsys.readouterr().err
    assert files == {name: (tmp_path / "r" / name).read_bytes() for name in files}
    with pytest.raises(UsageError, match="at step 40, beyond steps = 20"):
        run(tmp_path / "r", CFG.replace(steps=20), seeds=[0], resume=True)
    assert files == {name: (tmp_path / "r" / name).read_bytes() for name in files}

def test_a_seed_trains_the_same_alone_or_with_others(tmp_path: Path) -> None:
    run(tmp_path / "one", seeds=[1])
    run(tmp_path / "two", seeds=[0, 1])
    alone, batched = _final_weights(tmp_path / "one"), _final_weights(tmp_path / "two")
    assert torch.allclose(alone["w"][0], batched["w"][1], atol=1e-6)


def test_nan_stops_the_run_with_the_step_and_keeps_good_checkpoints(tmp_path: Path) -> None:
    cfg = CFG.replace(steps=3000, eval_every=5000, checkpoint_every=500)
    agent = functools.partial(FakeAgent, nan_at=1500)
    with pytest.raises(NonFiniteError, match=r"critic_loss .* seed 0 by step 2000.*ckpt_1500"):
        run(tmp_path / "r", cfg, make_agent=agent)
    assert [checkpoint.step_of(p) for p in checkpoint.list_steps(tmp_path / "r")] == [1000, 1500]
    checkpoint.load(tmp_path / "r" / "checkpoints" / "ckpt_1500")  # still loadable


def test_existing_folder_is_not_overwritten(tmp_path: Path) -> None:
    run(tmp_path / "r")
    with pytest.raises(UsageError, match="already exists; pass --resume"):
        run(tmp_path / "r")
    run(tmp_path / "r", overwrite=True)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "precious.txt").write_text("keep me")
    with pytest.raises(UsageError, match="not an stlc run folder"):
        run(tmp_path / "other", overwrite=True)
    assert (tmp_path / "other" / "precious.txt").exists()


def test_resume_refuses_a_changed_config_or_seeds(tmp_path: Path) -> None:
    run(tmp_path / "r", CFG.replace(steps=40))
    with pytest.raises(UsageError, match=r"hidden: ckpt_40 has 32, now 64"):
        run(tmp_path / "r", CFG.replace(hidden=64), resume=True)
    with pytest.raises(UsageError, match=r"(?s)different run.*seeds: run.json has \[0\], this run has \[1\]"):
        run(tmp_path / "r", seeds=[1], resume=True)


def test_interrupt_finishes_the_episode_then_saves(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The first Ctrl-C is simulated by raising the flag from inside the env at step 15."""
    calls = {"n": 0}

    class Interrupting(BandEnv):
        def step(self, action):  # type: ignore[no-untyped-def]
            calls["n"] += 1
            if calls["n"] == 15:  # before the first evaluation, which steps envs too
                flag.handle(2, None)
            return super().step(action)

    flag = StopFlag()
    monkeypatch.setattr("stlc.training.loop.StopFlag", lambda: flag)
    result = train(Interrupting, None, CFG, tmp_path / "r", make_agent=FakeAgent, progress="none")
    assert result.status == "interrupted" and result.step == 20  # the episode ends at 20
    assert checkpoint.step_of(result.checkpoint) == 20
    with pytest.raises(KeyboardInterrupt):
        flag.handle(2, None)  # the second one quits at once
    np.testing.assert_equal(_final_weights(tmp_path / "r")["w"].shape, (1, 2, 1))


def test_a_field_added_after_the_run_started_resumes_at_the_paper_s_value(monkeypatch) -> None:
    """A checkpoint written before a config field existed has been running at the value the field
    came in at — the paper's — whatever today's default is (here: other defaults patched in)."""
    from stlc import config
    from stlc.training.session_io import _check_config
    from tests.paper_config import other_defaults

    now = paper_config().to_dict()
    monkeypatch.setattr(config, "TrainConfig", other_defaults())
    older = {k: v for k, v in now.items() if k not in ("update_order", "alpha_loss", "env_options")}
    _check_config(older, now, "ckpt_10")  # no difference: the defaults are what it ran
    changed = {**now, "update_order": "sequential"}
    with pytest.raises(UsageError, match=r"update_order: ckpt_10 has 'joint', now 'sequential'"):
        _check_config(older, changed, "ckpt_10")


def test_a_resumed_run_keeps_the_thread_choice_of_its_start_and_train_restores_the_caller_s(
        tmp_path: Path) -> None:
    cfg = CFG.replace(threads=0)
    before = torch.get_num_threads()
    run(tmp_path / "r", cfg.replace(steps=30))
    assert torch.get_num_threads() == before
    first = json.loads((tmp_path / "r" / "run.json").read_text())["threads"]
    run(tmp_path / "r", cfg, resume=True)
    kept = json.loads((tmp_path / "r" / "run.json").read_text())["threads"]
    assert kept["threads"] == first["threads"] and "kept on resume" in kept["how"]


def test_a_resumed_run_keeps_the_larger_peak_memory_of_its_sessions(tmp_path: Path) -> None:
    pytest.importorskip("resource")
    run(tmp_path / "r", CFG.replace(steps=20), seeds=[0])
    path = tmp_path / "r" / "run.json"
    info = json.loads(path.read_text())
    path.write_text(json.dumps({**info, "peak_rss_mib": 1e6}))        # an earlier, larger session
    run(tmp_path / "r", CFG.replace(steps=40), seeds=[0], resume=True)
    assert json.loads(path.read_text())["peak_rss_mib"] == 1e6
