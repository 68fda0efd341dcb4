"""``stlc compile FILE [--nu N --d D] [--json]``: what the compiler and the τd-MDP will see.

Prints the normalised formula (constants folded, named formulas inlined), the horizon
T = hrz(Φ), and for a fragment spec τ = hrz(φ) + 1, M and the sub-formulae φ_1..φ_M;
with ``--nu/--d`` also the state dimensions of Table I of the paper.  ``--json`` gives
the same as one object (fragment-only values are null outside the fragment).
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from stlc.check.spec import CheckedSpec
from stlc.check.walk import children
from stlc.cli.check_cmd import echo, load_checked
from stlc.cli.module_file import module_file
from stlc.errors import UsageError
from stlc.syntax.ast import Node

#: Larger normalised formulas are summarised instead of printed (see printed()).
MAX_PRINTED_NODES = 100_000


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "compile", help="show the normalised formula, horizon, τ, M and Table I dimensions",
        description="Summarise what stlc compiles from a .stl spec (a text file, not a mesh).")
    parser.add_argument("file", metavar="FILE", help="the .stl spec file")
    parser.add_argument("--nu", type=int, metavar="N", help="n_u, the control input dimension")
    parser.add_argument("--d", type=int, metavar="D",
                        help="d = d_sc^max + d_ca^max, past actions in the extended state")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    # Code generation (issue 3) -- see _generate() below.
    parser.add_argument("-o", "--output", metavar="MODULE.py",
                        help="write a standalone Python module evaluating the spec")
    parser.add_argument("--emit", choices=("python",), help="print the generated module")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.output:
        module_file(args.output)   # before any work: the module must be importable
    dims = _dims_args(args)
    checked = load_checked(args.file)
    if args.output or args.emit:
        return _generate(args, checked)
    info = summary(args.file, checked, dims)
    echo(json.dumps(info, indent=2, ensure_ascii=False) if args.json else render(info))
    return 0


def _dims_args(args: argparse.Namespace) -> tuple[int, int] | None:
    if (args.nu is None) != (args.d is None):
        raise UsageError("--nu and --d go together: Table I needs both n_u and d")
    if args.nu is None:
        return None
    if args.nu < 1:
        raise UsageError(f"--nu must be >= 1 (the control input dimension), got {args.nu}")
    if args.d < 0:
        raise UsageError(f"--d must be >= 0 (d_sc^max + d_ca^max), got {args.d}")
    return args.nu, args.d


def summary(name: str, checked: CheckedSpec, dims: tuple[int, int] | None) -> dict[str, Any]:
    """Everything ``stlc compile`` reports, as JSON-ready values."""
    frag = checked.fragment
    info: dict[str, Any] = {
        "file": name,
        "signals": list(checked.signals),
        "formula": printed(checked.formula),
        "horizon": checked.horizon,
        "fragment": frag is not None,
        "kind": frag.kind if frag else None,
        "outer_end": frag.outer_end if frag else None,
        "tau": frag.tau if frag else None,
        "subformulas": frag.M if frag else None,
        "subformula_texts": [printed(s) for s in frag.subformulas] if frag else None,
        "fragment_problems": [p.message for p in checked.fragment_problems],
    }
    if dims is not None:
        extended, preprocessed = checked.state_dims(*dims) if frag else (None, None)
        info.update(nu=dims[0], d=dims[1], extended_state_dim=extended,
                    preprocessed_state_dim=preprocessed)
    return info


def printed(node: Node) -> str:
    """The printer's text, unless inlining shared named formulas makes it absurdly long.

    The checked formula is a DAG: ``b = a and a``, ``c = b and b``, ... doubles the
    text per line while the evaluators, which share sub-trees, do not care.
    """
    from stlc.syntax.printer import to_text

    if expanded_size(node, MAX_PRINTED_NODES) > MAX_PRINTED_NODES:
        return f"<more than {MAX_PRINTED_NODES:,} nodes once named formulas are inlined>"
    return to_text(node)


def expanded_size(node: Node, cap: int) -> int:
    """Nodes of ``node`` as a tree (a shared sub-tree counts at each use), capped at cap + 1."""
    sizes: dict[int, int] = {}
    stack: list[tuple[Node, bool]] = [(node, False)]
    while stack:
        n, expanded = stack.pop()
        if id(n) in sizes:
            continue
        kids = children(n)
        if kids and not expanded:
            stack.append((n, True))
            stack.extend((k, False) for k in kids if id(k) not in sizes)
            continue
        sizes[id(n)] = min(cap + 1, 1 + sum(sizes[id(k)] for k in kids))
    return sizes[id(node)]


def render(info: dict[str, Any]) -> str:
    """The human-readable form of :func:`summary`."""
    lines = [f"spec:      {info['file']}",
             f"signals:   {', '.join(info['signals'])}  (n_x = {len(info['signals'])})",
             f"formula:   {info['formula']}",
             f"horizon:   T = hrz(Φ) = {info['horizon']}"]
    lines += _fragment_lines(info)
    if "nu" in info:
        lines += [f"Table I (n_u = {info['nu']}, d = {info['d']}):",
                  f"  extended state     τ·n_x + d·n_u   = {_dim(info['extended_state_dim'])}",
                  f"  preprocessed state n_x + M + d·n_u = {_dim(info['preprocessed_state_dim'])}"]
    return "\n".join(lines)


def _fragment_lines(info: dict[str, Any]) -> list[str]:
    if not info["fragment"]:
        return ["fragment:  outside the τd-MDP fragment: " + "; ".join(info["fragment_problems"]),
                "tau, M:    n/a (the τd-MDP needs a fragment spec; `stlc check` shows the fixes)"]
    lines = [f"fragment:  τd-MDP, Φ = {info['kind']}[0,Te] φ with Te = {info['outer_end']}",
             f"tau:       τ = hrz(φ) + 1 = {info['tau']}",
             f"M:         {info['subformulas']} {_plural(info['subformulas'])}"]
    return lines + [f"  φ_{i} = {text}" for i, text in enumerate(info["subformula_texts"], 1)]


def _plural(m: int) -> str:
    return "sub-formula" if m == 1 else "sub-formulae"


def _dim(value: int | None) -> str:
    return "n/a (outside the fragment)" if value is None else str(value)


# ============================================================================ codegen hook
# For the compiler engineer (issue 3): `stlc.compile.codegen` is expected to expose
#     emit_module(checked: CheckedSpec) -> str      # the standalone module's source
# `-o MODULE.py` writes it atomically; `--emit python` prints it.  Until that module
# exists both options stop with a clean "not available" error (exit 2): nothing is
# generated, and nothing pretends to be.
def _generate(args: argparse.Namespace, checked: CheckedSpec) -> int:
    from stlc.compile.codegen import emit_module

    source = emit_module(checked)
    if args.emit:
        echo(source)
    if args.output:
        _write_atomically(Path(args.output), source)
        echo(f"{args.file}: wrote {args.output}")
    return 0


def _write_atomically(path: Path, text: str) -> None:
    """Temp file + os.replace: an interrupted write never leaves half a module behind."""
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise UsageError(f"{path}: cannot write it: {exc.strerror or exc}") from exc
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            out.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise UsageError(f"{path}: cannot write it: {exc.strerror or exc}") from exc


# ========================================================================== end of hook
