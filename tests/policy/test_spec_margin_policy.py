"""A run trained with ``spec_margin`` deploys with the flags it learned on: the loaded controller
and the exported numpy module both build ẑ from the tightened spec (and judge with the spec as
written)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.cli.main import main

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tiny_run import make_tiny_run

MARGIN, TIME_MARGIN = 0.25, 3


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    import torch

    torch.set_num_threads(1)
    return make_tiny_run(tmp_path_factory.mktemp("margin"), seeds=(0,), steps=200, spec_margin=MARGIN,
                         spec_time_margin=TIME_MARGIN)


def samples(n: int) -> np.ndarray:
    """A path that crosses x = 1.25 and y = 1.5 by less and by more than the margin."""
    t = np.arange(n)
    return np.stack([1.25 + 0.4 * np.sin(t / 3.0), 1.5 + 0.4 * np.cos(t / 4.0), 0.1 * t], axis=1)


def test_controller_and_export_read_the_tightened_flags(run, tmp_path):
    policy = stlc.load_policy(run.folder, "latest", seed=0)
    assert (policy.config.spec_margin, policy.config.spec_time_margin) == (MARGIN, TIME_MARGIN)
    spec, tight = policy.spec, policy.agent_spec
    assert tight is spec.tightened(MARGIN, TIME_MARGIN) and tight is not spec
    out = tmp_path / "controller.py"
    assert main(["export", str(run.folder), "-o", str(out), "--checkpoint", "latest", "--seed", "0"]) == 0
    loader = importlib.util.spec_from_file_location("exported_margin", out)
    module = importlib.util.module_from_spec(loader)
    loader.loader.exec_module(module)
    assert (module.SPEC_MARGIN, module.SPEC_TIME_MARGIN) == (MARGIN, TIME_MARGIN)
    assert "spec_margin = 0.25, spec_time_margin = 3" in module.__doc__

    xs = samples(spec.horizon + 1)
    ours, theirs = policy.controller(), module.Controller()
    ours.reset(xs[0])
    theirs.reset(xs[0])
    n_x, M, differs = len(spec.signals), spec.M, False
    for k, x in enumerate(xs):
        np.testing.assert_array_equal(ours.step(x), theirs.step(x))
        obs = ours.observation()
        np.testing.assert_array_equal(obs, theirs.observation())
        idx = np.clip(np.arange(k - spec.tau + 1, k + 1), 0, None)
        window = xs[idx][None]
        np.testing.assert_allclose(obs[n_x:n_x + M], tight.flags(window)[0], atol=1e-7)
        differs |= not np.allclose(obs[n_x:n_x + M], spec.flags(window)[0])
    assert differs, "the path should tell the tightened flags from the spec's own"
    assert module.satisfied(xs) == spec.satisfied(xs)        # judged on the spec as written
    assert module.robustness(xs) == pytest.approx(float(spec.robustness(xs)))


def test_a_bonus_run_deploys_with_the_flags_of_the_spec_and_of_its_tightening(tmp_path):
    import torch

    torch.set_num_threads(1)
    run = make_tiny_run(tmp_path, seeds=(0,), steps=200, spec_margin=MARGIN,
                        spec_margin_mode="bonus")
    policy = stlc.load_policy(run.folder, "latest", seed=0)
    spec, agent = policy.spec, policy.agent_spec
    assert agent.M == 2 * spec.M
    out = tmp_path / "controller.py"
    assert main(["export", str(run.folder), "-o", str(out), "--checkpoint", "latest", "--seed", "0"]) == 0
    loader = importlib.util.spec_from_file_location("exported_bonus", out)
    module = importlib.util.module_from_spec(loader)
    loader.loader.exec_module(module)
    assert module.SPEC_MARGIN_MODE == "bonus" and "flags:       of the spec and of the spec tightened" in module.__doc__
    xs = samples(spec.horizon + 1)
    ours, theirs = policy.controller(), module.Controller()
    ours.reset(xs[0])
    theirs.reset(xs[0])
    n_x, M = len(spec.signals), spec.M
    tight = spec.tightened(MARGIN)
    for k, x in enumerate(xs):
        np.testing.assert_array_equal(ours.step(x), theirs.step(x))
        obs = ours.observation()
        np.testing.assert_array_equal(obs, theirs.observation())
        window = xs[np.clip(np.arange(k - spec.tau + 1, k + 1), 0, None)][None]
        np.testing.assert_allclose(obs[n_x:n_x + 2 * M],
                                   np.concatenate([spec.flags(window)[0], tight.flags(window)[0]]), atol=1e-7)
