"""Raw input: bytes, encodings, NULs, look-alikes, the size cap, parse_file (BAD-INPUTS 1-3, 14)."""
from __future__ import annotations

from pathlib import Path

import pytest

from stlc.errors import SpecEncodingError, SpecError, SpecSyntaxError, UsageError
from stlc.syntax.ast import Module, Name, SignalDecl, SpecDecl
from stlc.syntax.parser import parse, parse_file
from stlc.syntax.source import MAX_SOURCE_BYTES


def test_bytes_are_decoded_as_utf8() -> None:
    assert parse("signal x\nspec □[0,1] x ≤ 1".encode()) == parse("signal x\nspec G[0,1] x <= 1")


@pytest.mark.parametrize("data", [b"\xef\xbb\xbfspec x", "\ufeffspec x"])
def test_a_leading_byte_order_mark_is_ignored(data: str | bytes) -> None:
    assert parse(data) == Module((SpecDecl(Name("x")),))


def test_comments_may_hold_any_unicode() -> None:
    text = "# θ̇ − ١٠ “quotes” 🚀 ｘ\u00a0\nsignal x  # ≤ ± ∞\nspec x"
    assert parse(text).statements == (SignalDecl("x"), SpecDecl(Name("x")))


def test_invalid_utf8_reports_the_byte_offset() -> None:
    data = "signal x\n# é\nspec x <= ".encode() + b"\xc3\x28"
    with pytest.raises(SpecEncodingError, match=f"byte 0xc3 at byte offset {len(data) - 2}") as info:
        parse(data, "bad.stl")
    assert info.value.span is not None and (info.value.span.line, info.value.span.column) == (3, 11)
    assert info.value.location == "bad.stl:3:11"


def test_nul_reports_the_byte_offset_counting_utf8_bytes() -> None:
    with pytest.raises(SpecEncodingError, match="NUL character at byte offset 8"):
        parse("spec ≤\x00")  # 'spec ' is 5 bytes, '≤' is 3


@pytest.mark.parametrize("char, ascii_twin", [
    ("\u2212", "'-'"), ("\u2013", "'-'"), ("\u0661", "'1'"), ("\u06f5", "'5'"), ("\uff10", "'0'"),
    ("\uff58", "'x'"), ("\u00a0", "ASCII space"), ("\u2009", "ASCII space"), ("\u2018", "\"'\""),
    ("\u201d", "'\"'"), ("\u00d7", "'*'"), ("\u00f7", "'/'"), ("\u2a7e", "'>='"), ("\u21d2", "'->'"),
    ("\u22c0", "'and'"), ("\ufeff", "invisible"),
])
def test_lookalikes_are_named_by_code_point_with_their_ascii_twin(char: str, ascii_twin: str) -> None:
    with pytest.raises(SpecEncodingError) as info:
        parse(f"signal x\nspec G[0,5] x <= {char}1")
    code = f"U+{ord(char):04X}"
    assert code in info.value.message and ascii_twin in (info.value.hint or "")


@pytest.mark.parametrize("digits", ["\u0661\u0660", "\uff11\uff10", "\u0967\u0966"])
def test_non_ascii_digits_never_become_numbers(digits: str) -> None:
    assert float(digits) == 10.0  # what a float()-based lexer would silently accept
    with pytest.raises(SpecError, match="DIGIT") as info:  # two characters: SpecErrors
        parse(f"spec G[0,{digits}] x")
    assert all(isinstance(e, SpecEncodingError) for e in info.value.errors)  # type: ignore[attr-defined]


def test_text_at_the_size_cap_parses_and_one_more_byte_does_not() -> None:
    assert parse("#" * MAX_SOURCE_BYTES).statements == ()
    with pytest.raises(SpecSyntaxError, match="too large"):
        parse("#" * MAX_SOURCE_BYTES + "#")


def test_the_cap_counts_utf8_bytes_of_text() -> None:
    with pytest.raises(SpecSyntaxError, match=r"too large \(1000002 bytes"):
        parse("#" + "é" * (MAX_SOURCE_BYTES // 2) + "\n")


def test_parse_file_reads_and_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "a.stl"
    path.write_bytes("signal x\nspec G[0,1] x ≤ 1\n".encode())
    module = parse_file(path)
    assert module.filename == str(path) and len(module.statements) == 2
    with pytest.raises(SpecError, match=r"a\.stl:2:"):
        path.write_text("signal x\nspec G x\n")
        parse_file(str(path))


def test_a_huge_file_is_refused_before_it_is_read(tmp_path: Path) -> None:
    path = tmp_path / "huge.stl"
    with path.open("wb") as handle:
        handle.truncate(100 * 2**20)  # sparse: 100 MB of NULs that are never read
    with pytest.raises(SpecSyntaxError, match=r"too large \(104857600 bytes > 1000000-byte limit\)"):
        parse_file(path)


def test_unreadable_paths_are_usage_errors(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match=r"cannot read spec file .*missing\.stl"):
        parse_file(tmp_path / "missing.stl")
    with pytest.raises(UsageError, match="cannot read spec file"):
        parse_file(tmp_path)


def test_every_syntax_error_is_a_value_error_for_callers() -> None:
    with pytest.raises(ValueError):
        parse(b"\xff")
