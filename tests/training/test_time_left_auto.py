"""``time_left = "auto"`` is resolved once, at the start of a run: config.toml keeps what the run's
state held, so an old run keeps its observation whatever the rule becomes, and a sweep that asks
for ``auto`` again resumes the trials whose saved value is what ``auto`` gives there."""
from __future__ import annotations

from pathlib import Path

import pytest

import stlc
from stlc.config import read_toml
from stlc.sweep.sweep_file import load
from stlc.sweep.trial import config_mismatches
from tests.sweep.conftest import BASE

FIRST_WINDOW = """\
signal x, y
spec F[0,0] (F[0,4] x >= 1 and G[0,4] y <= 9)
"""
TINY = dict(steps=24, hidden=16, batch_size=8, buffer_size=400, learning_starts=0, eval_every=48,
            eval_episodes=3, checkpoint_every=24, threads=1, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)
"""The sweep conftest's BASE, so that the run is the sweep's trial."""


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import torch

    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("time_left")
    (root / "reach.stl").write_text(FIRST_WINDOW)
    (root / "sweep.toml").write_text(f'spec = "reach.stl"\nenv = "stlc/Rover-v0"\nseeds = [0]\nsteps = 24\n'
                                     f'{BASE}\n[variants.auto]\n[variants.off]\ntime_left = false\n')
    stlc.train(root / "reach.stl", env="stlc/Rover-v0", out=root / "out" / "auto" / "seed0", seeds=[0], **TINY)
    return root


def test_a_run_saves_what_auto_resolved_to(trained: Path) -> None:
    run = trained / "out" / "auto" / "seed0"
    saved = read_toml(run / "config.toml")
    assert saved["train"]["time_left"] is True           # F[0,0]: one window decides the episode
    policy = stlc.load_policy(run)
    assert policy.config.time_left is True
    env = policy.make_env()
    assert env.observation_space.shape == (policy.obs_dim,)
    obs, _ = env.reset(seed=0)
    assert obs[-1] == pytest.approx(1.0)                 # (T − 0)/T, the time left


def test_a_sweep_asking_for_auto_again_resumes_the_trial_and_another_value_is_refused(trained: Path) -> None:
    sweep = load(trained / "sweep.toml")
    auto = [t for t in sweep.trials if t.variant == "auto"]
    assert config_mismatches(auto, trained / "out") == []
    off = [t for t in sweep.trials if t.variant == "off"]
    (trained / "out" / "off").symlink_to(trained / "out" / "auto")   # the same run under the other variant
    problems = config_mismatches(off, trained / "out")
    assert len(problems) == 1 and "time_left True → False" in problems[0], problems
