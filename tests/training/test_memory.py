"""run.json's peak memory: this process's, and a resumed run keeps the larger of its sessions'."""
from __future__ import annotations

import pytest

from stlc.training.memory import peak_rss_mib, record_peak


def test_the_peak_is_this_process_s_and_never_goes_down() -> None:
    pytest.importorskip("resource")                           # none on Windows: no peak recorded
    now = peak_rss_mib()
    assert now is not None and now > 10                       # a Python with numpy and torch loaded
    assert record_peak({"seeds": [0]}) == {"seeds": [0], "peak_rss_mib": now}
    assert record_peak({"peak_rss_mib": now + 1000.0})["peak_rss_mib"] == now + 1000.0
    assert record_peak({"peak_rss_mib": 1.0})["peak_rss_mib"] == now
    assert record_peak({"peak_rss_mib": "corrupt"})["peak_rss_mib"] == now
