"""Test-wide settings.

Torch runs on one thread in the tests: with two OpenMP threads on a shared
2-core machine, a busy neighbour makes every small op 10-50x slower.
"""
from __future__ import annotations

import pytest


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread():
    try:
        import torch
    except ModuleNotFoundError:  # pragma: no cover
        yield
        return
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)
