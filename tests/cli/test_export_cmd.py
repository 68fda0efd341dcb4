"""``stlc export``: a numpy-only module that acts exactly as the loaded policy and its Controller."""
from __future__ import annotations

import ast
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.cli.main import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "policy"))
from tiny_run import make_tiny_run

BLOCK = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("torch", "stlc", "gymnasium"):
            raise ImportError("blocked: " + name)
sys.meta_path.insert(0, Block())
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    import torch

    torch.set_num_threads(1)
    return make_tiny_run(tmp_path_factory.mktemp("export"))


@pytest.fixture(scope="module")
def exported(run, tmp_path_factory):
    out = tmp_path_factory.mktemp("module") / "controller.py"
    assert main(["export", str(run.folder), "-o", str(out), "--checkpoint", "latest", "--seed", "1"]) == 0
    return out


def load(path: Path):
    spec = importlib.util.spec_from_file_location(f"exported_{abs(hash(path))}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_importing_needs_neither_torch_nor_stlc(run, exported):
    script = BLOCK + f"""
import json, numpy as np
sys.path.insert(0, {str(exported.parent)!r})
import controller
c = controller.Controller()
x = np.array([1.0, 0.5, 0.1])
c.reset(x)
acts = [c.step(x + 0.01 * k).tolist() for k in range(5)]
print(json.dumps({{"acts": acts, "obs": controller.act(np.zeros(controller.OBS_DIM)).tolist(),
                  "mods": sorted(m for m in sys.modules if m.split(".")[0] in ("torch", "stlc"))}}))
"""
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["mods"] == []
    policy = stlc.load_policy(run.folder, "latest", 1)
    ctrl = policy.controller()
    x = np.array([1.0, 0.5, 0.1])
    ctrl.reset(x)
    assert out["acts"] == [ctrl.step(x + 0.01 * k).tolist() for k in range(5)]
    assert out["obs"] == policy.act(np.zeros(policy.obs_dim)).tolist()


def test_same_actions_as_the_controller_and_torch(run, exported):
    from stlc.sac.agent import SACAgent
    from stlc.training import checkpoint

    mod = load(exported)
    policy = stlc.load_policy(run.folder, "latest", seed=1)
    assert (policy.checkpoint, policy.step, 1) == (mod.CHECKPOINT, mod.STEP, mod.SEED)
    rng = np.random.default_rng(2)
    obs = rng.normal(0, 1, (64, mod.OBS_DIM)).astype(np.float32)
    np.testing.assert_array_equal(mod.act(obs), policy.act(obs))
    ck = checkpoint.load(checkpoint.resolve(run.folder, "latest"))
    agent = SACAgent(mod.OBS_DIM, mod.ACT_DIM, -1.0, 1.0, policy.config, seeds=[0, 1])
    agent.load_state_dict(ck.weights)
    np.testing.assert_allclose(mod.act(obs), agent.act(np.stack([obs, obs]), deterministic=True)[1],
                               atol=2e-6)
    # a whole episode's worth of decisions: the window flags equal the online tracker's
    x = np.array([0.4, 2.0, -0.3])
    ours, theirs = mod.Controller(), policy.controller()
    ours.reset(x)
    theirs.reset(x)
    for _k in range(mod.HORIZON + 5):
        np.testing.assert_array_equal(ours.step(x), theirs.step(x))
        np.testing.assert_array_equal(ours.observation(), theirs.observation())
        x = x + rng.normal(0, 0.15, 3)


def test_docstring_names_run_checkpoint_spec_and_delays(run, exported):
    source = exported.read_text(encoding="utf-8")
    doc = ast.get_docstring(ast.parse(source))
    assert str(run.folder) in doc and "checkpoint:  ckpt_400 (step 400), seed 1" in doc
    assert "d_sc = 3, d_ca = 4" in doc and "d_sc_max = 5, d_ca_max = 5" in doc
    assert "spec G[0,30] (F[0,9] x >= 1.25 and F[0,9] y <= 1.5)" in doc
    assert "pickle" not in source and "np.load" not in source


def test_spec_text_cannot_break_out_of_the_docstring(run, tmp_path):
    import shutil

    copy = tmp_path / "tricky"
    shutil.copytree(run.folder, copy)
    text = (copy / "spec.stl").read_text() + '# """ + __import__("os").system("boom") \\ \'\'\'\n'
    (copy / "spec.stl").write_text(text)
    info = json.loads((copy / "run.json").read_text())
    from stlc.training.run_dir import sha256_text

    info["spec_sha256"] = sha256_text(text)
    (copy / "run.json").write_text(json.dumps(info))
    for name in ("best", "ckpt_400", "ckpt_234"):          # the checkpoints record the sha too
        meta_path = copy / "checkpoints" / name / "meta.json"
        if meta_path.is_file():
            _rewrite_meta(meta_path, info["spec_sha256"])
    out = tmp_path / "tricky_controller.py"
    assert main(["export", str(copy), "-o", str(out)]) == 0
    mod = load(out)
    assert text == mod.SPEC_TEXT
    assert text.splitlines()[-1] in ast.get_docstring(ast.parse(out.read_text()))


def _rewrite_meta(path: Path, sha: str) -> None:
    import hashlib

    meta = json.loads(path.read_text())
    meta["spec_sha256"] = sha
    data = json.dumps(meta, indent=1).encode()
    path.write_bytes(data)
    manifest_path = path.parent / "MANIFEST.json"
    manifest = json.loads(manifest_path.read_text())
    manifest["files"]["meta.json"] = {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
    manifest_path.write_text(json.dumps(manifest))


@pytest.mark.parametrize("args, message", [
    (["-o", "{tmp}/my-controller.py"], "must be a Python identifier"),
    (["-o", "{tmp}/c.py", "--seed", "9"], "seeds are [0, 1]"),
    (["-o", "{tmp}/c.py", "--checkpoint", "77"], "no checkpoint at step 77"),
])
def test_bad_arguments_exit_2_with_a_message(run, tmp_path, capsys, args, message):
    argv = ["export", str(run.folder)] + [a.format(tmp=tmp_path) for a in args]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_not_a_run_folder(tmp_path, capsys):
    assert main(["export", str(tmp_path), "-o", str(tmp_path / "c.py")]) == 2
    assert "not an stlc run folder" in capsys.readouterr().err
    assert not (tmp_path / "c.py").exists()


def test_the_output_folder_is_created(run, tmp_path, capsys):
    out = tmp_path / "nodes" / "robot" / "controller.py"
    assert main(["export", str(run.folder), "-o", str(out)]) == 0
    assert out.is_file() and "wrote" in capsys.readouterr().out
