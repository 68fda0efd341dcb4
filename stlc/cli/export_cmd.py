"""``stlc export DIR -o controller.py``: a trained controller as one numpy-only Python module.

The module has ``Controller()`` (``reset(x0)``, ``step(x_k) -> a_k``) and ``act(obs)``, with the
weights, normalisation, delays and spec built in (see :mod:`stlc.policy.export`).
"""
from __future__ import annotations

import argparse
import sys


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "export", help="write a trained controller as a standalone numpy-only module",
        description="Export one seed of a checkpoint as a Python module that imports only numpy: "
                    "Controller().reset(x0), .step(x_k) -> a_k, and act(obs).")
    p.add_argument("run", metavar="DIR", help="a run folder written by stlc train")
    p.add_argument("-o", "--output", required=True, metavar="MODULE.py", help="the module to write")
    p.add_argument("--checkpoint", default="best", metavar="best|latest|STEP",
                   help="which checkpoint (default: best)")
    p.add_argument("--seed", type=int, metavar="K", help="which of the run's seeds (default: the first)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stlc.cli.module_file import module_file, write_module
    from stlc.policy.export import export_source
    from stlc.policy.policy import load_policy

    out = module_file(args.output)
    policy = load_policy(args.run, args.checkpoint, args.seed)
    write_module(out, export_source(policy))
    print(f"{args.run}: wrote {out} ({policy.checkpoint}, step {policy.step}, seed {policy.seed})",
          file=sys.stdout)
    return 0
