"""Entry points: ``.stl`` text or file → parse → check → :class:`CompiledSpec`.

    >>> spec = loads("signal x\\nspec G[0,2] x <= 1")
    >>> float(spec.robustness([[0.0], [0.5], [0.25]])), spec.horizon
    (0.5, 2)
"""
from __future__ import annotations

import os

from stlc.check.spec import CheckedSpec
from stlc.compile.compiled import CompiledSpec


def compile_spec(checked: CheckedSpec) -> CompiledSpec:
    """Compile a checked spec (the only input the compiler accepts)."""
    if not isinstance(checked, CheckedSpec):
        raise TypeError(f"compile_spec needs a CheckedSpec (from stlc.check), got {type(checked).__name__}")
    return CompiledSpec(checked)


def loads(text: str, filename: str | None = None) -> CompiledSpec:
    """Parse, check and compile spec text; errors are ``SpecError`` s located in ``filename``."""
    from stlc.check.checker import check
    from stlc.errors import SpecError
    from stlc.syntax.parser import parse

    try:
        return compile_spec(check(parse(text, filename)))
    except SpecError as err:
        if isinstance(text, str) and looks_like_a_path(text):   # the usual slip: a path for text
            err.hint = (f"{err.hint}; " if err.hint else "") + (
                f"{text!r} looks like a file path: stlc.load(path) reads a file, stlc.loads(text) "
                "takes the spec's text")
            err.args = (err.render(),)
        raise


def load(path: str | os.PathLike[str]) -> CompiledSpec:
    """Parse, check and compile a ``.stl`` file (plain text, not a 3D mesh)."""
    from stlc.check.checker import check
    from stlc.errors import UsageError
    from stlc.syntax.parser import parse_file

    try:
        module = parse_file(path)
    except UsageError as err:
        if isinstance(path, str) and not looks_like_a_path(path):   # spec text for a path
            raise UsageError(f"{err}; this looks like spec text, not a path: use stlc.loads(text)") from None
        raise
    return compile_spec(check(module))


def names_a_spec_file(text: str) -> bool:
    """One line that ends in .stl or names a file: read as a path where a path or spec text may
    be given (the τd-MDP's ``spec``)."""
    line = text.strip()
    return "\n" not in line and (line.lower().endswith(".stl") or os.path.isfile(line))


def looks_like_a_path(text: str) -> bool:
    """:func:`names_a_spec_file`, or one line that names a folder or has a folder separator and
    no spaces: what a user passes to the wrong one of load/loads (only a hint is drawn from it)."""
    line = text.strip()
    if not line or "\n" in line:
        return False
    return (names_a_spec_file(line) or os.path.exists(line)
            or (any(sep in line for sep in "/\\") and " " not in line))
