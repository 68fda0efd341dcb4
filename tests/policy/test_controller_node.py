"""examples/controller_node: the exported controller in plain numpy reproduces ``stlc eval``."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tiny_run import make_tiny_run

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "controller_node" / "run_controller.py"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    import torch

    torch.set_num_threads(1)
    return make_tiny_run(tmp_path_factory.mktemp("node"))


def script():
    spec = importlib.util.spec_from_file_location("run_controller", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_success_rate_equals_stlc_eval(run, tmp_path, capsys):
    from stlc.training.evaluate import evaluate_run

    node = script()
    rate = node.main([str(run.folder), "--seed", "1", "--checkpoint", "best",
                      "--module", str(tmp_path / "controller.py")])
    assert "seed 1: success rate" in capsys.readouterr().out
    ev = evaluate_run(run.folder, "best")
    assert rate == pytest.approx(float(ev.result.success[1].mean()))
    # the same paths, to float32 rounding (stlc eval runs the torch actor, the module numpy)
    module = node.load(tmp_path / "controller.py")
    seeds = node.eval_seeds(12345, ev.result.success.shape[1])
    episodes = ev.result.success.shape[1]
    for j in (0, 3):
        np.testing.assert_allclose(node.episode(module, seeds[j], False),
                                   ev.result.trajectories[episodes + j], rtol=0, atol=1e-6)
