"""``stlc sweep --report``: the table from fixture progress files equals one computed by hand."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from stlc.cli.main import main
from stlc.sweep.report import bootstrap_ci, read_reference, read_sweep, write_report
from stlc.training.run_dir import PROGRESS_COLUMNS

# seed → [(step, success, return, steps/s, wall)]
FIXTURE = {
    "fast": {0: [(100_000, 0.2, -50.0, 300, 400.0), (200_000, 0.9, -10.0, 310, 800.0)],
             1: [(100_000, 0.4, -40.0, 320, 380.0), (200_000, 0.5, -20.0, 330, 790.0)]},
    "slow": {0: [(100_000, 0.0, -99.0, 100, 1000.0), (200_000, 0.1, -90.0, 100, 2000.0)],
             3: [(100_000, 0.0, -98.0, 120, 900.0)]},   # seed 3 has not reached 200k yet
}


def make_sweep(folder: Path) -> Path:
    for variant, seeds in FIXTURE.items():
        for seed, rows in seeds.items():
            trial = folder / "group" / variant / f"seed{seed}"
            trial.mkdir(parents=True)
            (trial / "run.json").write_text(json.dumps({"seeds": [seed]}))
            (trial / "config.toml").write_text("[train]\nsteps = 200000\n")
            with open(trial / "progress.csv", "w", newline="") as fh:
                w = csv.DictWriter(fh, PROGRESS_COLUMNS)
                w.writeheader()
                for step, s, r, rate, wall in rows:
                    w.writerow({"step": step, "seed": seed, "success_rate": s, "return_mean": r,
                                "steps_per_s": rate, "wall_time_s": wall})
    return folder


def test_the_table_matches_a_hand_computed_one(tmp_path: Path) -> None:
    md = write_report(make_sweep(tmp_path))
    lines = md.splitlines()
    assert lines[0] == ("| variant | seeds | 100k | 200k | best mean | final (mean ± std) | "
                        "worst seed (final) | env-steps/s (per trial) | wall time (per trial) |")
    # fast: 100k mean (0.2+0.4)/2 = 0.30, std 0.10; 200k mean 0.70, std 0.20; best 0.700 @ 200k;
    # worst at the final step: seed 1 (0.5); steps/s: medians 305, 325 → 315; wall (800+790)/2 s
    assert lines[2] == ("| group/fast | 2/2 | 0.30 ± 0.10 | 0.70 ± 0.20 | 0.700 @ 200k | "
                        "0.70 ± 0.20 @ 200k | 0.50 (seed 1) | 315 | 13.2 min |")
    # slow: seed 3 stops at 100k → 200k over one seed, the final step every seed has is 100k
    assert lines[3] == ("| group/slow | 1/2 | 0.00 ± 0.00 | 0.10 ± 0.00 (n=1) | 0.000 @ 100k | "
                        "0.00 ± 0.00 @ 100k | 0.00 (seed 0) | 110 | 24.2 min |")  # (2000 + 900) / 2 s
    assert (tmp_path / "report.png").read_bytes()[:4] == b"\x89PNG"
    with open(tmp_path / "report.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["variant"] for r in rows] == ["group/fast", "group/slow"]
    assert float(rows[0]["200k_std"]) == pytest.approx(0.2)
    assert float(rows[1]["200k_n"]) == 1


def test_references_sit_beside_the_variant_they_name(tmp_path: Path) -> None:
    ref = tmp_path / "ref"
    ref.mkdir()
    for seed, values in {0: [0.0, 0.5, 1.0], 1: [0.0, 0.3, 0.6]}.items():
        for kind in ("success", "returns"):
            with open(ref / f"{kind}{seed}.csv", "w") as fh:
                fh.write(",0\n" + "".join(f"{i},{v}\n" for i, v in enumerate(values)))
    curves = read_reference("group/fast", ref)
    assert curves.steps.tolist() == [0, 10_000, 20_000]
    assert curves.success[:, 2].tolist() == [1.0, 0.6]
    make_sweep(tmp_path / "sw")
    md = write_report(tmp_path / "sw", [("group/fast", ref)])
    names = [line.split("|")[1].strip() for line in md.splitlines()[2:]]
    assert names == ["group/fast", "group/fast (reference)", "group/slow"]
    ref_row = md.splitlines()[3]
    assert "0.800 @ 20k" in ref_row and "0.80 ± 0.20 @ 20k" in ref_row and "0.60 (seed 1)" in ref_row


def test_cli_report_and_its_mistakes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    make_sweep(tmp_path / "sw")
    assert main(["sweep", "--report", str(tmp_path / "sw")]) == 0
    assert "group/fast" in capsys.readouterr().out
    assert main(["sweep", "--report", str(tmp_path / "nothing")]) == 2
    assert main(["sweep", "--report", str(tmp_path / "sw"), "--reference", "x"]) == 2
    assert "NAME=FOLDER" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["sweep", "--report", str(tmp_path / "empty")]) == 2
    assert "no trials found" in capsys.readouterr().err



@pytest.mark.parametrize("text, message", [
    ('{"seeds": [0], "cpu":', "is not valid JSON"),                # a copy cut short
    ("[0]", "is not an stlc run record (a JSON object), it holds a list"),
    ('{"steps": 3}', 'no list of seeds in it ("seeds")'),        # a plain run folder's run.json
])
def test_a_broken_run_json_is_named_not_a_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                    text: str, message: str) -> None:
    sweep = make_sweep(tmp_path / "sw")
    trial = sweep / "group" / "odd" / ("seed0" if "cpu" in text or text == "[0]" else "run")
    trial.mkdir(parents=True)
    (trial / "run.json").write_text(text)
    assert main(["sweep", "--report", str(sweep)]) == 2
    err = capsys.readouterr().err
    assert str(trial / "run.json") in err and message in err and "Traceback" not in err

def test_read_sweep_groups_by_variant_path(tmp_path: Path) -> None:
    curves = read_sweep(make_sweep(tmp_path))
    assert [(c.name, c.seeds) for c in curves] == [("group/fast", [0, 1]), ("group/slow", [0, 3])]
    assert np.isnan(curves[1].success[1, 1])


def _plain_bootstrap(values: list[float], samples: int, seed: int) -> tuple[float, float]:
    """The textbook percentile bootstrap, one resample at a time, on the same draws: the seed's
    table of resampled indices (what ``Generator.choice`` with replacement draws), each row's
    mean, sorted, and the 2.5/97.5 percentiles by linear interpolation between order statistics."""
    table = np.random.default_rng(seed).integers(0, len(values), size=(samples, len(values)))
    means = sorted(sum(values[i] for i in row) / len(values) for row in table.tolist())

    def percentile(q: float) -> float:
        h = (len(means) - 1) * q
        below = int(h)
        above = min(below + 1, len(means) - 1)
        return means[below] + (h - below) * (means[above] - means[below])

    return percentile(0.025), percentile(0.975)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=1, max_size=15))
@example([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0])     # ties: once failed a tolerance against another seed
def test_bootstrap_interval_brackets_the_mean_and_matches_the_textbook(values: list[float]) -> None:
    lo, hi = bootstrap_ci(np.array(values), samples=4000, seed=1)
    mean = float(np.mean(values))
    assert min(values) - 1e-12 <= lo <= mean + 1e-12 and mean - 1e-12 <= hi <= max(values) + 1e-12
    # same draws, so the same interval (an independent seed's could differ by a whole atom of the
    # resampled means' distribution when the data have ties, e.g. 0/1 success rates)
    assert (lo, hi) == pytest.approx(_plain_bootstrap(values, 4000, 1), abs=1e-9)


def test_a_seed_without_evaluations_does_not_shrink_best_and_final(tmp_path: Path) -> None:
    """Seeds [[.2, .9], [.2, –], [–, –]]: best and final over the two seeds that evaluated."""
    make_sweep(tmp_path)
    extra = tmp_path / "group" / "fast" / "seed9"
    extra.mkdir()
    (extra / "run.json").write_text(json.dumps({"seeds": [9]}))
    lines = write_report(tmp_path).splitlines()
    fast = lines[2]
    assert "| 2/3 |" in fast and "| 0.700 @ 200k (n=2) |" in fast
    assert "| 0.70 ± 0.20 @ 200k (n=2) |" in fast and "| 0.50 (seed 1) |" in fast


def test_a_plain_run_folder_with_several_seeds_keeps_them_apart(tmp_path: Path) -> None:
    run = tmp_path / "batched"
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"seeds": [0, 1]}))
    (run / "config.toml").write_text("[train]\nsteps = 100\n")
    with open(run / "progress.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, PROGRESS_COLUMNS)
        w.writeheader()
        w.writerow({"step": 100, "seed": 0, "success_rate": 0.2, "return_mean": -1})
        w.writerow({"step": 100, "seed": 1, "success_rate": 0.6, "return_mean": -1})
    (c,) = read_sweep(tmp_path)
    assert c.seeds == [0, 1] and c.success[:, 0].tolist() == [0.2, 0.6]
