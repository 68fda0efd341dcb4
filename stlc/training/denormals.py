"""Subnormal floats flushed to zero for the length of a run (``TrainConfig.flush_denormal``).

Why: the Adam moments of dead ReLU units get exactly zero gradients and decay through the
subnormal range (below 1.2e-38 for float32) for ~16k updates (β₂ = 0.999), and x86 arithmetic on
subnormals is up to ~100× slower.  A 250k-step robot checkpoint (authors' preset) held 123k
subnormal floats; its sequential update took 4.6 ms with gradual underflow and 2.4–3.1 ms flushed
(2-core Xeon, 1 thread).  The flag lives in the CPU's per-thread control register and also
governs numpy in that thread, so a run sets it on entry and restores the caller's mode on exit.
"""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

import numpy as np
import torch

_HALF_TINY = np.float32(np.finfo(np.float32).tiny) / np.float32(2)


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
