"""How far a predicate's robustness spans over a box of signal values (``spec_units``).

The spans are measured on samples of the box: its corners (where a linear predicate takes its
extremes) and uniform draws, so a nonlinear predicate (a disc, an ``abs``) gets the span of
its samples, a lower bound that is close for any smooth expression.
"""
from __future__ import annotations

import itertools
from typing import Any

import numpy as np

SAMPLES = 4096
MAX_CORNER_DIMS = 10


def box_samples(low: np.ndarray, high: np.ndarray, used: list[int], seed: int = 0) -> np.ndarray:
    """Traces of one step, (N, 1, n): the corners of the box of the ``used`` signals (up to 2^10 of
    them) and uniform draws in that box; the other signals sit at 0, which the predicate does not read."""
    points = np.zeros((SAMPLES, low.size))
    points[:, used] = np.random.default_rng(seed).uniform(low[used], high[used], size=(SAMPLES, len(used)))
    if len(used) <= MAX_CORNER_DIMS:
        corners = np.zeros((2 ** len(used), low.size))
        corners[:, used] = np.array(list(itertools.product(*zip(low[used], high[used]))))
        points = np.vstack([corners, points])
    return points[:, None, :]


def predicate_range(part: Any, used: list[int], low: np.ndarray, high: np.ndarray) -> float:
    """max − min of the robustness of ``part`` (a predicate compiled alone, reading the signals
    ``used``) over samples of the box [low, high]; nan where a bound it reads is infinite."""
    if not used or not np.isfinite(low[used]).all() or not np.isfinite(high[used]).all():
        return float("nan")
    rho = np.asarray(part.robustness(box_samples(low, high, used)), dtype=np.float64)
    return float(np.max(rho) - np.min(rho))
