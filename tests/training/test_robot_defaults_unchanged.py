"""On the paper's task stlc's defaults still train what confirm_pink.toml confirmed, bit for bit,
but for the two later changes, the shaping's discount and the width (their confirmation:
examples/minutes/confirm_hidden128.toml; the width is the run's own here, 32 units, for speed).

The "Your plant" issue made the defaults unit-free (margins in each predicate's span, the horizon's
end chosen from T and γ) and moved the robot's own settings onto the robot.  On the robot they
must come out as the confirmed combination's raw values — 0.1 m of margin, a 2 m saturation, the
paper's truncated horizon, the paper's scaling and the wrapped heading — so that confirmation
still stands: the same seed trains to the same weights, replay buffer and random state.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import stlc
from stlc.config import TrainConfig
from stlc.sweep import sweep_file
from stlc.training.envs import EnvFactory
from stlc.training.loop import train

ROOT = Path(__file__).resolve().parents[2]
RUN = dict(steps=1200, learning_starts=400, eval_every=1200, eval_episodes=2, checkpoint_every=1200,
           hidden=32, batch_size=16, threads=1)


def digests(run: Path) -> dict[str, str]:
    ckpt = run / "checkpoints" / "ckpt_1200"
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted(ckpt.glob("*.safetensors"))}


def test_the_defaults_train_the_confirmed_combination_bit_for_bit(tmp_path: Path) -> None:
    spec = stlc.load(ROOT / "specs" / "two_wheeled_robot.stl")
    confirmed = sweep_file.load(ROOT / "examples" / "beyond_paper" / "confirm_pink.toml").trials[0].config
    assert (confirmed.spec_units, confirmed.spec_margin, confirmed.shaping_rho_scale) == ("none", 0.1, 2.0)
    assert (confirmed.horizon_end, confirmed.obs_scale) == ("truncate", "plant")
    factory = EnvFactory()
    # the changes since: the shaping's difference undiscounted (shaping_discount = "none", issue 30)
    # and two 128-unit layers (issue 32; RUN sets 32 for both), confirmed by confirm_hidden128.toml
    assert (TrainConfig().shaping_discount, confirmed.shaping_discount) == ("none", "gamma")
    defaults = TrainConfig().replace(shaping_discount="gamma")
    for name, config in (("defaults", defaults), ("confirmed", confirmed)):
        train(factory, spec, factory.resolved(config).replace(**RUN), tmp_path / name, seeds=[3], progress="none")
    assert digests(tmp_path / "defaults") == digests(tmp_path / "confirmed")
    assert len(digests(tmp_path / "defaults")) >= 3         # weights, replay buffer, random state
