"""Shared specs for the environment tests (small ones keep episodes short)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # `plants`

import stlc
import stlc.env
from tests.short_spec import REACHABLE_ROBOT, ROBOT_SPEC, SMALL_ROBOT_SPEC

INTEGRATOR = """\
signal x
spec G[0,12] F[0,2] x >= 5
"""


@pytest.fixture(scope="session")
def robot_spec():
    return stlc.load(str(ROBOT_SPEC))


@pytest.fixture(scope="session")
def small_robot_spec():
    return stlc.loads(SMALL_ROBOT_SPEC)  # T = 24


@pytest.fixture(scope="session")
def reachable_spec():
    return stlc.loads(REACHABLE_ROBOT)


@pytest.fixture(scope="session")
def integrator_spec():
    return stlc.loads(INTEGRATOR)
