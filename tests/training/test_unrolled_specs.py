"""The example specs outside the τd-MDP fragment as written train as written (issue 29).

Each of specs/reach_hold.stl (F over G), door_key_until.stl (until) and
reach_avoid_conjunction.stl (a conjunction at the top) trains for a smoke budget with stlc's
default method (the ``unmet`` shaping, the margins) on a two-signal integrator: the agent sees
the unrolled spec's M flags, and ``stlc train`` says what it trains on.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

import stlc
from stlc.cli.main import main
from stlc.config import TrainConfig
from stlc.training.envs import EnvFactory
from stlc.training.loop import train
from tests.env.plants import Integrator

SPECS = Path(__file__).resolve().parents[2] / "specs"
TINY = dict(steps=60, hidden=16, buffer_size=200, batch_size=8, learning_starts=10, eval_every=60,
            eval_episodes=1, checkpoint_every=60, threads=1, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)


def plant() -> Integrator:
    return Integrator(2, bound=0.2)


@pytest.mark.parametrize("name", ["reach_hold.stl", "door_key_until.stl", "reach_avoid_conjunction.stl"])
def test_an_unrolled_spec_trains_for_a_smoke_budget(tmp_path: Path, name: str) -> None:
    spec = stlc.load(SPECS / name)
    assert not spec.checked.in_fragment and spec.checked.unrolled is not None
    cfg = TrainConfig().replace(**TINY)
    result = train(EnvFactory("integrator", make=plant), spec, cfg, tmp_path / "run", seeds=[0],
                   progress="none")
    assert result.step == TINY["steps"]
    env = EnvFactory("integrator", make=plant)
    from stlc.training.envs import wrap

    wrapped = wrap(env.make_plant(), spec, cfg, None)
    assert wrapped.observation_space.shape[0] >= 2 + spec.M + 2     # ẑ: n_x + M (+ the margins') + d·n_u


def test_stlc_train_says_what_it_trains_on(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[2]))
    args = ["train", str(SPECS / "reach_avoid_conjunction.stl"), "--env", "tests.env.plants:Integrator",
            "--env-option", "n=2", "--env-option", "bound=0.2", "--out", str(tmp_path / "run"),
            "--steps", "42", "--progress", "none", "--config", str(_config(tmp_path))]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "unrolled exactly into Φ' = G[0,0] φ' with M = 2, τ = 21, T = 20; training on Φ'" in err


def _config(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    fields = {k: v for k, v in TINY.items() if k != "steps"} | {"eval_every": 42, "checkpoint_every": 42}
    path.write_text("".join(f"{k} = {json.dumps(v)}\n" for k, v in fields.items()), encoding="utf-8")
    return path
