"""The intra-op thread count of a run: measured at its start, not guessed.

Why measure: on a 2-core Xeon one seed with the paper's networks runs 346 env-steps/s on
1 thread and 192 on 2, while 8 seeds batched run faster on 2 (572 vs 465); the crossover
depends on the CPU, the batch, the widths and the number of seeds.  So ``threads = 0``
times a few updates of a throwaway copy of the run's agent at 1 thread and at all cores,
alternating, and keeps 1 unless all cores are clearly faster (medians, ≥ 10 %).
"""
from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import torch

MARGIN = 0.9
"""All cores must take under this fraction of the 1-thread time to be chosen."""


def available_cores() -> int:
    """Cores this process may run on (the affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS/Windows
        return max(1, os.cpu_count() or 1)


def cpu_model(cpuinfo: str = "/proc/cpuinfo") -> str:
    """The CPU's model name (as ``lscpu`` prints it), kept in run.json: training is deterministic
    per seed on one CPU, not across CPUs, and speeds compare only on the same one.  A virtual
    machine's name may hide the generation ("AMD EPYC" is a Zen 2 on one host and a Zen 5 at half
    the env-steps/s on another): a name without a digit gets the CPU's family and model numbers."""
    fields: dict[str, str] = {}
    try:
        with open(cpuinfo, encoding="utf-8", errors="replace") as f:
            for line in f:
                key, _, value = line.partition(":")
                if not key.strip() and fields:
                    break                                   # the first processor's block is enough
                fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    name = fields.get("model name", "")
    if not name:
        return platform.processor() or platform.machine() or "unknown"
    if not any(c.isdigit() for c in name) and fields.get("cpu family") and fields.get("model"):
        return f"{name} (family {fields['cpu family']}, model {fields['model']})"
    return name


def _time_updates(update: Callable[[], Any], threads: int, repeats: int) -> float:
    torch.set_num_threads(threads)
    update()  # warm-up: buffers allocated, kernels chosen
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        update()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def choose_threads(update: Callable[[], Any], *, device: str = "cpu", cores: int | None = None,
                   rounds: int = 3, repeats: int = 5) -> dict[str, Any]:
    """Set torch's thread count to the faster of 1 and ``cores`` for ``update``; say why.

    ``update`` runs one training update on a throwaway agent (it may change that agent).
    Returns the record kept in run.json: the choice, how it was made and the timings.
    """
    cores = available_cores() if cores is None else cores
    if device != "cpu":
        return {"threads": torch.get_num_threads(), "how": f"not measured on {device}"}
    if cores <= 1:
        torch.set_num_threads(1)
        return {"threads": 1, "how": "one core available"}
    one, many = [], []
    for _ in range(rounds):  # alternate, so a burst of load on the machine hits both
        one.append(_time_updates(update, 1, repeats))
        many.append(_time_updates(update, cores, repeats))
    t1, tn = statistics.median(one), statistics.median(many)
    chosen = cores if tn < MARGIN * t1 else 1
    torch.set_num_threads(chosen)
    return {"threads": chosen, "how": "measured",
            "ms_per_update": {"1": round(t1 * 1e3, 3), str(cores): round(tn * 1e3, 3)}}
