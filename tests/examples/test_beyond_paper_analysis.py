"""The screen's analysis: the issue's target and the "every seed ≥ 0.8 from" column on made-up
curves whose answers are known by hand, and the README block writer."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stlc.errors import UsageError
from stlc.sweep.report import Curves, write_results_block
from tests.examples.example_scripts import load_example


def curves(rows: list[list[float]], every: int = 50_000) -> Curves:
    succ = np.array(rows, dtype=np.float64)
    steps = np.arange(1, succ.shape[1] + 1) * every
    return Curves("x", list(range(len(rows))), steps, succ, np.zeros_like(succ), target=int(steps.max()))


analysis = load_example("examples/beyond_paper/analyse.py")


@pytest.mark.parametrize("rows, want", [
    ([[0.0, 0.9, 1.0, 1.0, 1.0, 1.0]] * 5 + [[0.0, 1.0, 1.0, 1.0, 1.0, 1.0]] * 5, "yes, at 100k"),
    ([[0.0, 0.9, 1.0, 1.0, 1.0, 1.0], [0.0, 1.0, 1.0, 1.0, 1.0, 1.0]], "so far (met at 100k on 2 of 10 seeds)"),
    ([[0.0, 0.9, 1.0, 1.0, 0.7, 1.0], [0.0, 1.0, 1.0, 1.0, 1.0, 1.0]], "no (met at 100k, a seed fell below 0.8 later)"),
    ([[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], [0.0, 1.0, 1.0, 1.0, 1.0, 1.0]], "no"),      # first met at 200k
    ([[0.0, 0.85, 0.85, 1.0, 1.0, 1.0], [0.0, 0.9, 0.9, 1.0, 1.0, 1.0]], "no"),    # mean < 0.95 by 150k
    ([[0.0, 1.0], [0.0, 1.0]], "so far (met at 100k)"),                            # not at 300k yet
    ([[0.0, 0.0], [0.0, 0.0]], "open"),
])
def test_target(rows: list[list[float]], want: str) -> None:
    assert analysis.target(curves(rows)) == want


def test_target_met_again_after_a_dip_counts() -> None:
    dip = [0.0, 1.0, 0.7] + [1.0] * 9                       # evaluations every 25k, to 300k
    assert analysis.target(curves([dip] + [[0.0] + [1.0] * 11] * 9, every=25_000)) == "yes, at 100k"


def test_every_seed_above_the_floor_from() -> None:
    assert analysis.first_all_above(curves([[0.0, 0.9, 0.7], [0.0, 0.8, 1.0]])) == (100_000, False)
    assert analysis.first_all_above(curves([[0.0, 0.9, 0.9], [0.0, 0.5, 1.0]])) == (150_000, True)
    assert analysis.first_all_above(curves([[0.0, 0.1], [0.0, 0.9]])) == (None, False)
    # a seed that is ahead and falls counts, though the other has not evaluated there yet
    c = curves([[0.0, 0.9, np.nan], [0.0, 0.9, 0.1]])
    assert analysis.first_all_above(c) == (100_000, False)
    assert analysis.target(curves([[0.0, 1.0, 1.0, np.nan, np.nan, np.nan],
                                   [0.0, 1.0, 1.0, 0.5, 1.0, 1.0]])) == "no (met at 100k, a seed fell below 0.8 later)"


def test_each_seed_s_first_evaluation_above_the_floor() -> None:
    c = curves([[0.0, 0.9, 0.7], [0.0, 0.5, 0.8], [0.1, 0.2, np.nan], [0.8, 0.0, 0.0],
                [0.0, 0.0, 0.0]], every=12_500)
    assert analysis.first_per_seed(c) == [25_000, 37_500, None, 12_500, None]
    cell = "0:25 1:37.5 2:… 3:12.5 4:never"          # seed 2 is still training, seed 4 is done
    assert analysis.per_seed_cell(c) == cell
    assert cell in analysis.ablation_table([c])
    assert analysis.falls(c) == (3, 2)        # seed 0 once (0.7), seed 3 twice; seed 1 never fell
    assert "| 3 (2) |" in analysis.ablation_table([c])


def test_results_block_is_replaced_between_the_markers(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text("head\n<!-- results:start -->\nold\n<!-- results:end -->\ntail\n", encoding="utf-8")
    write_results_block(readme, "new $1 \\1\n")          # replacement text taken literally
    assert readme.read_text(encoding="utf-8") == ("head\n<!-- results:start -->\nnew $1 \\1\n"
                                                  "<!-- results:end -->\ntail\n")
    readme.write_text("no markers\n", encoding="utf-8")
    with pytest.raises(UsageError, match="no <!-- results:start -->"):
        write_results_block(readme, "x")


def test_the_figures_draw_partial_sweeps(tmp_path: Path) -> None:
    """Half-done sweeps are the usual case: seeds of unequal length, a candidate with one seed."""
    base = curves([[0.0, 0.5, 1.0], [0.0, 0.2, np.nan]])
    other = curves([[0.0, np.nan, np.nan]])
    base.name, other.name = analysis.BASELINE, "other"
    for draw, name in ((analysis.figure, "a.png"), (analysis.seeds_figure, "b.png")):
        path = draw([base, other], tmp_path / name)
        assert path.stat().st_size > 1000


def test_the_headline_figure_draws_the_default_beside_the_authors_results(tmp_path: Path) -> None:
    """A partial confirmation beside the authors' committed 15 seeds (their CSVs, not a sweep)."""
    from stlc.sweep.report import read_reference

    authors = read_reference("authors", analysis.AUTHORS_RESULTS)
    assert len(authors.seeds) == 15
    default = curves([[0.0, 1.0, 1.0], [0.0, 0.9, np.nan]])
    path = analysis.headline_figure(default, authors, tmp_path / "h.png")
    assert path.read_bytes()[:4] == b"\x89PNG" and path.stat().st_size > 1000


