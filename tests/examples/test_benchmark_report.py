"""examples/benchmark/report.py (issue 30, deliverable 2): the tables' numbers on a synthetic results tree,
checked against values worked out by hand, and ``--readme`` rewriting only between its markers."""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

from stlc.training.run_dir import ProgressLog
from tests.examples.example_scripts import load_example

report = load_example("examples/benchmark/report.py")

# task → method → seed → [(step, success_rate, wall_time_s)]; both tasks' budgets are set to 40k here
# (the tasks.toml ones change as the benchmark is resized: the numbers below are worked out for 40k)
TREE = {
    "rover_reach_avoid": {
        "default": {0: [(10_000, 0.2, 60), (20_000, 0.5, 120), (30_000, 0.9, 180), (40_000, 1.0, 240)],
                    1: [(10_000, 0.0, 90), (20_000, 0.3, 180), (30_000, 0.6, 270), (40_000, 0.8, 360)]},
        "sb3_taud": {0: [(10_000, 0.1, 100), (20_000, 0.9, 200)],                       # unfinished
                     1: [(10_000, 0.0, 50), (20_000, 0.1, 100), (30_000, 0.5, 150), (40_000, 0.9, 200)]},
    },
    "cartpole_settling": {   # evaluations off the quarter marks: 25 % (10k) has none, 50 % takes 15k
        "default": {0: [(15_000, 0.4, 30), (30_000, 0.7, 60), (40_000, 0.96, 80)],
                    1: [(15_000, 0.2, 45), (30_000, 0.9, 90), (40_000, 1.0, 120)]},
        "paper": {0: [(40_000, 0.0, 50)], 1: [(40_000, 0.0, 55)]},
    },
}


BUDGET = 40_000


@pytest.fixture(autouse=True)
def budgets_of_40k(monkeypatch: pytest.MonkeyPatch) -> None:
    tasks = report.load_tasks()
    monkeypatch.setattr(report, "load_tasks", lambda *a: [dataclasses.replace(t, steps=BUDGET) for t in tasks])


@pytest.fixture()
def results(tmp_path: Path) -> Path:
    root = tmp_path / "results"
    for task, methods in TREE.items():
        for method, seeds in methods.items():
            for seed, evals in seeds.items():
                trial = root / task / method / f"seed{seed}"
                trial.mkdir(parents=True)
                ProgressLog(trial / "progress.csv").append(
                    {"step": step, "seed": seed, "success_rate": success, "wall_time_s": float(wall),
                     "return_mean": 0.0, "steps_per_s": 100.0} for step, success, wall in evals)
    return root


def summaries(root: Path, task: str) -> dict[str, Any]:
    budget = next(t.steps for t in report.load_tasks() if t.name == task)
    assert budget == BUDGET
    return {m: report.summarise(m, seeds, budget) for m, seeds in report.load_results(root)[task].items()}


def test_the_numbers_match_the_hand_computed_ones(results: Path) -> None:
    rover = summaries(results, "rover_reach_avoid")
    d, b = rover["default"], rover["sb3_taud"]
    assert [round(s[0], 4) for s in d.success] == [0.1, 0.4, 0.75, 0.9]
    assert d.success[3][1:] == pytest.approx((0.8, 1.0, 2))      # 2 seeds: the interval is min..max
    assert (d.finished, d.seeds, d.worst, d.steps_to_target, d.minutes_to_target, d.never) == (
        2, 2, (0.8, 1), 30_000, pytest.approx(3.0), 1)
    assert [None if s is None else (round(s[0], 4), s[3]) for s in b.success] == [
        (0.05, 2), (0.5, 2), (0.5, 1), (0.9, 1)]                   # the unfinished seed drops out after 20k
    assert (b.finished, b.worst, b.steps_to_target, b.minutes_to_target, b.never) == (
        1, (0.9, 1), 30_000, pytest.approx(200 / 60), 0)

    cart = summaries(results, "cartpole_settling")
    d, p = cart["default"], cart["paper"]
    assert d.success[0] is None and [round(s[0], 4) for s in d.success[1:]] == [0.3, 0.8, 0.98]
    assert (d.worst, d.steps_to_target, d.minutes_to_target, d.never) == (
        (0.96, 0), 35_000, pytest.approx(85 / 60), 0)
    assert p.success[:3] == (None, None, None) and p.success[3] == pytest.approx((0.0, 0.0, 0.0, 2))
    assert (p.steps_to_target, p.minutes_to_target, p.never) == (None, None, 2)


def test_the_tables_and_what_is_missing(results: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = report.main([str(results)])
    assert text in capsys.readouterr().out
    assert "| `default` | 2/2 | 0.10 [0.00, 0.20] | 0.40 [0.30, 0.50] | 0.75 [0.60, 0.90] | 0.90 [0.80, 1.00] " \
           "| 0.80 (seed 1) | 30,000 | 3.0 | 1/2 |" in text
    assert "| `sb3_taud` | 1/2 | 0.05 [0.00, 0.10] | 0.50 [0.10, 0.90] | 0.50 [0.50, 0.50] (n=1) " \
           "| 0.90 [0.90, 0.90] (n=1) | 0.90 (seed 1) | 30,000 | 3.3 | 0/2 |" in text
    assert "| `paper` | 2/2 | – | – | – | 0.00 [0.00, 0.00] | 0.00 (seed 0) | – | – | 2/2 |" in text
    assert "No results for `paper`, `tau_mdp`, `sb3_delayed`." in text       # the rover's absent methods
    assert "No results for `tau_mdp`, `sb3_taud`, `sb3_delayed`." in text   # the cart-pole's
    absent = [line for line in text.splitlines() if line.startswith("No results for the tasks")]
    assert len(absent) == 1 and "`robot_paper`" in absent[0] and "`rover_reach_avoid`" not in absent[0]


def test_readme_rewrites_only_between_the_markers(results: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    readme = tmp_path / "bench" / "README.md"
    readme.parent.mkdir()
    before, after = "# title\n\nabove\n<!-- report:start -->", "<!-- report:end -->\nbelow\n"
    readme.write_text(before + "\nold table\n" + after, encoding="utf-8")
    monkeypatch.setattr(report, "README", readme)
    text = report.main([str(results), "--readme"])
    written = readme.read_text(encoding="utf-8")
    assert written == before + "\n" + text + "\n" + after and "old table" not in written
    assert sorted(p.name for p in (readme.parent / "figures").iterdir()) == [
        "cartpole_settling.png", "rover_reach_avoid.png"]
    assert "![rover_reach_avoid](figures/rover_reach_avoid.png)" in text
