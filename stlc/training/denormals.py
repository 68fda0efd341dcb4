"""Subnormal floats flushed to zero for the length of a run (``TrainConfig.flush_denormal``).

Why: the Adam moments of dead ReLU units get exactly zero gradients and decay through the
subnormal range (below 1.2e-38 for float32) for ~16k updates (β₂ = 0.999), and x86 arithmetic on
subnormals is up to ~100× slower.  Measured on a 2-core Xeon, 1 thread: a 250k-step robot
checkpoint (authors' preset) held 123k subnormal floats, and its sequential update took 4.6 ms
with gradual underflow against 2.4–3.1 ms flushed; the two Section V trials of the sweep went from
≈ 180 to ≈ 310–360 env-steps/s each when resumed flushed.

The flag lives in each thread's CPU control register and also governs numpy in that thread.  A
run sets it in its own thread on entry and restores that thread's mode on exit.  Worker threads
inherit the mode of the thread that starts them: torch's intra-op pool started during a run
(``threads`` > 1) keeps flushing after it; one started before keeps gradual underflow.  Sweeps and
the default measured choice mostly run one thread, where neither matters.
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import torch

_HALF_TINY = np.array([0x00400000], dtype=np.uint32).view(np.float32)[0]
"""Half the smallest normal float32, built from its bits (arithmetic would give 0 when flushing)."""


def flushing() -> bool:
    """Whether this thread flushes subnormals to zero now (a subnormal operand reads as 0)."""
    with np.errstate(all="ignore"):
        return bool(np.float32(_HALF_TINY) * np.float32(1.0) == 0)


@contextmanager
def denormals_flushed(on: bool) -> Iterator[bool]:
    """Flush subnormals (``on``) or keep gradual underflow inside the block; yields whether
    flushing is in effect (False also where the CPU cannot flush); the caller's mode is restored."""
    before = flushing()
    supported = torch.set_flush_denormal(on)
    try:
        yield bool(on and supported)
    finally:
        torch.set_flush_denormal(before)
