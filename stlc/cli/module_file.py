"""The ``-o MODULE.py`` of ``stlc compile`` and ``stlc export``: a file Python can import, written whole.

Both write a module for the user's own code to ``import``; ``my-spec.py`` or ``spec.stl.py``
would be written and then fail at the import, far from the command that made it.
"""
from __future__ import annotations

import keyword
import os
import tempfile
from pathlib import Path

from stlc.errors import UsageError


def module_file(option: str, example: str = "controller.py") -> Path:
    """``option`` as a Path, refused unless its name is a Python identifier (not a keyword:
    ``import class`` fails too) + ``.py``, it is not a directory, and it would not shadow an
    installed module (``numpy.py`` beside the user's code breaks ``import numpy`` there)."""
    import importlib.util

    out = Path(option)
    if out.suffix != ".py" or not out.stem.isidentifier() or keyword.iskeyword(out.stem):
        raise UsageError(f"-o {option}: the module name must be a Python identifier ending "
                         f"in .py, e.g. {example}")
    if out.is_dir():
        raise UsageError(f"-o {option} is a directory; name the module file")
    try:
        found = importlib.util.find_spec(out.stem)
    except (ImportError, ValueError):
        found = None
    origin = getattr(found, "origin", None)
    if found is not None and (origin is None or Path(origin).resolve() != out.resolve()):
        raise UsageError(f"-o {option}: `{out.stem}` is already a module here ({origin or 'built in'}); "
                         f"a {out.name} would shadow it — pick another name, e.g. {example}")
    return out


def write_module(out: Path, source: str) -> None:
    """``source`` into ``out`` (its folders made: ``-o nodes/robot/controller.py`` just works) by a
    temp file and ``os.replace``: an interrupted write never leaves half a module behind."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    except OSError as exc:
        raise UsageError(f"-o {out}: cannot write it: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(source)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, out)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise UsageError(f"-o {out}: cannot write it: {exc.strerror or exc}") from None