def named(name: str, rows: list[list[float]]) -> Curves:
    c = curves(rows)
    return Curves(name, c.seeds, c.steps, c.success, c.returns, target=c.target)


def test_checks_table_pairs_each_check_with_its_section5_variant() -> None:
    ours = [named("confirm_tau_mdp", [[0.0, 0.9, 1.0, 1.0, 1.0, 1.0]]), named("confirm", [[1.0] * 6])]
    theirs = [named("authors/tau_mdp", [[0.0, 0.0, 0.0, 0.0, 0.2, 0.9]]),
              named("random_delays/proposed", [[0.0] * 6])]
    table = analysis.checks_table(ours, theirs)
    lines = table.splitlines()
    assert len(lines) == 4                       # header, rule, the check and its reference only
    assert "stlc's default" in lines[2] and "0:100" in lines[2] and "0.90 [0.90]" in lines[2]
    assert "| 1/5 |" in lines[2]                 # one seed of checks.toml's five has finished
    assert "`--preset authors`" in lines[3] and "0:300" in lines[3] and "| 1/1 |" in lines[3]
    assert all("random delays" not in line for line in lines)
    assert analysis.checks_table([named("confirm", [[1.0] * 6])], theirs) == ""



def test_the_checks_stay_out_of_the_screen_s_table_and_get_a_figure_of_their_own(tmp_path: Path) -> None:
    """A check runs another setting than the paper's task: a "target" or a cost per step beside the
    screen's candidates would read as if it were one of them."""
    base = named(analysis.BASELINE, [[0.0, 1.0]])
    check = named("confirm_tau_mdp", [[0.0, 0.9, np.nan], [0.0, np.nan, np.nan]])   # half-done
    theirs = [named("authors/tau_mdp", [[0.0, 0.0, 0.0, 0.0, 0.2, 0.9]])]
    text = analysis.report([base, check], theirs)
    table = text.split("\n\n")[1]
    assert analysis.BASELINE in table and "confirm_tau_mdp" not in table
    assert "figures/checks.png" in text and "τ-MDP ablation" in text
    path = analysis.checks_figure([base, check], theirs, tmp_path / "checks.png")
    assert path is not None and path.read_bytes()[:4] == b"\x89PNG" and path.stat().st_size > 1000
    assert analysis.checks_figure([base], theirs, tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()

def test_the_cost_per_step_compares_trials_of_the_same_cpu_only() -> None:
    def timed(name: str, rate: float, cpus: list[str]) -> Curves:
        c = named(name, [[0.0, 1.0]] * len(cpus))
        c.rate, c.cpus = np.full(len(cpus), rate), cpus
        return c

    base = timed(analysis.BASELINE, 300.0, ["", ""])                     # unrecorded: one unnamed CPU
    same, other = timed("same", 150.0, [""]), timed("other", 150.0, ["AMD EPYC", "AMD EPYC"])
    rows = analysis.ablation_table([base, same, other]).splitlines()[2:]
    assert "| 2.00× |" in rows[1]
    assert "| – (other CPU: AMD EPYC) |" in rows[2] and "×" not in rows[2].split("|")[-3]


def test_a_sweep_reads_each_trial_s_cpu(tmp_path: Path) -> None:
    from stlc.sweep.report import read_sweep

    for seed, cpu in ((0, "Xeon"), (1, None)):
        trial = tmp_path / "arm" / f"seed{seed}"
        trial.mkdir(parents=True)
        (trial / "run.json").write_text("{}" if cpu is None else f'{{"cpu": "{cpu}"}}', encoding="utf-8")
    (c,) = read_sweep(tmp_path)
    assert c.cpus == ["Xeon", ""]
