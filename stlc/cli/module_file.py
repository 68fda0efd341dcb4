"""The ``-o MODULE.py`` of ``stlc compile`` and ``stlc export``: a file Python can import.

Both write a module for the user's own code to ``import``; ``my-spec.py`` or ``spec.stl.py``
would be written and then fail at the import, far from the command that made it.
"""
from __future__ import annotations

from pathlib import Path

from stlc.errors import UsageError


def module_file(option: str) -> Path:
    """``option`` as a Path, refused unless its name is a Python identifier + ``.py`` and it is
    not a directory."""
    out = Path(option)
    if out.suffix != ".py" or not out.stem.isidentifier():
        raise UsageError(f"-o {option}: the module name must be a Python identifier ending "
                         "in .py, e.g. controller.py")
    if out.is_dir():
        raise UsageError(f"-o {option} is a directory; name the module file")
    return out
