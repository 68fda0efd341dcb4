"""``stlc eval --gif``: an animated episode that a viewer can open (robot path, or signals over time)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.cli.main import main
from stlc.training.animation import animate_episode, episode_of

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tiny_run import make_tiny_run


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    import torch

    torch.set_num_threads(1)
    return make_tiny_run(tmp_path_factory.mktemp("gif"), seeds=(0,), steps=200)


def frames(path: Path) -> tuple[int, tuple[int, int]]:
    from PIL import Image

    with Image.open(path) as im:
        return im.n_frames, im.size


def test_eval_writes_a_gif_of_one_episode(run, tmp_path, capsys):
    gif = tmp_path / "episode.gif"
    assert main(["eval", str(run.folder), "--episodes", "2", "--episode", "1", "--gif", str(gif)]) == 0
    assert f"wrote {gif}" in capsys.readouterr().out
    n, size = frames(gif)
    assert n == 40 and size[0] > size[1] > 300          # T = 39: one frame per step


def test_flags_are_the_controller_view(run):
    policy = run.policy()
    x = np.cumsum(np.full((40, 3), 0.05), axis=0)
    ep = episode_of(x, policy.spec, d_sc=3, d_ca=4, success=False)
    assert ep.flags.shape == (40, 2) and ep.seen(2) == -1 and ep.seen(10) == 7
    tau = policy.spec.tau
    np.testing.assert_array_equal(ep.flags[20], policy.spec.flags(x[21 - tau:21]))


def test_other_specs_get_a_time_plot(tmp_path):
    spec = stlc.loads("signal v\nspec G[0,12] F[0,3] v >= 0.5")
    path = np.sin(np.linspace(0, 6, spec.horizon + 1))[:, None]
    gif = animate_episode(episode_of(path, spec, 1, 2, True), tmp_path / "v.gif", path_view=False)
    assert frames(gif)[0] == spec.horizon + 1


@pytest.mark.parametrize("args, message", [(["--gif", "x.png"], "must end in .gif"),
                                           (["--gif", "x.gif", "--episode", "5"], "episodes 0..1")])
def test_gif_arguments_are_checked(run, tmp_path, capsys, args, message):
    argv = ["eval", str(run.folder), "--episodes", "2", "--out-dir", str(tmp_path)] + [
        str(tmp_path / a) if a.startswith("x.") else a for a in args]
    assert main(argv) == 2
    assert message in capsys.readouterr().err
