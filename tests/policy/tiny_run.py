"""A tiny trained run (seconds) shared by the policy, export and example tests."""
from __future__ import annotations

from pathlib import Path

SPEC = """\
# a short reach task for the robot: within every 10-step window be right of x = 1.25 once
# and below y = 1.5 once (plain text, not a 3D mesh)
signal x, y, theta
spec G[0,30] (F[0,9] x >= 1.25 and F[0,9] y <= 1.5)
"""

CONFIG = dict(hidden=16, eval_every=200, eval_episodes=8, checkpoint_every=200, threads=1,
              batch_size=16, preset="paper")   # the paper's SAC: it learns from step 0 (no warm-up)


def make_tiny_run(root: Path, seeds: tuple[int, ...] = (0, 1), steps: int = 400, **extra):
    """Train a two-seed run of ``steps`` steps into ``root / 'run'`` with :func:`stlc.train`."""
    import stlc

    spec = root / "reach.stl"
    spec.write_text(SPEC, encoding="utf-8")
    return stlc.train(spec, out=root / "run", seeds=seeds, steps=steps, **{**CONFIG, **extra})
