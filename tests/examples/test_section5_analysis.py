"""Section V's analysis (``examples/paper_section5/analyse.py``): the claim verdicts, the common
step they are judged at, the early-return measure and the beyond-the-paper pairs, on made-up
curves whose answers are known by hand; and the whole script on a folder of fake trials."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from stlc.sweep.report import Curves
from tests.examples.example_scripts import load_example

analysis = load_example("examples/paper_section5/analyse.py")


def curves(success: list[list[float]], every: int = 50_000, returns: list[list[float]] | None = None) -> Curves:
    succ = np.array(success, dtype=np.float64)
    ret = np.zeros_like(succ) if returns is None else np.array(returns, dtype=np.float64)
    steps = np.arange(1, succ.shape[1] + 1) * every
    return Curves("x", list(range(len(success))), steps, succ, ret)


@pytest.mark.parametrize("a, b, word", [
    ([1.0, 1.0, 1.0], [0.0, 0.0, 0.0], "holds"),
    ([0.0, 0.1, 0.0], [0.9, 1.0, 0.8], "reversed"),
    ([1.0, 0.0, 1.0], [0.0, 1.0, 0.0], "not resolved"),
])
def test_verdict_reads_the_interval_of_the_difference(a: list[float], b: list[float], word: str) -> None:
    text = analysis.verdict(np.array(a), np.array(b))
    assert word in text and "(n = 3 vs 3)" in text
    assert text.startswith(f"{np.mean(a) - np.mean(b):+.2f}")


def test_verdict_needs_three_seeds_a_side() -> None:
    text = analysis.verdict(np.array([1.0, 1.0]), np.array([0.0, 0.0, 0.0]))
    assert text == "+1.00 (n = 2 vs 3: too few seeds for a verdict)"


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=3, max_size=8), st.lists(st.floats(0, 1), min_size=3, max_size=8))
def test_difference_interval_brackets_the_difference(a: list[float], b: list[float]) -> None:
    d, lo, hi = analysis.difference_ci(np.array(a), np.array(b))
    assert d == pytest.approx(np.mean(a) - np.mean(b))
    # every resampled difference lies between the extreme ones
    assert min(a) - max(b) - 1e-12 <= lo <= hi <= max(a) - min(b) + 1e-12


def test_last_common_is_the_last_step_every_seed_of_both_reached() -> None:
    nan = np.nan
    a = curves([[0.0, 0.5, 1.0, 1.0], [0.0, 0.5, 1.0, nan]])
    b = curves([[0.0, 0.0, 0.0, 0.0, 0.0]])
    assert analysis.last_common(a, b) == 150_000
    assert analysis.last_common(a, curves([[nan, nan]])) is None


def test_early_return_is_the_mean_up_to_150k_and_needs_every_evaluation() -> None:
    c = curves([[0, 0, 0, 0], [0, 0, 0, 0]], returns=[[-10, -20, -30, -99], [-1, -2, -3, -99]])
    np.testing.assert_allclose(analysis.early_return(c), [-20.0, -2.0])      # 50k, 100k, 150k
    assert analysis.early_return(curves([[0, 0]], returns=[[-1, np.nan]])).size == 0


def test_overlap_of_intervals() -> None:
    assert analysis.overlap(np.array([1.0, 1.0, 1.0]), np.array([0.0, 0.0, 0.0])) == "stlc higher"
    assert analysis.overlap(np.array([0.0, 0.0]), np.array([1.0, 1.0])) == "stlc lower"
    assert analysis.overlap(np.array([0.0, 1.0]), np.array([0.5, 0.6])) == "agree"
    assert analysis.overlap(np.array([1.0]), np.array([0.0, 1.0])) == "–"


def test_beyond_pairs_table_and_difference() -> None:
    every = 100_000
    fixed = curves([[0.0, 1.0, 1.0, 1.0, 1.0, 1.0]] * 3, every)
    random = curves([[0.0, 0.0, 0.5, 0.5, 0.5, 0.5]] * 3, every)
    text = analysis.beyond_report({("authors", "proposed"): fixed, ("random_delays", "proposed"): random})
    assert "| 200k | 1.00 [1.00, 1.00] (n=3) | 0.00 [0.00, 0.00] (n=3) |" in text
    assert "fixed delays 3 + 4 − per-step random delays, success at 600k: +0.50 [+0.50, +0.50]: holds" in text
    assert ("Pendulum-v1 balancing from near-upright starts, τd-MDP + preprocessing against the τ-MDP, "
            "preset authors, d_sc = 3, d_ca = 4.** No trials yet.") in text


def write_trial(folder: Path, seed: int, success: list[float], every: int) -> None:
    folder.mkdir(parents=True)
    (folder / "run.json").write_text(json.dumps({"seeds": [seed]}))
    rows = ["step,seed,return_mean,return_std,success_rate,robustness_mean,alpha,critic_loss,"
            "actor_loss,wall_time_s,steps_per_s"]
    rows += [f"{(i + 1) * every},{seed},-1,0,{s},0,0.1,0,0,{i},300" for i, s in enumerate(success)]
    (folder / "progress.csv").write_text("\n".join(rows) + "\n")


def test_the_script_on_fake_trials_writes_both_readme_blocks(tmp_path: Path, monkeypatch) -> None:
    results = tmp_path / "results"
    for seed in range(3):
        write_trial(results / "authors/proposed" / f"seed{seed}", seed, [0.0, 1.0, 1.0], 100_000)
        write_trial(results / "authors/tau_mdp" / f"seed{seed}", seed, [0.0, 0.2, 0.1], 100_000)
        write_trial(results / "pendulum/proposed" / f"seed{seed}", seed, [0.5, 1.0, 1.0], 20_000)
        write_trial(results / "pendulum/tau_mdp" / f"seed{seed}", seed, [0.5, 0.5, 0.5], 20_000)
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- results:start -->\nSTALE\n<!-- results:end -->\nb\n"
                      "<!-- beyond:start -->\nSTALE\n<!-- beyond:end -->\nc\n")
    monkeypatch.setattr(analysis, "HERE", tmp_path)
    monkeypatch.setattr("sys.argv", ["analyse.py", str(results), "--readme", "--figures", str(tmp_path / "fig")])
    analysis.main()
    body = readme.read_text()
    assert "STALE" not in body and body.startswith("a\n") and body.endswith("c\n")
    assert "| authors | 1. τd-MDP + preprocessing beats the τ-MDP in success | +0.90 [+0.90, +0.90]: holds" in body
    assert "τd-MDP + preprocessing − τ-MDP + preprocessing, success at 60k: +0.50 [+0.50, +0.50]: holds" in body
    assert ("Per seed, success at 60k [best evaluation up to there]: τd-MDP + preprocessing: "
            "0: 1.00 [1.00], 1: 1.00 [1.00], 2: 1.00 [1.00]; τ-MDP + preprocessing: 0: 0.50 [0.50]") in body
    assert "| pendulum |" not in body.split("<!-- beyond:start -->")[0]   # not among Section V's seeds
    assert "Per-step random delays" in body and "No trials yet" in body
    assert (tmp_path / "fig/fig8_pendulum.png").is_file() and not (tmp_path / "fig/fig7_random_delays.png").exists()


def test_per_seed_shows_a_dip_at_the_step_read_beside_the_best_before_it() -> None:
    c = curves([[0.0, 0.9, 0.0, 0.8], [0.0, 0.0, 0.5, 0.7]], every=20_000)
    assert analysis.per_seed(c, 60_000) == "0: 0.00 [0.90], 1: 0.50 [0.50]"
    assert analysis.per_seed(c, 80_000) == "0: 0.80 [0.90], 1: 0.70 [0.70]"
