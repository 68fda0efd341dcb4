"""examples/minutes/report.py (issue 32, deliverable 1): minutes and steps to the first success ≥ 0.95,
the worst seed, what held after it, on a synthetic sweep folder worked out by hand; ``--readme``
rewrites only between its markers."""
from __future__ import annotations

from pathlib import Path

import pytest

from stlc.training.run_dir import ProgressLog
from tests.examples.example_scripts import load_example

report = load_example("examples/minutes/report.py")

# variant → seed → [(step, success_rate, wall_time_s)]
TREE = {
    "default": {100: [(5_000, 0.1, 30), (10_000, 0.96, 60), (15_000, 0.85, 90), (20_000, 1.0, 120)],
                101: [(5_000, 0.0, 60), (10_000, 0.5, 120), (15_000, 0.95, 180), (20_000, 0.97, 240)]},
    "hidden128": {100: [(5_000, 0.2, 15), (10_000, 0.3, 30)],
                  101: [(5_000, 0.99, 20), (10_000, 0.99, 40)]},
}


@pytest.fixture()
def results(tmp_path: Path) -> Path:
    root = tmp_path / "sweep"
    for variant, seeds in TREE.items():
        for seed, evals in seeds.items():
            trial = root / variant / f"seed{seed}"
            trial.mkdir(parents=True)
            ProgressLog(trial / "progress.csv").append(
                [{"step": step, "seed": seed, "success_rate": success, "wall_time_s": float(wall),
                  "return_mean": 0.0, "steps_per_s": 1.0} for step, success, wall in evals])
            (trial / "run.json").write_text(f'{{"cpu": "Test CPU", "peak_rss_mib": {300 + seed}}}', encoding="utf-8")
    return root


def test_the_numbers_match_the_hand_computed_ones(results: Path) -> None:
    loaded = report.load(results)
    default = report.row("default", loaded["default"])
    # minutes to ≥ 0.95: seed 100 at 60 s, seed 101 at 180 s → median 2.0, worst 3.0
    # after the first success seed 100 dips to 0.85, seed 101 stays ≥ 0.97; steps/s: 20k / 120 s, 20k / 240 s
    assert default == ["`default`", "2", "2.0 [3.0]", "12 [15]", "0", "0.85", "0.98 [0.97] @ 20k", "125", "401"]
    hidden = report.row("hidden128", loaded["hidden128"])
    # seed 100 never gets there: no worst time can be quoted; seed 101 has one later evaluation (0.99)
    assert hidden == ["`hidden128`", "2", "0.3 [never]", "5 [never]", "1", "0.99", "0.65 [0.30] @ 10k", "292", "401"]


def test_readme_rewrites_only_between_the_markers(results: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    readme = tmp_path / "minutes" / "README.md"
    readme.parent.mkdir()
    before, after = "# title\n<!-- report:start -->", "<!-- report:end -->\nbelow\n"
    readme.write_text(before + "\nold\n" + after, encoding="utf-8")
    monkeypatch.setattr(report, "README", readme)
    monkeypatch.setattr(report, "HERE", readme.parent)
    text = report.main([str(results), "--readme"])
    assert readme.read_text(encoding="utf-8") == before + "\n" + text + "\n" + after
    assert (readme.parent / "figures" / "minutes.png").is_file() and "CPU: Test CPU" in text


def test_an_empty_folder_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        report.main([str(tmp_path)])
    assert "no trials with an evaluation" in capsys.readouterr().err
