"""The newest-packet rule of the delay line, by brute force (the reference the fast paths are tested against)."""
from __future__ import annotations

import numpy as np


def latest_index(delays: np.ndarray) -> list[int]:
    """j(t) = max{k ≤ t : k + D_k ≤ t} at each t (the decision whose action is applied), −1 where
    nothing has arrived; ``delays[k]`` is decision k's total delay."""
    out = []
    for t in range(len(delays)):
        arrived = [k for k in range(t + 1) if k + delays[k] <= t]
        out.append(max(arrived) if arrived else -1)
    return out


def latest_packet(actions: np.ndarray, delays: np.ndarray, idle: float) -> list[float]:
    """The applied inputs under that rule: u_t = a_{j(t)}, ``idle`` before the first arrival."""
    return [actions[j] if j >= 0 else idle for j in latest_index(delays)]
