"""Shared specs for the environment tests (small ones keep episodes short)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # `plants`

import stlc  # noqa: E402
import stlc.env  # noqa: E402,F401  (registers stlc/TwoWheeledRobot-v0)

ROOT = Path(__file__).resolve().parents[2]
ROBOT_SPEC = ROOT / "specs" / "two_wheeled_robot.stl"

# the paper's spec shrunk: visit both regions within every 5-step window, for 20 steps (T = 24)
SMALL_ROBOT = """\
signal x, y, theta
region1 = 3.75 <= x <= 5 and 3.75 <= y <= 5
region2 = 3.75 <= x <= 5 and 1.25 <= y <= 2.5
spec G[0,20] (F[0,4] region1 and F[0,4] region2)
"""
# easy for a robot starting in [0, 2.5]²: sometimes satisfied, sometimes not
REACHABLE_ROBOT = """\
signal x, y, theta
spec G[0,15] (F[0,4] x >= 1.3 and G[0,2] y <= 2.2)
"""
INTEGRATOR = """\
signal x
spec G[0,12] F[0,2] x >= 5
"""


@pytest.fixture(scope="session")
def robot_spec():
    return stlc.load(str(ROBOT_SPEC))


@pytest.fixture(scope="session")
def small_robot_spec():
    return stlc.loads(SMALL_ROBOT)


@pytest.fixture(scope="session")
def reachable_spec():
    return stlc.loads(REACHABLE_ROBOT)


@pytest.fixture(scope="session")
def integrator_spec():
    return stlc.loads(INTEGRATOR)
