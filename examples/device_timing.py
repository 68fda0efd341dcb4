"""Training speed of ``stlc train`` on one device: 1 seed, and 15 seeds batched in one process.

    python examples/device_timing.py --device cuda              # on a GPU machine (the paper's 15 seeds)
    python examples/device_timing.py --device cpu --steps 4000  # the same on this machine, for the ratio

The authors' preset on the paper's task, its warm-up cut to ``--warmup`` steps so the timing is of
learning; an evaluation of one episode every ``--every`` steps gives a rate per interval (the
trainer's own ``steps_per_s``, evaluations excluded), and the median of the rates after the warm-up
is reported.  Prints a markdown table with the device's name, to paste into the README.
"""
from __future__ import annotations

import argparse
import csv
import statistics
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SPEC = HERE.parent / "specs" / "two_wheeled_robot.stl"


def device_name(device: str) -> str:
    import torch

    if device.startswith("cuda"):
        return torch.cuda.get_device_name(torch.device(device))
    for line in Path("/proc/cpuinfo").read_text().splitlines() if Path("/proc/cpuinfo").exists() else []:
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "cpu"


def rate(run: Path, warmup: int) -> float:
    """Median env-steps/s per seed over the evaluation intervals after the warm-up."""
    with open(run / "progress.csv", newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if int(r["step"]) > warmup and r["steps_per_s"]]
    if not rows:
        raise SystemExit(f"{run}: no evaluation after the warm-up; raise --steps")
    return statistics.median(float(r["steps_per_s"]) for r in rows)


def main() -> None:
    import stlc

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cuda")
    parser.add_argument("--steps", type=int, default=8000)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--every", type=int, default=1000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 15], help="batch sizes to time")
    args = parser.parse_args()
    name = device_name(args.device)
    lines = [f"| {name} | seeds batched | env-steps/s per seed | aggregate |", "|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.seeds:
            out = Path(tmp) / f"seeds{n}"
            stlc.train(SPEC, out=out, seeds=range(n), steps=args.steps, preset="authors",
                       device=args.device, learning_starts=args.warmup, eval_every=args.every,
                       eval_episodes=1, checkpoint_every=args.steps)
            per_seed = rate(out, args.warmup)
            lines.append(f"| `--device {args.device}` | {n} | {per_seed:.0f} | {per_seed * n:.0f} |")
            print(lines[-1], flush=True)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
