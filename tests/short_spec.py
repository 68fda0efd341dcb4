"""The specs the tests share (the paper's robot spec shrunk, …), as a plain module: test modules
import it, never a conftest (two conftest modules would clash by name in one pytest run)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROBOT_SPEC = ROOT / "specs" / "two_wheeled_robot.stl"

REGIONS = """\
signal x, y, theta
region1 = 3.75 <= x <= 5 and 3.75 <= y <= 5
region2 = 3.75 <= x <= 5 and 1.25 <= y <= 2.5
"""


def robot_spec(horizon: int, window: int) -> str:
    """Visit both of the paper's regions within every (window + 1)-step window, for horizon + 1
    steps: T = horizon + window, short enough for an episode of a test."""
    return REGIONS + f"spec G[0,{horizon}] (F[0,{window}] region1 and F[0,{window}] region2)\n"


SHORT_ROBOT_SPEC = robot_spec(10, 2)   # T = 12
SMALL_ROBOT_SPEC = robot_spec(20, 4)   # T = 24

# easy for a robot starting in [0, 2.5]²: sometimes satisfied, sometimes not
REACHABLE_ROBOT = """\
signal x, y, theta
spec G[0,15] (F[0,4] x >= 1.3 and G[0,2] y <= 2.2)
"""
