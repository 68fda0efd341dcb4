"""Evaluation (the paper's two indices), regions from a spec, and the figures."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from stlc.syntax import ast
from stlc.training.env_batch import SerialEnvs
from stlc.training.evaluate import evaluate
from stlc.training.plots import (
    Curve,
    Region,
    csv_curve,
    plot_curves,
    plot_robustness,
    plot_trajectories,
    regions_of,
    runs_curve,
)

from test_loop_fakes import BandEnv, FakeAgent


class OneAtATime(FakeAgent):
    """An agent whose act takes (S, obs_dim) only, like a plain policy."""

    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        if np.asarray(obs).ndim != 2:
            raise ValueError("act takes (S, obs_dim)")
        return super().act(obs, deterministic)


@pytest.mark.parametrize("agent_cls", [FakeAgent, OneAtATime])
def test_evaluate_gives_discounted_returns_and_success_per_seed(agent_cls: type) -> None:
    agent = agent_cls(2, 1, -1, 1, None, seeds=(0, 1))
    agent.w[1] = 5.0  # seed 1 pushes right: x ends above the band
    envs = SerialEnvs([BandEnv(horizon=4) for _ in range(2 * 3)])
    res = evaluate(agent, envs, n_seeds=2, episodes=3, gamma=0.5, eval_seed=7)
    again = evaluate(agent, envs, n_seeds=2, episodes=3, gamma=0.5, eval_seed=7)
    assert res.returns.shape == (2, 3) and np.array_equal(res.returns, again.returns)
    assert np.all(res.returns <= 1 + 0.5 + 0.25 + 0.125)
    assert res.success.dtype == bool and np.isfinite(res.robustness).all()
    assert set(res.summary(0)) == {"return_mean", "return_std", "success_rate", "robustness_mean"}


def test_evaluation_states_do_not_depend_on_the_seed_count() -> None:
    """Every seed sees the same fixed initial states: seed 0's outcome is unchanged."""
    one = evaluate(FakeAgent(2, 1, -1, 1, None, seeds=(0,)), SerialEnvs([BandEnv(4) for _ in range(3)]),
                   n_seeds=1, episodes=3, gamma=0.9, eval_seed=1)
    two = evaluate(FakeAgent(2, 1, -1, 1, None, seeds=(0, 9)), SerialEnvs([BandEnv(4) for _ in range(6)]),
                   n_seeds=2, episodes=3, gamma=0.9, eval_seed=1)
    np.testing.assert_array_equal(one.robustness[0], two.robustness[0])
    np.testing.assert_array_equal(two.robustness[0], two.robustness[1])  # same policy w = 0


def _sig(i: int) -> ast.SignalRef:
    return ast.SignalRef("xyz"[i], i)


def _le(a: ast.Node, b: ast.Node) -> ast.Comparison:
    return ast.Comparison("<=", a, b)


def _band(i: int, lo: float, hi: float) -> ast.And:
    return ast.And(_le(ast.Number(lo), _sig(i)), _le(_sig(i), ast.Number(hi)))


def test_regions_of_the_paper_spec() -> None:
    region1 = ast.And(_band(0, 3.75, 5), _band(1, 3.75, 5))
    region2 = ast.And(_band(0, 3.75, 5), _band(1, 1.25, 2.5))
    iv = ast.Interval(ast.Number(0), ast.Number(99))
    inner = ast.And(ast.Eventually(iv, region1), ast.Eventually(iv, region2))
    spec = ast.Always(ast.Interval(ast.Number(0), ast.Number(900)), inner)
    assert regions_of(spec) == [Region((3.75, 5.0), (3.75, 5.0)), Region((3.75, 5.0), (1.25, 2.5))]


def test_regions_half_planes_and_avoided_boxes() -> None:
    obstacle = ast.Not(ast.And(_band(0, 1, 2), _band(1, 1, 2)))
    wall = ast.Comparison(">", _sig(1), ast.Number(0.5))
    angle_only = _band(2, -1, 1)   # not on the first two signals: no region
    found = regions_of(ast.And(ast.And(obstacle, wall), angle_only))
    assert found == [Region((1.0, 2.0), (1.0, 2.0), avoid=True),
                     Region((-math.inf, math.inf), (0.5, math.inf))]


def test_figures_are_written(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    paths = [np.cumsum(rng.normal(0, 0.1, (30, 3)), 0) + 1 for _ in range(3)]
    plot_trajectories(paths, [True, False, True], [Region((0.5, 1.5), (0.5, math.inf))],
                      tmp_path / "t.png")
    plot_robustness(rng.normal(size=50), tmp_path / "r.png", "rho")
    (tmp_path / "paper").mkdir()
    for k in range(2):
        (tmp_path / "paper" / f"success{k}.csv").write_text(",0\n0,0.0\n1,0.5\n2,1.0\n")
        (tmp_path / "paper" / f"returns{k}.csv").write_text(",0\n0,-99\n1,-50\n2,-10\n")
    paper = csv_curve("paper", tmp_path / "paper", every=100)
    assert paper.steps.tolist() == [100, 200, 300] and len(paper.success) == 2
    ours = Curve.from_series("ours", [(np.array([100, 200]), np.array([-90.0, -40]), np.array([0.1, 0.6])),
                                      (np.array([100]), np.array([-95.0]), np.array([0.0]))])
    assert np.isnan(ours.returns[1][1])   # the shorter run is missing at step 200
    plot_curves([ours, paper], tmp_path / "c.png")
    for name in ("t.png", "r.png", "c.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


def test_runs_curve_reads_every_seed(tmp_path: Path) -> None:
    from stlc.training.run_dir import ProgressLog

    log = ProgressLog(tmp_path / "progress.csv")
    log.append([{"step": s, "seed": k, "return_mean": -s / 10 - k, "success_rate": 0.1 * k}
                for s in (10, 20) for k in (0, 1, 2)])
    curve = runs_curve("r", [tmp_path])
    assert len(curve.returns) == 3 and curve.steps.tolist() == [10, 20]
    assert curve.success[2].tolist() == pytest.approx([0.2, 0.2])
