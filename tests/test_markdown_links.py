"""Every relative link of the repository's Markdown files points at a file or folder that exists
(sweep files move to archive/, results folders get renamed: a stale link is a newcomer's dead end)."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIP = {".venv", ".git", "node_modules", "runs"}
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def markdown_files() -> list[Path]:
    return sorted(p for p in ROOT.rglob("*.md") if not SKIP & set(p.relative_to(ROOT).parts))


@pytest.mark.parametrize("md", markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(md: Path) -> None:
    targets = [m.group(1) for m in LINK.finditer(md.read_text(encoding="utf-8"))]
    dead = [t for t in targets if not t.startswith(("http:", "https:", "mailto:")) and not (md.parent / t).exists()]
    assert not dead, f"{md.relative_to(ROOT)}: dead links {dead}"
