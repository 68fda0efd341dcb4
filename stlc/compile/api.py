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
    from stlc.syntax.parser import parse

    return compile_spec(check(parse(text, filename)))


def load(path: str | os.PathLike[str]) -> CompiledSpec:
    """Parse, check and compile a ``.stl`` file (plain text, not a 3D mesh)."""
    from stlc.check.checker import check
    from stlc.syntax.parser import parse_file

    return compile_spec(check(parse_file(path)))
