"""``stlc check FILE``: is the spec valid, is it in the τd-MDP fragment, and if not, why.

Exit 0 for a valid spec (in the fragment or not: general STL is valid input), 2 for an
invalid one or a file that cannot be read; every message is printed without a
traceback by :mod:`stlc.cli.main`.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TextIO

from stlc.check.spec import CheckedSpec
from stlc.errors import SpecError, SpecErrors, UsageError
from stlc.syntax.ast import Module


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "check", help="check a .stl spec: valid or not, in the τd-MDP fragment or not, and why",
        description="Check a .stl spec (a text file, not a 3D mesh). Exit 0 when the spec is "
                    "valid, 2 when it is not; the output says whether the τd-MDP can use it.")
    parser.add_argument("file", metavar="FILE", help="the .stl spec file")
    parser.add_argument("--json", action="store_true",
                        help="the verdict as JSON on stdout, errors included (for editors and CI)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.json:
        return _run_json(args.file)
    checked = load_checked(args.file)
    echo("\n".join(summary_lines(args.file, checked)))
    return 0


def _run_json(path: str) -> int:
    """One JSON object whatever the spec holds: a spec error is data here, not a message on
    stderr (a file that cannot be read still is one: there is no spec to speak of)."""
    import json

    try:
        checked = load_checked(path)
    except SpecError as err:
        errors = err.errors if isinstance(err, SpecErrors) else [err]
        echo(json.dumps({"file": path, "valid": False, "errors": [diagnostic(e) for e in errors]},
                        indent=2, ensure_ascii=False))
        return 2
    frag = checked.fragment
    echo(json.dumps({
        "file": path, "valid": True, "in_fragment": frag is not None, "horizon": checked.horizon,
        "fragment": None if frag is None else {"kind": frag.kind, "outer_end": frag.outer_end,
                                               "tau": frag.tau, "M": frag.M},
        "fragment_problems": [diagnostic(p) for p in checked.fragment_problems or []],
    }, indent=2, ensure_ascii=False))
    return 0


def diagnostic(err: SpecError) -> dict[str, object]:
    """A problem as an editor wants it: the message, 1-based start and end, the hint."""
    span = err.span
    where = {} if span is None else {"line": span.line, "column": span.column,
                                     "end_line": span.end_line, "end_column": span.end_column}
    return {"message": err.message, **where, "hint": err.hint}


def summary_lines(name: str, checked: CheckedSpec) -> list[str]:
    """The verdict line, then details (fragment numbers, or each reason with its caret)."""
    frag = checked.fragment
    if frag is not None:
        return [f"{name}: valid spec; in the τd-MDP fragment",
                f"  Φ = {frag.kind}[0,{frag.outer_end}] φ: horizon T = {checked.horizon}, "
                f"τ = {frag.tau}, M = {frag.M}"]
    problems = checked.fragment_problems
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    lines = [f"{name}: valid spec; outside the τd-MDP fragment: {problems[0].message}{more}",
             f"  horizon T = {checked.horizon}; general STL evaluators accept it, the τd-MDP "
             "does not"]
    lines += [note(p) for p in problems]
    return lines


def note(problem: SpecError) -> str:
    """A fragment problem rendered as a note: the spec is valid, so it is no error."""
    first, _, rest = problem.render().partition("\n")
    first = first.replace(": error: ", ": note: ", 1)
    return first + ("\n" + rest if rest else "")


def load_checked(path: str) -> CheckedSpec:
    """Read, parse and check FILE; file-system trouble becomes a clean UsageError."""
    from stlc.check.checker import check

    return check(read_module(path))


def read_module(path: str) -> Module:
    """Parse FILE; the syntax stage owns decoding, the size cap and unreadable files."""
    from stlc.syntax.parser import parse_file  # lark loads only when a command runs

    file = Path(path)
    if file.is_dir():
        raise UsageError(f"{path}: is a directory, not a spec file")
    if not file.exists():
        raise UsageError(f"{path}: no such file")
    return parse_file(path)


def echo(text: str, stream: TextIO | None = None) -> None:
    """print(), but a terminal that cannot show τ or φ gets '?' instead of a traceback."""
    stream = stream or sys.stdout
    try:
        print(text, file=stream)
    except UnicodeEncodeError:
        encoding = stream.encoding or "ascii"
        print(text.encode(encoding, "replace").decode(encoding), file=stream)
