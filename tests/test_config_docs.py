"""TrainConfig stays readable: grouped, one or two lines a field, the evidence in docs/config.md."""
from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path

from stlc.config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]


def _field_docstrings() -> dict[str, str]:
    tree = ast.parse((ROOT / "stlc" / "config.py").read_text(encoding="utf-8"))
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "TrainConfig")
    docs: dict[str, str] = {}
    for node, after in zip(cls.body, cls.body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            assert isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant), node.target.id
            docs[node.target.id] = str(after.value.value)
    return docs


def test_every_field_has_a_short_docstring() -> None:
    docs = _field_docstrings()
    assert set(docs) == {f.name for f in dataclasses.fields(TrainConfig)}
    long = {name: doc.count("\n") + 1 for name, doc in docs.items() if doc.count("\n") + 1 > 2}
    assert not long, f"more than two lines (the story goes to docs/config.md): {long}"


def test_docs_config_has_every_field_once_in_the_class_order() -> None:
    text = (ROOT / "docs" / "config.md").read_text(encoding="utf-8")
    documented = re.findall(r"^### `(\w+)`$", text, flags=re.MULTILINE)
    assert documented == [f.name for f in dataclasses.fields(TrainConfig)]


def test_the_class_has_its_six_groups_in_order() -> None:
    source = (ROOT / "stlc" / "config.py").read_text(encoding="utf-8")
    groups = re.findall(r"^    # ── ([^─:(]+)", source, flags=re.MULTILINE)
    assert [g.strip() for g in groups] == [
        "The paper's SAC", "The task and its delays", "stlc's method", "Run and evaluation",
        "Execution", "Experimental"]
    headings = re.findall(r"^## (.+)$", (ROOT / "docs" / "config.md").read_text(encoding="utf-8"),
                          flags=re.MULTILINE)
    assert headings == [g.strip() for g in groups]
