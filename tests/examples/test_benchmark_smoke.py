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
    """17 runs a task (5 seeds of the default, 3 each of 4 baselines) at ~150 env-steps/s a core."""
    hours = 17 * sum(t.steps for t in TASKS) / 150 / 3600 / 2
    assert hours <= 12, f"{hours:.1f} h"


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
