"""The ``stlc`` command: dispatch to one module per sub-command, print errors cleanly.

Each sub-command module exposes ``register(subparsers)``; it sets ``func`` on its
parser, which receives the parsed arguments and returns an exit code.  User
mistakes (:class:`~stlc.errors.SpecError`, :class:`~stlc.errors.TraceError`,
:class:`~stlc.errors.UsageError`) print one message and exit 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

# Idle OpenMP threads that spin make torch 10-50x slower whenever another process holds a
# core (measured on a 2-core machine); passive waiting costs ~10% on an idle machine.
# It only takes effect if set before torch is imported, which the CLI does lazily.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
from collections.abc import Sequence

# sub-command modules, in the order `stlc --help` lists them
COMMANDS = ("check", "compile", "train", "sweep", "eval", "plot", "export")


def build_parser() -> argparse.ArgumentParser:
    from stlc import __version__

    parser = argparse.ArgumentParser(
        prog="stlc",
        description="Compile Signal Temporal Logic specs and train delay-aware controllers.",
    )
    parser.add_argument("--version", action="version", version=f"stlc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"stlc.cli.{name}_cmd")
        except ModuleNotFoundError as exc:  # a command not built yet
            if exc.name != f"stlc.cli.{name}_cmd":
                raise
            continue
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from stlc.errors import SpecError, TraceError, UsageError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (SpecError, TraceError, UsageError) as err:
        print(str(err), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `stlc ... | head`: the reader left; say nothing more
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
