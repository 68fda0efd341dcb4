"""The specs that the parse and the parse + check benchmarks time, from one generator.

The big spec is a balanced ``and``/``or`` tree in parentheses: the parser caps nesting
at 200 levels, and a flat 2,000-term chain would be 2,000 deep.
"""
from __future__ import annotations

from pathlib import Path

PAPER = (Path(__file__).parents[2] / "specs" / "two_wheeled_robot.stl").read_text(encoding="utf-8")
M = 2_000


def generated_spec(m: int = M, declarations: str = "") -> str:
    """``G[0,500] ((φ_1 and φ_2) or ...)`` with ``m`` sub-formulae G/F[a,b] over 3 signals.

    ``declarations`` (whole lines) go between the signal line and the spec.
    """
    subs = [f"{'GF'[k % 2]}[{k % 5},{k % 5 + k % 40}] "
            f"(x <= {k % 7} and y >= -{k % 3}.5 or not abs(z - {k % 11}) < 0.25)"
            for k in range(m)]
    level = 0
    while len(subs) > 1:
        word = ("and", "or")[level % 2]
        pairs = [f"({a} {word} {b})" for a, b in zip(subs[::2], subs[1::2], strict=False)]
        subs = pairs + (subs[-1:] if len(subs) % 2 else [])
        level += 1
    return f"signal x, y, z\n{declarations}spec G[0,500] {subs[0]}\n"
