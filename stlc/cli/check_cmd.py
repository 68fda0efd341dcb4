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


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "check", help="check a .stl spec: valid or not, in the τd-MDP fragment or not, and why",
        description="Check a .stl spec (a text file, not a 3D mesh). Exit 0 when the spec is "
                    "valid, 2 when it is not; the output says whether the τd-MDP can use it.")
    parser.add_argument("file", metavar="FILE", help="the .stl spec file")
    parser.add_argument("--json", action="store_true",
                        help="the verdict as JSON on stdout, errors included (for editors and CI)")
    parser.add_argument("--nu", type=int, metavar="N", help="n_u, for the state dimensions of Table I")
    parser.add_argument("--d", type=int, metavar="D", help="d = d_sc^max + d_ca^max, with --nu")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    dims = dims_args(args)
    if args.json:
        return _run_json(args.file, dims)
    checked = load_checked(args.file)
    echo("\n".join(summary_lines(args.file, checked, dims)))
    return 0


def dims_args(args: argparse.Namespace) -> tuple[int, int] | None:
    """(n_u, d) from ``--nu``/``--d`` (both or neither), checked."""
    if (args.nu is None) != (args.d is None):
        raise UsageError("--nu and --d go together: Table I needs both n_u and d")
    if args.nu is None:
        return None
    if args.nu < 1:
        raise UsageError(f"--nu must be >= 1 (the control input dimension), got {args.nu}")
    if args.d < 0:
        raise UsageError(f"--d must be >= 0 (d_sc^max + d_ca^max), got {args.d}")
    return args.nu, args.d


def unrolled_info(checked: CheckedSpec, dims: tuple[int, int] | None = None) -> dict[str, object] | None:
    """The exact unrolling the τd-MDP uses for a spec outside the fragment as written (JSON-ready)."""
    frag = checked.unrolled
    if frag is None:
        return None
    from stlc.syntax.printer import to_text

    info: dict[str, object] = {
        "formula": to_text(frag.formula), "kind": frag.kind, "outer_end": frag.outer_end,
        "tau": frag.tau, "M": frag.M, "horizon": checked.horizon,
        "subformulas": [to_text(s) for s in frag.subformulas]}
    if dims is not None:
        info["extended_state_dim"], info["preprocessed_state_dim"] = checked.state_dims(*dims)
    return info


def unrolled_line(checked: CheckedSpec) -> str:
    """One line naming what the τd-MDP trains on when the spec is unrolled (train, sweep, check)."""
    from stlc.check.unroll import summary_line

    return summary_line(checked)


def _run_json(path: str, dims: tuple[int, int] | None = None) -> int:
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
    report: dict[str, object] = {
        "file": path, "valid": True, "in_fragment": frag is not None,
        "tau_d": checked.tau_d is not None, "horizon": checked.horizon,
        "fragment": None if frag is None else {"kind": frag.kind, "outer_end": frag.outer_end,
                                               "tau": frag.tau, "M": frag.M},
        "unrolled": unrolled_info(checked, dims),
        "fragment_problems": [diagnostic(p) for p in checked.fragment_problems or []],
    }
    if dims is not None and checked.tau_d is not None:
        report["extended_state_dim"], report["preprocessed_state_dim"] = checked.state_dims(*dims)
    echo(json.dumps(report, indent=2, ensure_ascii=False))
    return 0


def diagnostic(err: SpecError) -> dict[str, object]:
    """A problem as an editor wants it: the message, 1-based start and end, the hint."""
    span = err.span
    where = {} if span is None else {"line": span.line, "column": span.column,
                                     "end_line": span.end_line, "end_column": span.end_column}
    return {"message": err.message, **where, "hint": err.hint}


#: characters of Φ' that ``stlc check`` prints (``--json`` gives all of it)
SHOWN = 300


def summary_lines(name: str, checked: CheckedSpec, dims: tuple[int, int] | None = None) -> list[str]:
    """The verdict line, then details (fragment numbers, or each reason with its caret)."""
    frag = checked.fragment
    table = _dims_line(checked, dims)
    if frag is not None:
        return [f"{name}: valid spec; in the τd-MDP fragment",
                f"  Φ = {frag.kind}[0,{frag.outer_end}] φ: horizon T = {checked.horizon}, "
                f"τ = {frag.tau}, M = {frag.M}", *table]
    problems = checked.fragment_problems
    if checked.unrolled is not None:
        from stlc.syntax.printer import to_text

        text = to_text(checked.unrolled.formula)
        if len(text) > SHOWN:
            text = text[:SHOWN] + f" … ({len(text):,} characters; --json gives all)"
        return ([f"{name}: valid spec; {unrolled_line(checked)}",
                 f"  Φ' = {text}"] + table +
                ["  the τd-MDP, `stlc train` and `stlc sweep` take the spec as written and train on Φ' "
                 "(equal robustness and verdicts); as written:"] + [note(p) for p in problems])
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    lines = [f"{name}: valid spec; outside the τd-MDP fragment: {problems[0].message}{more}",
             f"  horizon T = {checked.horizon}; general STL evaluators accept it, the τd-MDP "
             "does not"]
    lines += [note(p) for p in problems]
    return lines


def _dims_line(checked: CheckedSpec, dims: tuple[int, int] | None) -> list[str]:
    if dims is None or checked.tau_d is None:
        return []
    extended, preprocessed = checked.state_dims(*dims)
    return [f"  Table I (n_u = {dims[0]}, d = {dims[1]}): extended state τ·n_x + d·n_u = {extended}, "
            f"preprocessed n_x + M + d·n_u = {preprocessed}"]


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
