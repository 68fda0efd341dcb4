"""Vet the raw text before lark sees it: size, encoding, NULs, Unicode look-alikes.

Lark would report a pasted ``−`` (U+2212) as "unexpected character", which tells a
user nothing; and ``float('١٠')`` is 10.0, so a permissive number pattern would
silently accept Arabic-Indic digits.  Here each such character is named by its code
point, with the ASCII character it was probably meant to be.  Outside comments only
ASCII and the operator aliases ``≤ ≥ ¬ ∧ ∨ → □ ◇`` may appear; comments may hold any
text except NUL and line breaks other than ``\\n``/``\\r\\n`` (those would put our
line numbers out of step with the editor's).

    >>> prepare(b"signal x\\n", "a.stl")
    'signal x\\n'
"""
from __future__ import annotations

import re
import unicodedata

from stlc.errors import Source, Span, SpecEncodingError, SpecError, SpecSyntaxError, raise_all

MAX_SOURCE_BYTES = 1_000_000  # 1 MB: far above any hand-written spec
MAX_REPORTED = 10             # problems listed at once

OPERATOR_ALIASES = "≤≥¬∧∨→□◇"

_SCAN = re.compile(
    r"#[^\n\r\x00\x0b\x0c\x1c-\x1e\x85\u2028\u2029]*"  # a comment: skipped
    r"|\r(?!\n)"                                       # a lone carriage return
    r"|[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]"               # control characters
    rf"|[^\x00-\x7f{OPERATOR_ALIASES}]"                # non-ASCII outside comments
)

# Look-alikes with no NFKC decomposition to ASCII (NFKC handles fullwidth forms).
LOOKALIKES = {
    "\u2212": "-", "\u2010": "-", "\u2011": "-", "\u2012": "-", "\u2013": "-",
    "\u2014": "-", "\u2015": "-", "\ufe63": "-",
    "\u2018": "'", "\u2019": "'", "\u201a": "'", "\u201b": "'", "\u2032": "'",
    "\u201c": '"', "\u201d": '"', "\u201e": '"', "\u2033": '"',
    "\u00d7": "*", "\u2217": "*", "\u22c5": "*", "\u00b7": "*", "\u2219": "*",
    "\u00f7": "/", "\u2215": "/", "\u2044": "/",
    "\u2a7d": "<=", "\u2a7e": ">=", "\u2266": "<=", "\u2267": ">=",
    "\u27e8": "<", "\u27e9": ">", "\u2039": "<", "\u203a": ">",
    "\u21d2": "->", "\u27f6": "->", "\u27f9": "->", "\u2794": "->",
    "\u22c0": "and", "\u22c1": "or", "\u25fb": "G", "\u25fd": "G", "\u25a2": "G",
    "\u25ca": "F", "\u2662": "F", "\u22c4": "F",
    "\u200b": "", "\u200c": "", "\u200d": "", "\u2060": "", "\ufeff": "",
}


def span_at(text: str, start: int, end: int | None = None) -> Span:
    """The span of ``text[start:end]`` (one character by default), lark-style."""
    end = start + 1 if end is None else end
    line = text.count("\n", 0, start) + 1
    column = start - (text.rfind("\n", 0, start) + 1) + 1
    end_line = line + text.count("\n", start, end)
    end_column = end - (text.rfind("\n", 0, end) + 1) + 1
    return Span(line, column, end_line, end_column, start, end)


def prepare(data: str | bytes, filename: str) -> str:
    """The text to parse, or a :class:`SpecError` naming the first problems found."""
    if isinstance(data, (bytes, bytearray, memoryview)):
        text = _decode(bytes(data), filename)
    else:
        text = data
        if len(text) > MAX_SOURCE_BYTES // 4:  # only then can the UTF-8 size exceed it
            big = len(text) > MAX_SOURCE_BYTES  # then skip encoding it: it is too large anyway
            check_size(len(text) if big else len(text.encode("utf-8", "surrogatepass")), filename)
    if text.startswith("\ufeff"):  # a byte-order mark is harmless; drop it
        text = text[1:]
    _scan(text, filename)
    return text


def check_size(size: int, filename: str) -> None:
    """Refuse oversized input before any work is done on it."""
    if size > MAX_SOURCE_BYTES:
        raise SpecSyntaxError(
            f"spec is too large ({size} bytes > {MAX_SOURCE_BYTES}-byte limit)",
            source=Source("", filename),
            hint="spec files are hand-written text; is this the right file?",
        )


def _decode(data: bytes, filename: str) -> str:
    check_size(len(data), filename)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        prefix = data[: exc.start].decode("utf-8")
        text = data.decode("utf-8", errors="replace")
        raise SpecEncodingError(
            f"invalid UTF-8 byte 0x{data[exc.start]:02x} at byte offset {exc.start}",
            span_at(text, len(prefix)),
            Source(text, filename),
            hint="save the spec as UTF-8 text (a binary 3D-mesh .stl file is not a spec)",
        ) from None


def _scan(text: str, filename: str) -> None:
    problems: list[SpecError] = []
    unreported = 0
    for match in _SCAN.finditer(text):
        if match.group().startswith("#"):
            continue
        if len(problems) < MAX_REPORTED:
            problems.append(_describe(text, match.start()))
        else:
            unreported += 1
    if unreported:
        last = problems[-1]
        last.hint = f"{last.hint}; {unreported} more such characters follow"
    raise_all(problems, Source(text, filename))


def _describe(text: str, pos: int) -> SpecEncodingError:
    char = text[pos]
    where = f"at byte offset {len(text[:pos].encode('utf-8', 'surrogatepass'))}"
    span = span_at(text, pos)
    code = f"U+{ord(char):04X}"
    name = unicodedata.name(char, "")
    if char == "\x00":
        return SpecEncodingError(f"NUL character {where}", span,
                                 hint="remove it; a spec is plain text, not a binary file")
    if char == "\r":
        return SpecEncodingError(f"carriage return ({code}) not followed by a newline {where}",
                                 span, hint="end lines with \\n or \\r\\n")
    if ord(char) < 0x20 or char == "\x7f":
        return SpecEncodingError(f"control character {code} {where}", span, hint="remove it")
    label = f"non-ASCII character {code} {name} ({char!r})" if name else f"non-ASCII character {code}"
    return SpecEncodingError(label, span, hint=_suggest(char))


def _suggest(char: str) -> str:
    """The hint for a non-ASCII character: its ASCII twin when it has one."""
    if char in "\u2028\u2029\x85":
        return "end lines with a plain newline (\\n)"
    if char in LOOKALIKES:
        ascii_twin = LOOKALIKES[char]
        return f"use the ASCII {ascii_twin!r} instead" if ascii_twin else "delete this invisible character"
    digit = unicodedata.decimal(char, None)
    if digit is not None:
        return f"numbers use ASCII digits: write {str(digit)!r}"
    folded = unicodedata.normalize("NFKC", char)
    if folded.isascii():
        return f"use the ASCII {folded!r} instead" if folded.strip() else "use an ASCII space"
    if unicodedata.category(char).startswith("Z"):
        return "use an ASCII space"
    return ("names use ASCII letters, digits and '_'; outside comments only ASCII and "
            f"the operators {' '.join(OPERATOR_ALIASES)} are allowed")
