"""The smoke tier of examples/benchmark (issue 30): every task's spec is in the τd-MDP fragment and
fits its plant, its feasibility controller keeps the spec from stlc's first evaluation states, and
stlc's default trains on it end to end at a tiny budget (about 15 s for all tasks on 2 cores).

A task whose plant needs a package that is not installed (MuJoCo) is skipped, saying which.
"""
from __future__ import annotations

from pathlib import Path

import pytest

import stlc
from tests.examples.example_scripts import load_example

tasks = load_example("examples/benchmark/tasks.py")
feasibility = load_example("examples/benchmark/feasibility.py")
budgets = load_example("examples/benchmark/budgets.py")
TASKS = tasks.load_tasks()
NAMES = [t.name for t in TASKS]
TINY = dict(learning_starts=100, hidden=16, eval_episodes=2, eval_every=300, checkpoint_every=300,
            threads=1)


def runnable(name: str):
    task = tasks.task(name)
    if task.missing():
        pytest.skip(task.missing())
    return task


def test_the_benchmark_covers_what_issue_30_asks() -> None:
    plants = {t.env for t in TASKS}
    shapes = {t.name: feasibility.spec_shape(t) for t in TASKS}
    assert len(TASKS) >= 8 and len(plants) >= 4
    assert {"fixed", "step"} <= {t.delay_model for t in TASKS}
    assert {stlc.load(t.spec).kind for t in TASKS} == {"F", "G"}
    assert min(m for m, _ in shapes.values()) == 1 and max(m for m, _ in shapes.values()) >= 10
    assert min(h for _, h in shapes.values()) < 50 and max(h for _, h in shapes.values()) >= 900
    assert any(t.env.startswith("InvertedPendulum") and t.d_sc + t.d_ca == 9 for t in TASKS)
    assert set(t.controller for t in TASKS) <= set(feasibility.CONTROLLERS)


def test_the_budgets_fit_12_hours_of_2_cores() -> None:
    """Every task × method × seed, each method at the env-steps/s its committed trials ran at."""
    hours = budgets.grid_hours(TASKS, budgets.planning_rates())
    assert hours <= budgets.HOURS, f"{hours:.1f} h"


def test_the_plan_takes_each_methods_rate_on_one_cpu(tmp_path: Path) -> None:
    import json

    cpu, other = budgets.PLANNING_CPU, "Some Other CPU 9000"
    for method, seed, rows, where in [("default", 0, "500,1\n1000,10", cpu), ("default", 1, "1000,30", cpu),
                                      ("default", 2, "1000,1", other),          # another machine: left out
                                      ("paper", 0, "1000,50", cpu),
                                      ("tau_mdp", 0, "", cpu),                  # no row yet
                                      ("tau_mdp", 1, "1000,0", cpu)]:           # no time yet
        folder = tmp_path / "task" / method / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "progress.csv").write_text(f"step,wall_time_s\n{rows}\n" if rows else "step,wall_time_s\n")
        (folder / "run.json").write_text(json.dumps({"cpu": where}))
    measured = budgets.measured_rates(tmp_path, cpu)
    assert measured == pytest.approx({"default": (100 + 100 / 3) / 2, "paper": 20.0})   # a median of two
    assert budgets.measured_rates(tmp_path, other) == {"default": 1000.0}
    rates = budgets.planning_rates(tmp_path, cpu)
    ratio = budgets.SPEED_RATIO[cpu]
    assert rates["paper"] == 20.0                                                # measured wins
    assert rates["tau_mdp"] == pytest.approx(measured["default"] * ratio["paper"])  # the same SAC as paper
    assert rates["sb3_taud"] == rates["sb3_delayed"] == pytest.approx(measured["default"] * ratio["sb3"])
    with pytest.raises(ValueError, match="'paper' has no committed trial on 'Some Other CPU 9000'"):
        budgets.planning_rates(tmp_path, other)                                  # no speed ratio there
    one = [TASKS[0]]
    expected = sum(n * one[0].steps / rates[m] for m, n in budgets.SEEDS.items()) / 3600 / budgets.CORES
    assert budgets.grid_hours(one, rates) == pytest.approx(expected)


@pytest.mark.parametrize("name", NAMES)
def test_the_spec_is_in_the_fragment_and_fits_the_plant(name: str) -> None:
    task = runnable(name)
    spec = stlc.load(task.spec)             # refuses a spec outside the fragment
    env = task.make_env()
    assert env.unwrapped.observation_space.shape == (len(spec.signals),)
    env.reset(seed=0, options=dict(task.reset_options) or None)
    assert spec.horizon == env.engine.T
    env.close()


@pytest.mark.parametrize("name", NAMES)
def test_the_feasibility_controller_keeps_the_spec(name: str) -> None:
    task = runnable(name)
    result = feasibility.score(task, episodes=3)
    assert result.success == 1.0, f"{name}: {result}"


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_stlc_trains_on_the_task(name: str, tmp_path: Path) -> None:
    task = runnable(name)
    run = stlc.train(task.spec, env=task.env, out=tmp_path / "run", steps=300, **task.config(**TINY))
    rows = run.progress()
    assert rows and int(rows[-1]["step"]) == 300
    assert 0.0 <= float(rows[-1]["success_rate"]) <= 1.0


def test_the_sweep_file_is_generated_from_the_task_list() -> None:
    """bench.toml is make_sweep.py's output for tasks.toml as committed (a task added joins every method)."""
    from tests.examples.example_scripts import load_example

    make = load_example("examples/benchmark/make_sweep.py")
    assert make.SWEEP.read_text(encoding="utf-8") == make.sweep_text(make.load_tasks()), \
        "examples/benchmark/bench.toml is stale: run python examples/benchmark/make_sweep.py"


def test_one_command_runs_both_halves_on_one_cluster_and_resumes(tmp_path: Path, capsys) -> None:
    """run.py: stlc's sweep and the SB3 baselines join the same Ray cluster, then the report."""
    run = load_example("examples/benchmark/run.py")
    sweep, baselines, report = run.commands(tmp_path, "127.0.0.1:6390", readme=True)
    assert sweep[sweep.index("sweep") + 1].endswith("bench.toml") and "--resume" in sweep
    assert baselines[1].endswith("baselines.py")
    for command in (sweep, baselines):
        assert command[command.index("--address") + 1] == "127.0.0.1:6390"
        assert command[command.index("--out") + 1] == str(tmp_path)
    assert report[1].endswith("report.py") and report[2:] == [str(tmp_path), "--readme"]
    assert run.main(["--out", str(tmp_path), "--dry-run"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3 and not any(tmp_path.iterdir())
