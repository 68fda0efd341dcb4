"""``stlc compile FILE [--nu N --d D] [--json]``: what the compiler and the τd-MDP will see.

Prints the normalised formula (constants folded, named formulas inlined), the horizon
T = hrz(Φ), and for a fragment spec τ = hrz(φ) + 1, M and the sub-formulae φ_1..φ_M;
with ``--nu/--d`` also the state dimensions of Table I of the paper.  ``--json`` gives
the same as one object (fragment-only values are null outside the fragment).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from stlc.check.spec import CheckedSpec
from stlc.cli.check_cmd import echo, load_checked
from stlc.cli.module_file import module_file, write_module
from stlc.syntax.printer import printed


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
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
        module_file(args.output, "robot_spec.py")   # before any work: the module must be importable
    dims = _dims_args(args)
    checked = load_checked(args.file)
    if args.output or args.emit:
        return _generate(args, checked)
    info = summary(args.file, checked, dims)
    echo(json.dumps(info, indent=2, ensure_ascii=False) if args.json else render(info))
    return 0


def _dims_args(args: argparse.Namespace) -> tuple[int, int] | None:
    from stlc.cli.check_cmd import dims_args

    return dims_args(args)


def summary(name: str, checked: CheckedSpec, dims: tuple[int, int] | None) -> dict[str, Any]:
    """Everything ``stlc compile`` reports, as JSON-ready values."""
    frag = checked.tau_d          # the spec's own fragment, or its exact unrolling
    info: dict[str, Any] = {
        "file": name,
        "signals": list(checked.signals),
        "formula": printed(checked.formula),
        "horizon": checked.horizon,
        "fragment": frag is not None,
        "unrolled": checked.unrolled is not None,
        "unrolled_formula": printed(frag.formula) if frag is not None and checked.unrolled is not None else None,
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
    lines = [f"fragment:  outside as written, unrolled exactly: Φ' = {info['kind']}[0,Te] φ' with "
             f"Te = {info['outer_end']}" if info["unrolled"] else
             f"fragment:  τd-MDP, Φ = {info['kind']}[0,Te] φ with Te = {info['outer_end']}",
             f"tau:       τ = hrz(φ) + 1 = {info['tau']}",
             f"M:         {info['subformulas']} {_plural(info['subformulas'])}"]
    return lines + [f"  φ_{i} = {text}" for i, text in enumerate(info["subformula_texts"], 1)]


def _plural(m: int) -> str:
    return "sub-formula" if m == 1 else "sub-formulae"


def _dim(value: int | None) -> str:
    return "n/a (outside the fragment)" if value is None else str(value)


def _generate(args: argparse.Namespace, checked: CheckedSpec) -> int:
    from stlc.compile.codegen import emit_module

    source = emit_module(checked)
    if args.emit:
        echo(source)
    if args.output:
        write_module(Path(args.output), source)
        echo(f"{args.file}: wrote {args.output}")
    return 0


