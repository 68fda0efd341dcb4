"""The peak resident memory of the training process, for run.json (a user sizing a machine for
many seeds wants it, and a replay buffer that silently grows past the RAM is a crash hours in).

It is the process's high-water mark: a run inside a notebook includes the notebook's own memory,
and a sweep trial on a reused worker (Ray, or the serial engine's one process) the largest of the
trials before it there."""
from __future__ import annotations

import sys


def peak_rss_mib() -> float | None:
    """This process's peak resident set size in MiB so far, or None where the OS does not say.

    ``getrusage``'s ``ru_maxrss`` is in KiB on Linux and in bytes on macOS; Windows has no
    ``resource`` module.
    """
    try:
        import resource
    except ImportError:                      # Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    scale = 1.0 / (1024 * 1024) if sys.platform == "darwin" else 1.0 / 1024
    return round(peak * scale, 1) if peak > 0 else None


def record_peak(info: dict[str, object]) -> dict[str, object]:
    """run.json's entries with ``peak_rss_mib`` raised to this process's peak (a resumed run keeps the
    larger of its sessions')."""
    now = peak_rss_mib()
    if now is None:
        return info
    before = info.get("peak_rss_mib")
    peak = max(now, float(before)) if isinstance(before, (int, float)) else now
    return {**info, "peak_rss_mib": peak}
