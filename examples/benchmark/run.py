"""The whole benchmark in one command: stlc's methods (bench.toml) and the SB3 baselines, on one Ray
cluster, resumable, then its report.

    python examples/benchmark/run.py --out ~/sweeps/bench                    # a local cluster
    python examples/benchmark/run.py --out ~/sweeps/bench --address HOST:PORT   # a running one
    python examples/benchmark/run.py --out ~/sweeps/bench --dry-run          # the commands, nothing run

Both halves skip what is finished and go on from where they stopped (``stlc sweep --resume``;
baselines.py reruns only unfinished trials), so the same command resumes the grid.  One cluster
for both, so that the trials share the cores instead of two schedulers doubling up on them; the
tables and figures are written with report.py at the end (``--readme`` to update README.md).
"""
from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def commands(out: Path, address: str, readme: bool = False) -> list[list[str]]:
    """The two trial runners (run side by side), then the report."""
    python = sys.executable
    return [
        [python, "-m", "stlc.cli.main", "sweep", str(HERE / "bench.toml"), "--out", str(out), "--resume",
         "--address", address],
        [python, str(HERE / "baselines.py"), "--out", str(out), "--address", address],
        [python, str(HERE / "report.py"), str(out)] + (["--readme"] if readme else []),
    ]


def local_cluster() -> str:
    """Start a Ray cluster of this machine's cores (held while this process runs); its address."""
    try:
        import ray
    except ImportError:
        raise SystemExit("the benchmark runs on Ray: pip install -e '.[ray]'") from None
    from stlc.sweep.engines import init_ray

    init_ray(None, print)
    return str(ray.get_runtime_context().gcs_address)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, required=True, help="the grid's folder: OUT/<task>/<method>/seed<k>")
    p.add_argument("--address", default=None, help="a running Ray cluster (default: start one here)")
    p.add_argument("--readme", action="store_true", help="write the tables into README.md at the end")
    p.add_argument("--dry-run", action="store_true", help="print the commands and stop")
    args = p.parse_args(argv)
    out = args.out.expanduser()
    if args.dry_run:
        for command in commands(out, args.address or "<a local cluster>", args.readme):
            print(shlex.join(command))
        return 0
    address = args.address or local_cluster()
    sweep, baselines, report = commands(out, address, args.readme)
    running = [subprocess.Popen(sweep), subprocess.Popen(baselines)]
    codes = [proc.wait() for proc in running]
    if any(codes):
        print(f"the benchmark stopped before the end (stlc sweep exit {codes[0]}, baselines exit "
              f"{codes[1]}); run the same command again to go on", file=sys.stderr)
        return 1
    return subprocess.call(report)


if __name__ == "__main__":
    sys.exit(main())
