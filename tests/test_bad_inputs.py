"""BAD-INPUTS.md, end to end: one test (or a small parametrised group) per row.

Each test goes through the surface a user touches: ``stlc ...`` run in-process via
``stlc.cli.main.main`` (a few in a real process), the Python API for traces, the
``TauDMDP`` constructor for environments.  Spec errors must exit 2 with no traceback,
name the problem at ``file:line:col``, quote the line with a caret under the column,
and give a hint.  The detailed per-stage tests live in tests/syntax, tests/check,
tests/compile, tests/env, tests/train and tests/cli; the comments point at them.

The training rows (19-25) use a shrunken robot spec (T = 12, so an episode is 12
steps) and 16-unit networks: each run takes well under a second.  The plant rows (26-28)
write a user's plant module into the current folder and name it with ``--env module:...``.
"""
from __future__ import annotations

import errno
import hashlib
import importlib.util
import io
import json
import os
import pickle
import re
import shutil
import signal
import subprocess
import sys
import tokenize
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:0] = [str(HERE / "env"), str(HERE / "train")]  # plants.py (tests/env) helpers

import stlc  # noqa: E402
import stlc.cli.train_cmd  # noqa: E402  (imported up front: row 14 measures memory)
import stlc.env  # noqa: E402  (registers stlc/TwoWheeledRobot-v0)
import stlc.training.loop  # noqa: E402
import stlc.training.run_setup  # noqa: E402
from stlc.cli.main import main  # noqa: E402
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch  # noqa: E402
from stlc.env.taud_mdp import TauDMDP  # noqa: E402
from stlc.errors import (  # noqa: E402
    SpecEncodingError,
    SpecError,
    SpecNameError,
    SpecSyntaxError,
    SpecTooDeepError,
    SpecValueError,
    TraceError,
)
from stlc.training import checkpoint  # noqa: E402
from tests.short_spec import SHORT_ROBOT_SPEC, SMALL_ROBOT_SPEC  # noqa: E402

from plants import Integrator  # noqa: E402

PENDULUM = ROOT / "specs" / "pendulum_swing_up.stl"
XY = "signal x, y\n"


# ============================================================================ helpers
def stlc_cli(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str, str]:
    """``stlc ARGV`` in-process: (exit code, stdout, stderr); never a traceback."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def write_spec(tmp_path: Path, text: str | bytes, name: str = "spec.stl") -> Path:
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    return path


CARET = re.compile(r"^    [ \t]*\^~*$")


def header_at(err: str, path: Path, line: int, col: int, kind: str = "error") -> str:
    """The ``path:line:col: error: ...`` line of ``err``."""
    head = f"{path}:{line}:{col}: {kind}: "
    found = [text for text in err.splitlines() if text.startswith(head)]
    assert found, f"no {head!r} in:\n{err}"
    return found[0]


def assert_located(err: str, path: Path, line: int, col: int, quoted: str | None = None,
                   kind: str = "error") -> None:
    """``path:line:col: error:`` then the source line, then a caret under column ``col``."""
    lines = err.splitlines()
    at = lines.index(header_at(err, path, line, col, kind))
    assert len(lines) > at + 2 and lines[at + 1].startswith("    "), err
    assert CARET.match(lines[at + 2]), f"no caret line under {lines[at]!r}:\n{err}"
    if quoted is not None:  # a short line is quoted whole, the caret exactly under the column
        assert lines[at + 1] == "    " + quoted
        assert lines[at + 2].index("^") == 4 + col - 1


def spec_error(capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str | bytes,
               cls: type[SpecError] = SpecError) -> tuple[Path, str]:
    """``stlc check`` on a bad spec: exit 2, nothing on stdout, and the very message
    ``stlc.load`` raises (the CLI prints the error; it does not reword it)."""
    path = write_spec(tmp_path, text)
    code, out, err = stlc_cli(capsys, "check", path)
    assert code == 2 and out == "", err
    with pytest.raises(cls) as raised:
        stlc.load(path)
    assert str(raised.value) == err.rstrip("\n")
    return path, err


def hint_of(err: str) -> str:
    hints = [line for line in err.splitlines() if line.startswith("hint: ")]
    assert hints, f"no hint in:\n{err}"
    return "\n".join(hints)


# ============================================================================ spec text
# detailed: tests/syntax/test_errors.py (+ golden/), tests/check/test_golden.py (+ golden/)

@pytest.mark.parametrize("text", ["", "# only\n# comments\n", "\n   \n\n", "signal x\n# no spec\n"],
                         ids=["empty", "comments", "blank_lines", "signals_only"])
def test_row01_empty_file_says_no_spec(capsys, tmp_path, text):
    path, err = spec_error(capsys, tmp_path, text)
    # nothing to point at: the location is the file itself, and the hint shows a spec
    assert err.startswith(f"{path}: error: no `spec` statement\n")
    assert "hint: a file needs exactly one, e.g. `spec G[0,10] x <= 1`" in err


@pytest.mark.parametrize("data,line,col,message,hint", [
    (b"signal x\nspec x <= \xff1\n", 2, 11, "invalid UTF-8 byte 0xff at byte offset 19",
     "save the spec as UTF-8 text"),
    # the offset counts bytes (the comment's é is two), the column counts characters
    (b"# h\xc3\xa9\nsignal x\nspec x <= \xff\n", 3, 11,
     "invalid UTF-8 byte 0xff at byte offset 25", "save the spec as UTF-8 text"),
    (b"signal x\nspec G[0,5] x \xe2\x89", 2, 15, "invalid UTF-8 byte 0xe2 at byte offset 23",
     "save the spec as UTF-8 text"),
    ("signal x\nspec x <= 1\x00\n", 2, 12, "NUL character at byte offset 20", "remove it"),
    ("signal x\n# \x00\nspec x <= 1\n", 2, 3, "NUL character at byte offset 11", "remove it"),
    (b"solid cube\n\xff\xfe\x00\x01", 2, 1, "invalid UTF-8 byte 0xff at byte offset 11",
     "a binary 3D-mesh .stl file is not a spec"),
], ids=["invalid_byte", "offset_in_bytes", "truncated_utf8", "nul", "nul_in_comment", "binary_mesh"])
def test_row02_non_utf8_and_nul_give_the_byte_offset(capsys, tmp_path, data, line, col, message, hint):
    path, err = spec_error(capsys, tmp_path, data, SpecEncodingError)
    assert message in header_at(err, path, line, col)
    assert_located(err, path, line, col)
    assert hint in hint_of(err)


@pytest.mark.parametrize("text,line,col,message,hint", [
    (XY + "spec G[0,5] x <= \u22121\n", 2, 18, "non-ASCII character U+2212 MINUS SIGN ('\u2212')",
     "use the ASCII '-' instead"),
    (XY + "spec G[0,\u0661\u0660] x <= 1\n", 2, 10,
     "non-ASCII character U+0661 ARABIC-INDIC DIGIT ONE ('\u0661')", "numbers use ASCII digits: write '1'"),
    (XY + "const c = \u0661\u0660\nspec G[0,5] x <= c\n", 2, 11,
     "non-ASCII character U+0661 ARABIC-INDIC DIGIT ONE", "numbers use ASCII digits: write '1'"),
    (XY + "spec G[0,5] \uff58 <= 1\n", 2, 13,
     "non-ASCII character U+FF58 FULLWIDTH LATIN SMALL LETTER X", "use the ASCII 'x' instead"),
    (XY + "spec G[0,5] x \u2a7d 1\n", 2, 15,
     "non-ASCII character U+2A7D LESS-THAN OR SLANTED EQUAL TO", "'<='"),
    (XY + "spec G[0,5]\u00a0x <= 1\n", 2, 12, "non-ASCII character U+00A0 NO-BREAK SPACE",
     "use an ASCII space"),
    (XY + "spec G[0,5] x\u200b <= 1\n", 2, 14, "non-ASCII character U+200B ZERO WIDTH SPACE",
     "delete this invisible character"),
], ids=["minus_sign", "arabic_indic_interval", "arabic_indic_const", "fullwidth_x",
        "slanted_le", "no_break_space", "zero_width_space"])
def test_row03_unicode_lookalikes_name_the_code_point(capsys, tmp_path, text, line, col, message, hint):
    path, err = spec_error(capsys, tmp_path, text)
    assert message in header_at(err, path, line, col)
    source_line = text.splitlines()[line - 1]
    assert_located(err, path, line, col, source_line)
    assert hint in hint_of(err)


def test_row03_arabic_digits_are_never_read_as_numbers():
    # float('١٠') is 10.0: a permissive number rule would accept this spec with T = 10
    assert float("\u0661\u0660") == 10.0
    with pytest.raises(SpecError, match="U\\+0661 ARABIC-INDIC DIGIT ONE"):
        stlc.loads(XY + "spec G[0,\u0661\u0660] x <= 1\n")
    # the operator aliases stay valid: ≤ is `<=`
    assert stlc.loads(XY + "spec G[0,5] x \u2264 1\n").horizon == 5


LARK_TOKEN_NAMES = re.compile(r"\b(LPAR|RPAR|LSQB|RSQB|COMMA|NAME|NUMBER|SIGNED_NUMBER|_NL|\$END)\b"
                              r"|Unexpected token|UnexpectedToken|UnexpectedCharacters")


@pytest.mark.parametrize("text,line,col,message,hint", [
    (XY + "spec G x <= 1\n", 2, 8,
     "missing interval: expected an interval like [0, 10] after 'G', found name 'x'",
     "temporal operators take integer step bounds"),
    (XY + "spec x <= 1 U y <= 2\n", 2, 15,
     "missing interval: expected an interval like [0, 10] after 'U', found name 'y'", "G[0, 10]"),
    (XY + "spec G[0,] x <= 1\n", 2, 10,
     "missing interval bound: expected an interval bound (a number or a constant name), found ']'",
     "an interval has two bounds, e.g. [0, 10]"),
    (XY + "spec G[0,10] (x <= 1 and y <= 2\n", 2, 14, "unclosed parenthesis", "add the ')'"),
    (XY + "spec G[0,5] x <= 1)\n", 2, 19, "unmatched ')'", "remove it, or add the '(' it closes"),
    (XY + "spec G[0,5] x <= 1 y <= 2\n", 2, 20,
     "missing operator: expected an operator or the end of the line, found name 'y'",
     "join formulas with 'and' or 'or'"),
    # the message alone says it all: no hint (as for 8 other generic cases in tests/syntax/golden)
    (XY + "spec G[0,5] x <= * 2\n", 2, 18, "expected an expression, found '*'", None),
    (XY + "spec G[0,5] x = 1\n", 2, 15, "'=' is not a comparison", "compare with <=, <, >= or >"),
    (XY + "G[0,5] x <= 1\n", 2, 2, "missing 'spec' or '='", "write the specification as 'spec <formula>'"),
    (XY + "spec G{0,5} x <= 1\n", 2, 7, "unexpected character '{': expected an interval like [0, 10]",
     "intervals are written [a, b]"),
], ids=["missing_interval", "until_without_interval", "missing_bound", "unclosed_paren",
        "unmatched_paren", "missing_operator", "operator_for_operand", "single_equals",
        "missing_spec_keyword", "braces"])
def test_row04_syntax_errors_say_what_was_expected_in_words(capsys, tmp_path, text, line, col,
                                                            message, hint):
    path, err = spec_error(capsys, tmp_path, text, SpecSyntaxError)
    assert message in header_at(err, path, line, col)
    assert_located(err, path, line, col, text.splitlines()[line - 1])
    assert not LARK_TOKEN_NAMES.search(err), err
    if hint is not None:
        assert hint in hint_of(err)


@pytest.mark.parametrize("text,line,col,rule,rewrite", [
    (XY + "spec G[0,10] (not G[0,3] x <= 1)\n", 2, 15, "rule φ ::= G[ts,te] ϕ",
     "push the negation inside: write `F[0,3] not (x <= 1)`"),
    (XY + "spec G[5,20] (F[0,3] x <= 1 and F[0,3] y <= 1)\n", 2, 7, "rule Φ ::= G[0,Te] φ",
     "shift the sub-formulae instead: `G[0,15] (F[5,8] (x <= 1) and F[5,8] (y <= 1))` is equivalent"),
    (XY + "spec G[0,20] (F[0,3] x > 1 implies G[0,5] y < 0)\n", 2, 15, "only and/or combine them",
     "`a implies b` is `not a or b`: write `G[0,3] not (x > 1) or G[0,5] y < 0`"),
    (XY + "spec G[0,9] F[0,3] x > 0 and G[0,9] F[0,3] y < -1\n", 2, 6, "rule Φ ::= G[0,Te] φ",
     "G distributes over `and`: write `G[0,9] (F[0,3] x > 0 and F[0,3] y < -1)`"),
    (XY + "spec x <= 1\n", 2, 6, "has no temporal operator",
     "wrap it as `G[0,0] G[0,0] (x <= 1)`"),
    (XY + "spec G[0,10] G[0,5] F[0,3] x > 0\n", 2, 21, "nested temporal operator",
     "stlc unrolls it exactly into the fragment"),
], ids=["negated_G", "outer_starts_late", "implies", "outer_and", "no_temporal", "nested"])
def test_row05_outside_the_fragment_names_the_rule_and_the_rewrite(capsys, tmp_path, text, line,
                                                                   col, rule, rewrite):
    path = write_spec(tmp_path, text)
    # `stlc check`: valid STL, so exit 0; it names the rule and the rewrite, and the exact
    # unrolling the τd-MDP takes instead (issue 29)
    code, out, _ = stlc_cli(capsys, "check", path)
    assert code == 0 and "valid spec; outside the τd-MDP fragment as written; unrolled exactly" in out
    assert rule in header_at(out, path, line, col, kind="note") and f"hint: {rewrite}" in out
    assert_located(out, path, line, col, text.splitlines()[line - 1], kind="note")
    checked = stlc.load(path).checked
    assert checked.require_fragment() is checked.unrolled is not None   # what TauDMDP trains on


def test_row05_a_spec_too_large_to_unroll_is_refused_by_train(capsys, tmp_path):
    text = XY + "spec G[0,900] F[0,99] G[0,50] (x >= 0 or F[0,3] y >= 1)\n"
    line, col, rule, rewrite = 2, 23, "nested temporal operator", "stlc unrolls it exactly"
    path = write_spec(tmp_path, text)
    code, out, _ = stlc_cli(capsys, "check", path)
    assert code == 0 and "valid spec; outside the τd-MDP fragment: nested" in out
    assert "more than 512 sub-formulae" in out and "M = 10,200" in out
    # `stlc train` needs the fragment: exit 2 with the same rule, caret and rewrite
    code, _, err = stlc_cli(capsys, "train", path, "--out", tmp_path / "run")
    assert code == 2 and rule in err and f"hint: {rewrite}" in err
    assert_located(err, path, line, col, text.splitlines()[line - 1])
    assert not (tmp_path / "run").exists() and "more than 512 sub-formulae" in err
    with pytest.raises(SpecError, match="more than 512"):  # what the Python API's TauDMDP raises (row 17)
        stlc.load(path).checked.require_fragment()


@pytest.mark.parametrize("text,line,col,message,hint", [
    (XY + "spec G[10,0] x <= 1\n", 2, 7, "interval [10, 0] is reversed: its start is after its end",
     "write [0, 10]"),
    (XY + "const a = 10\nspec F[a,0] x <= 1\n", 3, 7, "interval [a, 0] (= [10, 0]) is reversed",
     "write [0, a]"),
    (XY + "spec G[-1,5] x <= 1\n", 2, 8, "interval bound -1 is negative", "write [0, 5]"),
    (XY + "spec G[0,1.5] x <= 1\n", 2, 10, "interval bound 1.5 is not an integer",
     "write [0, 1] or [0, 2]"),
], ids=["reversed", "reversed_via_const", "negative", "fractional"])
def test_row06_bad_intervals(capsys, tmp_path, text, line, col, message, hint):
    path, err = spec_error(capsys, tmp_path, text, SpecValueError)
    assert message in header_at(err, path, line, col)
    assert_located(err, path, line, col, text.splitlines()[line - 1])
    assert hint in hint_of(err)


UNITS = "check the units (bounds are steps, not seconds)"


@pytest.mark.parametrize("text,line,col,message,hint", [
    (XY + "spec G[0,1e12] x <= 1\n", 2, 10,
     "interval bound 1e12 is beyond the horizon cap of 1,000,000 steps", UNITS),
    (XY + "spec G[0,999999999999999999999] x <= 1\n", 2, 10,
     "interval bound 999999999999999999999 is beyond the horizon cap", UNITS),
    (XY + "spec G[0,600000] F[0,600000] x <= 1\n", 2, 6,
     "the spec's horizon is 1,200,000 steps, beyond the cap of 1,000,000", "nested intervals add up"),
], ids=["1e12", "21_digits", "nested_sum"])
def test_row07_huge_horizons_are_refused_before_allocating(capsys, tmp_path, text, line, col,
                                                           message, hint):
    path, err = spec_error(capsys, tmp_path, text, SpecValueError)
    assert message in header_at(err, path, line, col)
    assert_located(err, path, line, col, text.splitlines()[line - 1])
    assert hint in hint_of(err)
    tracemalloc.start()
    try:
        with pytest.raises(SpecValueError):
            stlc.loads(text)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000, f"{peak} bytes allocated to reject a {text!r}"  # not 8 MB per 1e6 steps


@pytest.mark.parametrize("text,line,col,message,hint", [
    (XY + "spec G[0,10] x <= " + "9" * 5000 + "\n", 2, 19,
     "`999999999999...9999 (5000 characters)` is not a finite number", "double precision"),
    (XY + "spec G[0,10] x <= 1e400\n", 2, 19, "`1e400` is not a finite number", "double precision"),
    (XY + "spec G[0,10] x <= -1e400\n", 2, 20, "`1e400` is not a finite number", "double precision"),
    ("const big = 1e400\n" + XY + "spec G[0,1] x <= big\n", 1, 13, "`1e400` is not a finite number",
     "double precision"),
    (XY + "spec G[0," + "9" * 5000 + "] x <= 1\n", 2, 10,
     "`999999999999...9999 (5000 characters)` is not a finite number",
     "double precision"),
    (XY + "spec G[0,10] x <= nan\n", 2, 19, "unknown signal or constant `nan`", "stlc has no `nan`"),
    (XY + "spec G[0,10] x <= inf\n", 2, 19, "unknown signal or constant `inf`", "stlc has no `inf`"),
    (XY + "spec G[0,10] F[0,1] nan\n", 2, 21, "unknown formula `nan`", "every number must be finite"),
    (XY + "spec F[0,inf] x <= 1\n", 2, 10, "unknown constant `inf`", "stlc has no `inf`"),
], ids=["5000_digits", "1e400", "minus_1e400", "const_1e400", "5000_digit_bound", "nan_name",
        "inf_name", "nan_formula", "inf_bound"])
def test_row08_huge_literals_and_nan_inf_names(capsys, tmp_path, text, line, col, message, hint):
    path, err = spec_error(capsys, tmp_path, text)
    assert message in header_at(err, path, line, col)
    assert_located(err, path, line, col)
    assert hint in hint_of(err)
    assert "const inf" not in err and "const nan" not in err   # the hint must not contradict itself
    assert len(err) < 1500  # a 5,000-digit literal is abbreviated, its line clipped


@pytest.mark.parametrize("text,line,col,kind", [
    ("signal nan, x\nspec G[0,1] x <= 1\n", 1, 8, "signal"),
    ("const inf = 5\nsignal x\nspec G[0,inf] x <= 1\n", 1, 7, "constant"),
    ("signal x\nconst Infinity = 5\nspec G[0,1] x <= Infinity\n", 2, 7, "constant"),
    ("signal x\nNaN = x <= 1\nspec G[0,1] NaN\n", 2, 1, "formula"),
], ids=["nan_signal", "inf_const", "Infinity_const", "NaN_formula"])
def test_row08_a_name_that_reads_as_a_number_cannot_be_declared(capsys, tmp_path, text, line, col, kind):
    """Declared, `const inf = 5` would make `F[0,inf]` look unbounded while meaning 5 steps."""
    path, err = spec_error(capsys, tmp_path, text, SpecNameError)
    assert f"reads as a number and cannot name a {kind}" in header_at(err, path, line, col)
    assert_located(err, path, line, col)
    assert "every number in stlc is finite" in hint_of(err)
    assert "unknown" not in err              # its uses are not reported again


@pytest.mark.parametrize("text,line,col,message,hint", [
    ("signal speed, angle\nspec G[0,10] sped <= 1\n", 2, 14, "unknown signal or constant `sped`",
     "known signals: speed, angle; did you mean `speed`?"),
    ("signal x\nregion1 = x <= 1\nspec G[0,10] F[0,2] regoin1\n", 3, 21, "unknown formula `regoin1`",
     "known signals: x; formulas: region1; did you mean `region1`?"),
    ("signal speed, angle\nconst limit = 1\nspec G[0,3] speed <= limt\n", 3, 22,
     "unknown signal or constant `limt`", "constants: limit; did you mean `limit`?"),
    (XY + "signal speed\nspec G[0,10] qqq <= 1\n", 3, 14, "unknown signal or constant `qqq`",
     "known signals: x, y, speed"),
], ids=["signal", "formula", "constant", "nothing_close"])
def test_row09_unknown_names_list_the_known_and_suggest_the_closest(capsys, tmp_path, text, line,
                                                                    col, message, hint):
    path, err = spec_error(capsys, tmp_path, text, SpecNameError)
    assert message in header_at(err, path, line, col)
    assert_located(err, path, line, col, text.splitlines()[line - 1])
    assert hint in hint_of(err)
    if "qqq" in text:
        assert "did you mean" not in err
    with pytest.raises(SpecError) as raised:  # never a bare KeyError from the API
        stlc.loads(text)
    assert not isinstance(raised.value, KeyError)


def test_row10_keywords_glued_to_names_are_names(capsys, tmp_path):
    # declared, they are ordinary signals: `notx` is not `not x`, `G1` is not `G 1`
    text = "signal notx, G1, andy, Fx\nspec G[0,2] (notx <= 1 and G1 >= 0 and andy <= Fx)\n"
    code, out, _ = stlc_cli(capsys, "check", write_spec(tmp_path, text, "glued.stl"))
    assert code == 0 and "valid spec" in out
    spec = stlc.loads(text)
    assert spec.signals == ("notx", "G1", "andy", "Fx")
    trace = np.array([[0.5, 2.0, 0.0, 1.0]] * 3)
    assert spec.robustness(trace) == pytest.approx(0.5)  # min(1 - 0.5, 2 - 0, 1 - 0)
    # undeclared, they are reported as unknown names, not parsed as operators
    for glued, col in (("notx <= 1", 13), ("G1 <= 1", 13)):
        src = XY + f"spec G[0,5] {glued}\n"
        path, err = spec_error(capsys, tmp_path, src, SpecNameError)
        name = glued.split()[0]
        assert f"{path}:2:{col}: error: unknown signal or constant `{name}`" in err
        assert_located(err, path, 2, col, src.splitlines()[1])
        assert "known signals: x, y" in hint_of(err)
    src = XY + "spec G[0,5] x <= 1 andy <= 2\n"
    path, err = spec_error(capsys, tmp_path, src, SpecSyntaxError)
    assert f"{path}:2:20: error: missing operator: expected an operator or the end of the line, " \
           "found name 'andy'" in err


@pytest.mark.parametrize("text,col,shown", [
    (XY + "spec G[0,1] x / 0 <= 1\n", 17, "0"),
    (XY + "spec G[0,1] x / 0.0 <= 1\n", 17, "0.0"),
    (XY + "spec G[0,1] x / (2 - 2) <= 1\n", 18, "2 - 2"),
    (XY + "spec G[0,1] x / 1e-400 <= 1\n", 17, "1e-400"),   # underflows to 0.0
    (XY + "const z = 1 - 1\nspec G[0,1] x / z <= 1\n", 17, "z"),
], ids=["zero", "zero_point_zero", "folded", "underflow", "const"])
def test_row11_division_by_a_constant_zero(capsys, tmp_path, text, col, shown):
    path, err = spec_error(capsys, tmp_path, text, SpecValueError)
    line = text.count("\n")
    assert f"{path}:{line}:{col}: error: division by a constant zero" in err
    assert_located(err, path, line, col, text.splitlines()[line - 1])
    assert f"hint: `{shown}` is 0 whatever the trace; divide by a non-zero constant" in err


def test_row12_deep_nesting_works_or_says_too_deep(capsys, tmp_path):
    # 5,000 parentheses do not nest operators: accepted, and evaluated
    parens = XY + "spec G[0,2] " + "(" * 5000 + "x <= 1" + ")" * 5000 + "\n"
    code, out, _ = stlc_cli(capsys, "check", write_spec(tmp_path, parens, "parens.stl"))
    assert code == 0 and "valid spec" in out
    assert stlc.loads(parens).robustness(np.zeros((3, 2))) == 1.0
    # 199 nested `not`s: just inside the limit, and evaluated without recursion
    nots = XY + "spec G[0,2] " + "not " * 197 + "x <= 1\n"
    assert stlc.loads(nots).robustness(np.zeros((3, 2))) == -1.0
    # each kind of chain gets the advice that shortens it
    for text, depth, advice in (
            (XY + "spec " + "not " * 5000 + "x <= 1\n", 5002, "`not not a` is `a`"),
            (XY + "spec " + "- " * 3000 + "x <= 1\n", 3002, "`not not a` is `a`"),
            (XY + "spec " + "G[0,1] " * 3000 + "x <= 1\n", None, "`G[a,b] G[c,d] φ` is `G[a+c,b+d] φ`"),
            (XY + "spec " + "F[0,1] G[0,1] " * 150 + "x <= 1\n", None, "alternating F and G do not"),
            (XY + "spec " + " + ".join(["x"] * 20_000) + " <= 1\n", 20001, "group it"),
            (XY + "spec " + " and ".join(["x <= 1"] * 300) + "\n", None, "group it"),
            (XY + "spec " + "abs(" * 300 + "x" + ")" * 300 + " <= 1\n", None, "`abs(abs(e))` is `abs(e)`"),
            # two chains: the error points into the deeper one, and the hint is that chain's
            (XY + "spec (" + "G[0,1] " * 250 + "x <= 1) and (" + "not " * 300 + "x <= 1)\n", None,
             "`not not a` is `a`")):
        path, err = spec_error(capsys, tmp_path, text, SpecTooDeepError)
        assert "error: nested too deeply (" in err and "RecursionError" not in err
        if depth is not None:
            assert f"error: nested too deeply ({depth} > 200)" in err
        assert_located(err, path, 2, int(err.split(":")[2]))
        assert advice in hint_of(err), (text[:40], hint_of(err))
        col = int(err.split(":")[2])
        if "and (not" in text:
            assert text.splitlines()[1][col - 1:].startswith("not"), col          # inside the `not` chain
        assert ("group it" in hint_of(err)) == (advice == "group it")


def _import_module(path: Path) -> Any:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _parentheses_per_line(source: str) -> dict[int, int]:
    """How many ``(`` tokens of code (not inside string literals) each line holds."""
    counts: dict[int, int] = {0: 0}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.OP and tok.string == "(":
            counts[tok.start[0]] = counts.get(tok.start[0], 0) + 1
    return counts


def test_row13_generated_python_is_flat_and_names_are_not_code(capsys, tmp_path):
    # 195 nested parentheses of arithmetic: one operation per generated line
    deep = XY + "spec G[0,3] " + "(x + " * 195 + "y" + ")" * 195 + " <= 1\n"
    # signal/formula names that would be dangerous or clash if pasted into the code
    names = ("signal __import__, os, pwned, SIGNALS, np, _EVAL\n"
             "robustness = pwned <= __import__\nexec = os > np\n"
             "spec G[0,4] (F[0,1] robustness and F[0,2] exec)\n")
    for label, text in (("deep", deep), ("names", names)):
        src = write_spec(tmp_path, text, f"{label}.stl")
        module_path = tmp_path / f"gen_{label}.py"
        code, out, _ = stlc_cli(capsys, "compile", src, "-o", module_path)
        assert code == 0 and f"wrote {module_path}" in out
        source = module_path.read_text()
        compile(source, str(module_path), "exec")  # compiles: no 200-deep expression
        assert max(_parentheses_per_line(source).values()) < 20   # code, not the formulas' text in strings
        module = _import_module(module_path)
        compiled = stlc.loads(text)
        trace = np.random.default_rng(0).normal(size=(3, compiled.horizon + 4, len(compiled.signals)))
        np.testing.assert_array_equal(module.robustness(trace, all_times=True),
                                      compiled.robustness(trace, all_times=True))
        assert compiled.signals == module.SIGNALS
    # `pwned` (a user's signal name) occurs in the module only inside string literals
    tokens = tokenize.generate_tokens(io.StringIO((tmp_path / "gen_names.py").read_text()).readline)
    assert not [t for t in tokens if t.type == tokenize.NAME and t.string == "pwned"]


def test_row14_a_100mb_spec_is_refused_by_size_before_reading(capsys, tmp_path):
    big = tmp_path / "big.stl"
    with open(big, "wb") as fh:  # sparse: 100 MB of NULs that take no disk
        fh.truncate(100 * 2**20)
    argvs = [["check", big], ["compile", big], ["train", big, "--out", tmp_path / "run"]]
    if Path("/dev/zero").exists():  # endless: only a bounded read survives it
        argvs += [["check", "/dev/zero"], ["train", "/dev/zero", "--out", tmp_path / "run"]]
    for argv in argvs:
        tracemalloc.start()
        try:
            code, _, err = stlc_cli(capsys, *argv)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert code == 2 and "error: spec is too large (" in err and "-byte limit)" in err, err
        assert "hint: spec files are hand-written text" in err
        assert peak < 20_000_000, f"stlc {argv[0]} allocated {peak} bytes for a refused file"
    assert f"{big}: error: spec is too large (104857600 bytes > 1000000-byte limit)" in \
        stlc_cli(capsys, "check", big)[2]
    assert not (tmp_path / "run").exists()


def test_rows02_07_12_in_a_real_process(tmp_path):
    """The same errors from a real ``stlc`` process: exit 2, no traceback, the location."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    bad = {"bytes.stl": b"signal x\nspec x <= \xff\n",
           "huge.stl": b"signal x\nspec G[0,1e12] x <= 1e400\n",
           "deep.stl": ("signal x\nspec " + "not " * 5000 + "x <= 1\n").encode()}
    for name, data in bad.items():
        path = write_spec(tmp_path, data, name)
        done = subprocess.run([sys.executable, "-m", "stlc.cli.main", "check", str(path)],
                              capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
        assert done.returncode == 2 and done.stdout == "", done.stderr
        assert "Traceback" not in done.stderr and f"{path}:2:" in done.stderr
        assert "\nhint: " in done.stderr


# ============================================================================ traces and envs
# detailed: tests/compile/test_compiled.py, tests/env/test_taud_mdp.py, test_validation.py,
# test_delays.py, test_vector.py

TWO = stlc.loads(XY + "spec G[0,3] F[0,1] x <= 1\n")   # horizon 4, tau 2


def _with(shape: tuple[int, ...], where: tuple[int, ...], value: float) -> np.ndarray:
    a = np.zeros(shape)
    a[where] = value
    return a


@pytest.mark.parametrize("call,message", [
    (lambda: TWO.robustness(_with((2, 10, 2), (1, 6, 1), np.nan)),
     "traces contain nan at batch index 1, signal 'y', time step 6"),
    (lambda: TWO.satisfied(_with((10, 2), (3, 0), np.inf)), "traces contain inf at signal 'x', time step 3"),
    (lambda: TWO.robustness(_with((10, 2), (0, 0), -np.inf), all_times=True),
     "traces contain -inf at signal 'x', time step 0"),
    (lambda: TWO.flags(_with((2, 2, 2), (0, 1, 0), np.nan)),
     "windows contain nan at batch index 0, signal 'x', time step 1"),
    (lambda: TWO.reward(_with((2, 2, 2), (1, 0, 1), np.inf)),
     "windows contain inf at batch index 1, signal 'y', time step 0"),
    (lambda: TWO.flag_tracker(2).reset(np.array([[0.0, np.nan], [0.0, 0.0]])),
     "state contains nan at batch index 0, signal 'y'"),
], ids=["robustness_nan", "satisfied_inf", "minus_inf", "flags", "reward", "tracker"])
def test_row15_nan_or_inf_in_a_trace_is_a_trace_error(call, message):
    with pytest.raises(TraceError) as raised:
        call()
    assert message in str(raised.value)
    assert "NaN and inf are rejected" in str(raised.value)


def test_row15_the_nan_rule_does_not_depend_on_position_or_backend(capsys, tmp_path):
    # min([nan, 1]) is nan but min([1, nan]) is 1: both orders must be refused alike
    for column in ([np.nan, 1.0] + [0.0] * 3, [1.0, np.nan] + [0.0] * 3):
        trace = np.zeros((5, 2))
        trace[:, 0] = column
        with pytest.raises(TraceError, match="nan at signal 'x'"):
            TWO.robustness(trace)
    with pytest.raises(TraceError, match="nan at batch index 0, signal 'y', time step 2"):
        TWO.robustness(torch.from_numpy(_with((2, 10, 2), (0, 2, 1), np.nan)))
    # the emitted standalone module follows the same rule (its own TraceError, a ValueError)
    src = write_spec(tmp_path, XY + "spec G[0,3] F[0,1] x <= 1\n", "two.stl")
    assert stlc_cli(capsys, "compile", src, "-o", tmp_path / "gen_two.py")[0] == 0
    module = _import_module(tmp_path / "gen_two.py")
    with pytest.raises(ValueError, match="inf at batch index 1, signal 'y', time step 5"):
        module.robustness(_with((2, 8, 2), (1, 5, 1), np.inf))
    # and the τd-MDP wrapper: a plant that reports NaN names the time step and the signal
    env = TauDMDP(Integrator(poison_at=3), stlc.loads("signal x\nspec G[0,12] F[0,2] x >= 5\n"), 0, 0, 0, 0)
    env.reset(seed=0)
    env.step(np.ones(1))
    env.step(np.ones(1))
    with pytest.raises(TraceError, match=r"not finite at time step t = 3: signal 'x' = nan"):
        env.step(np.ones(1))


@pytest.mark.parametrize("call,message", [
    (lambda: TWO.robustness(np.zeros(10)), "expected (batch, time, 2) or (time, 2) for signals x, y, "
                                           "got shape (10,)"),
    (lambda: TWO.robustness(np.zeros((1, 2, 10, 2))), "got shape (1, 2, 10, 2)"),
    (lambda: TWO.robustness(np.zeros((10, 3))), "expected (time, 2) for signals x, y, got (10, 3)"),
    (lambda: TWO.satisfied(np.zeros((4, 10, 1))), "for signals x, y"),
    (lambda: TWO.robustness(np.zeros((3, 2))), "needs at least horizon+1 = 5 time steps, got 3"),
    (lambda: TWO.robustness(np.zeros((0, 2))), "needs at least horizon+1 = 5 time steps, got 0"),
    (lambda: TWO.flags(np.zeros((2, 5, 2))), "expected windows of exactly tau = 2 time steps "
                                             "(hrz(phi) + 1), got 5"),
    (lambda: TWO.flag_tracker(2).reset(np.zeros((2, 3))), "expected states of shape (2, 2) for "
                                                          "signals x, y, got (2, 3)"),
    (lambda: TWO.robustness([["a", "b"]] * 10), "traces must be numeric"),
], ids=["rank_1", "rank_4", "signal_count", "signal_count_batched", "too_short", "empty",
        "window_length", "tracker_state", "strings"])
def test_row16_wrong_shapes_say_the_expected_shape(call, message):
    with pytest.raises(TraceError) as raised:
        call()
    assert message in str(raised.value)


SMALL_ROBOT = stlc.loads(SMALL_ROBOT_SPEC)


@pytest.mark.parametrize("args,kw,message", [
    ((3, 0, 2, 3), {}, "d_sc = 3 exceeds d_sc_max = 2"),
    ((0, (1, 6), 2, 5), {}, r"d_ca = \(1, 6\) exceeds d_ca_max = 5"),
    ((-1, 0, 2, 3), {}, "d_sc must be >= 0, got -1"),
    ((0, 0, 2, -1), {}, "d_ca_max must be >= 0, got -1"),
    ((1.5, 0, 2, 3), {}, "d_sc must be an int, got 1.5"),
    ((0, 0, 0, 0), {"beta": 0.0}, "beta must be a finite number > 0, got 0.0"),
], ids=["d_sc_above_bound", "d_ca_range_above_bound", "negative_d_sc", "negative_bound",
        "fractional", "beta"])
def test_row17_bad_delays_are_value_errors_at_construction(args, kw, message):
    with pytest.raises(ValueError, match=message):
        TauDMDP(TwoWheeledRobot(), SMALL_ROBOT, *args, **kw)


def test_row17_spec_outside_the_fragment_and_mismatched_env(capsys, tmp_path):
    unrolled = stlc.loads("signal x, y, theta\nspec G[0,10] (x >= 0 U[0,3] y >= 1)\n")
    assert TauDMDP(TwoWheeledRobot(), unrolled, 0, 0, 0, 0).observation_space.shape == (3 + 7,)
    outside = stlc.loads("signal x, y, theta\nspec G[0,10] (x >= 0 U[0,900] y >= 1)\n")
    with pytest.raises(SpecError) as raised:   # a SpecError, hence a ValueError
        TauDMDP(TwoWheeledRobot(), outside, 0, 0, 0, 0)
    assert isinstance(raised.value, ValueError) and "until" in str(raised.value)
    assert "hint: " in str(raised.value) and "more than 512 sub-formulae" in str(raised.value)
    with pytest.raises(ValueError, match=r"observation has 1 components but the spec declares 3"):
        TauDMDP(Integrator(), SMALL_ROBOT, 0, 0, 0, 0)
    # a delay model that goes above its stated bound is refused when it first draws
    class TooSlow:
        def sample(self, rng: Any, steps: int) -> np.ndarray:
            return np.tile([1, 9], (steps, 1))

    env = TauDMDP(TwoWheeledRobot(), SMALL_ROBOT, None, None, 2, 3, delay_model=TooSlow())
    with pytest.raises(ValueError, match=r"delay_model gave d_ca = 9, outside \[0, d_ca_max = 3\]"):
        env.reset(seed=0)
    # the CLI: the same checks, exit 2 before any folder is made
    spec = write_spec(tmp_path, SMALL_TEXT, "small.stl")
    for argv, message in ((["--d-sc", "9", "--d-sc-max", "5"], "d_sc = 9 exceeds its bound d_sc_max = 5"),
                          (["--d-ca", "-1"], "d_ca must be >= 0, got -1")):
        code, _, err = stlc_cli(capsys, "train", spec, "--out", tmp_path / "run", *argv)
        assert code == 2 and message in err
    assert not (tmp_path / "run").exists()


def _rollout(env: Any, seed: int, steps: int = 30) -> dict[str, list[Any]]:
    obs, _ = env.reset(seed=seed)
    actions = np.random.default_rng(99).uniform(-1, 1, size=(steps, 2))
    run: dict[str, list[Any]] = {"obs": [obs], "rewards": [], "delays": []}
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        run["obs"].append(obs)
        run["rewards"].append(reward)
        run["delays"].append((info["d_sc"], info["d_ca"]))
        if terminated or truncated:
            break
    return run


def test_row18_the_same_seed_gives_the_same_delays_and_noise(capsys, tmp_path):
    def make() -> TauDMDP:
        return TauDMDP(TwoWheeledRobot(), SMALL_ROBOT, (0, 2), (0, 3), 2, 3, delay_model="step")

    a, b, c = _rollout(make(), 11), _rollout(make(), 11), _rollout(make(), 12)
    np.testing.assert_array_equal(np.array(a["obs"]), np.array(b["obs"]))
    assert a["rewards"] == b["rewards"] and a["delays"] == b["delays"]
    assert len(set(a["delays"])) > 1                      # the delays do vary per step
    assert a["delays"] != c["delays"] or not np.array_equal(a["obs"], c["obs"])
    # and the noise alone (no delays): the plant's own draws follow the seed
    x = [TwoWheeledRobot() for _ in range(3)]
    traj = [[r.reset(seed=s)[0]] + [r.step(np.array([0.5, 0.1]))[0] for _ in range(10)]
            for r, s in zip(x, (5, 5, 6))]
    np.testing.assert_array_equal(traj[0], traj[1])
    assert not np.array_equal(traj[0], traj[2])
    # training: two runs with one seed write identical weights
    spec = write_spec(tmp_path, SMALL_TEXT, "small.stl")
    for name in ("one", "two"):
        code, _, _ = stlc_cli(capsys, "train", spec, "--out", tmp_path / name, "--seed", "3", *tiny(24))
        assert code == 0
    w1, w2 = (checkpoint.load(checkpoint.list_steps(tmp_path / n)[-1]).weights for n in ("one", "two"))
    assert w1.keys() == w2.keys() and all(torch.equal(w1[k], w2[k]) for k in w1)


# ============================================================================ training runs
# detailed: tests/training/test_loop.py, test_loop_signals.py (real processes), test_checkpoint.py,
# tests/cli/test_train_cli.py

SMALL_TEXT = SHORT_ROBOT_SPEC  # T = 12: an episode is 12 steps


def tiny(steps: int, eval_every: int = 12) -> list[str]:
    return ["--steps", str(steps), "--d-sc", "1", "--d-ca", "1", "--d-sc-max", "1", "--d-ca-max", "1",
            "--set", "hidden=16", "--set", "batch_size=8", "--set", "eval_episodes=2",
            "--set", "checkpoint_every=12", "--set", "threads=1", "--eval-every", str(eval_every),
            "--progress", "none", "--preset", "paper"]   # updates from step 0 (no warm-up)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 24-step run: ckpt_12, ckpt_24 and best (copied by the tests that change it)."""
    base = tmp_path_factory.mktemp("trained")
    (base / "small.stl").write_text(SMALL_TEXT)
    assert main(["train", str(base / "small.stl"), "--out", str(base / "run"), *tiny(24)]) == 0
    return base / "run"


@pytest.fixture
def run_copy(trained: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(trained, tmp_path / "run"))


def snapshot(run: Path) -> dict[str, bytes]:
    root = checkpoint.checkpoints_dir(run)
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def count_plant_steps(monkeypatch: pytest.MonkeyPatch, hook: Callable[[int], None]) -> None:
    """Call ``hook(n)`` before the n-th step of any batched robot (the CLI's plant)."""
    original = TwoWheeledRobotBatch.step
    calls = {"n": 0}

    def step(self: TwoWheeledRobotBatch, u: np.ndarray) -> np.ndarray:
        calls["n"] += 1
        hook(calls["n"])
        return original(self, u)

    monkeypatch.setattr(TwoWheeledRobotBatch, "step", step)


def ctrl_c() -> None:
    os.kill(os.getpid(), signal.SIGINT)  # a real SIGINT to this process, as a terminal sends


def test_row19_ctrl_c_saves_and_prints_the_resume_command(capsys, tmp_path, monkeypatch):
    # real processes: tests/training/test_loop_signals.py, tests/cli/test_train_cli.py::test_ctrl_c_...
    spec, out = write_spec(tmp_path, SMALL_TEXT, "small.stl"), tmp_path / "run"
    count_plant_steps(monkeypatch, lambda n: ctrl_c() if n == 18 else None)  # mid-episode 2
    code, _, err = stlc_cli(capsys, "train", spec, "--out", out, *tiny(10_000, eval_every=1000))
    assert code == 130
    assert "interrupt: finishing the current episode to save a checkpoint" in err
    assert f"resume with: stlc train --resume {out}" in err
    latest = checkpoint.load_latest(out)
    assert latest is not None and latest.step == 24 and latest.meta["episode_boundary"]
    monkeypatch.undo()
    code, _, err = stlc_cli(capsys, "train", "--resume", out, "--steps", "36")
    assert code == 0 and "resuming" in err and "from ckpt_24" in err
    assert checkpoint.load_latest(out).step == 36  # type: ignore[union-attr]


def test_row19_a_second_ctrl_c_exits_cleanly_and_keeps_the_checkpoints(capsys, tmp_path, monkeypatch):
    spec, out = write_spec(tmp_path, SMALL_TEXT, "small.stl"), tmp_path / "run"
    count_plant_steps(monkeypatch, lambda n: ctrl_c() if n in (18, 20) else None)
    code, _, err = stlc_cli(capsys, "train", spec, "--out", out, *tiny(10_000, eval_every=1000))
    assert code == 130 and "interrupted" in err and "resume with" not in err
    assert [p.name for p in checkpoint.list_steps(out)] == ["ckpt_12"]
    assert checkpoint.load_latest(out).step == 12  # type: ignore[union-attr]
    monkeypatch.undo()
    code, _, err = stlc_cli(capsys, "train", "--resume", out, "--steps", "24")
    assert code == 0 and "from ckpt_12" in err


@pytest.mark.parametrize("eval_every,full_from,message", [
    (1000, 20, "could not write checkpoint ckpt_24 in "),      # full before the step-24 save
    (12, 40, "could not append to "),                          # full during the step-24 evaluation
], ids=["during_checkpoint", "during_progress_csv"])
def test_row20_a_full_disk_stops_cleanly_and_keeps_the_previous_checkpoint(
        capsys, tmp_path, monkeypatch, eval_every, full_from, message):
    # unit level: tests/training/test_checkpoint.py::test_a_full_disk_leaves_the_previous_checkpoint
    spec, out = write_spec(tmp_path, SMALL_TEXT, "small.stl"), tmp_path / "run"
    real_fsync, disk = os.fsync, {"full": False}

    def fsync(fd: int) -> None:  # once the disk is full, every write in the run folder fails
        if disk["full"]:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_fsync(fd)

    count_plant_steps(monkeypatch, lambda n: disk.update(full=n >= full_from))
    monkeypatch.setattr(os, "fsync", fsync)
    code, _, err = stlc_cli(capsys, "train", spec, "--out", out, *tiny(48, eval_every))
    assert code == 2 and message in err, err
    assert "No space left on device" in err and "intact" in err
    assert [p.name for p in checkpoint.list_steps(out)] == ["ckpt_12"]
    assert not list(checkpoint.checkpoints_dir(out).glob(".tmp-*"))   # the temp folder is gone
    assert checkpoint.load_latest(out).step == 12  # type: ignore[union-attr]
    monkeypatch.undo()  # space freed: the run resumes from what the full disk left
    code, _, err = stlc_cli(capsys, "train", "--resume", out)
    assert code == 0 and "from ckpt_12" in err, err
    assert checkpoint.load_latest(out).step == 48  # type: ignore[union-attr]


KILL_DURING_SAVE = """
import os, signal, sys
from stlc.training import checkpoint
write = checkpoint._write
def dying(path, data):
    if path.parent.name.startswith(".tmp-ckpt_36") and path.name == "buffer.safetensors":
        os.kill(os.getpid(), signal.SIGKILL)   # kill -9 halfway through writing ckpt_36
    return write(path, data)
checkpoint._write = dying
from stlc.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def test_row20_kill_9_during_a_save_leaves_the_previous_checkpoint_loadable(capsys, run_copy):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", KILL_DURING_SAVE, "train", "--resume", str(run_copy),
                           "--steps", "48", "--progress", "none"],
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == -signal.SIGKILL, done.stderr
    ckpts = checkpoint.checkpoints_dir(run_copy)
    assert list(ckpts.glob(".tmp-ckpt_36-*"))              # the half-written checkpoint
    assert [p.name for p in checkpoint.list_steps(run_copy)] == ["ckpt_12", "ckpt_24"]
    assert checkpoint.load_latest(run_copy).step == 24  # type: ignore[union-attr]
    # a ckpt_ folder without its manifest (incomplete) is skipped too
    shutil.copytree(ckpts / "ckpt_24", ckpts / "ckpt_30")
    (ckpts / "ckpt_30" / checkpoint.MANIFEST).unlink()
    code, _, err = stlc_cli(capsys, "train", "--resume", run_copy, "--steps", "48")
    assert code == 0 and "from ckpt_24" in err, err
    assert checkpoint.load_latest(run_copy).step == 48  # type: ignore[union-attr]
    assert not list(ckpts.glob(".tmp-*"))                  # leftovers pruned by the next save


def _rewrite_manifest(folder: Path, name: str, data: bytes) -> None:
    (folder / name).write_bytes(data)
    manifest = json.loads((folder / checkpoint.MANIFEST).read_text())
    manifest["files"][name] = {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
    (folder / checkpoint.MANIFEST).write_text(json.dumps(manifest))


class _Marker:
    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self) -> tuple[Any, ...]:
        return (os.mkdir, (str(self.path),))  # unpickling this creates a folder


@pytest.mark.parametrize("damage,reason", [
    ("flip_byte", "weights.safetensors: sha256 mismatch"),
    ("missing_file", "rng.safetensors: missing"),
    ("bad_manifest", "MANIFEST.json: "),
    ("pickle", "cannot parse: "),
])
def test_row21_a_corrupt_checkpoint_names_the_last_good_one(capsys, run_copy, tmp_path, damage, reason):
    # unit level: tests/training/test_checkpoint.py::test_corrupt_latest_is_refused_naming_the_last_good
    ck = checkpoint.checkpoints_dir(run_copy) / "ckpt_24"
    marker = tmp_path / "unpickled"
    if damage == "flip_byte":
        data = bytearray((ck / "weights.safetensors").read_bytes())
        data[-1] ^= 0xFF
        (ck / "weights.safetensors").write_bytes(bytes(data))
    elif damage == "missing_file":
        (ck / "rng.safetensors").unlink()
    elif damage == "bad_manifest":
        (ck / checkpoint.MANIFEST).write_text('{"format": 1, "files": ')
    else:  # a pickle with a valid manifest: stlc must refuse it without unpickling
        _rewrite_manifest(ck, "weights.safetensors", pickle.dumps({"w": _Marker(marker)}))
    for argv in (("train", "--resume", run_copy, "--steps", "36"), ("eval", run_copy)):
        code, _, err = stlc_cli(capsys, *argv)
        assert code == 2, err
        assert f"ckpt_24 is corrupt ({reason}" in err and "last good is ckpt_12" in err, err
    assert not marker.exists(), "the checkpoint was unpickled"
    # what the message says to do works: move it away, and the run resumes from ckpt_12
    shutil.move(str(ck), str(tmp_path / "ckpt_24.bad"))
    code, _, err = stlc_cli(capsys, "train", "--resume", run_copy, "--steps", "36")
    assert code == 0 and "from ckpt_12" in err


def test_row21_no_checkpoint_loader_can_unpickle():
    sources = "\n".join(p.read_text() for p in (ROOT / "stlc").rglob("*.py"))
    assert not re.search(r"\bimport pickle\b|(?<![\w.])torch\.load\(|\bnp\.load\(|pickle\.loads?\(", sources)


def test_row22_a_checkpoint_of_another_spec_env_or_version_is_refused(capsys, run_copy, tmp_path,
                                                                      monkeypatch):
    other = write_spec(tmp_path, SMALL_TEXT.replace("1.25 <= y", "1.5 <= y"), "other.stl")
    code, _, err = stlc_cli(capsys, "train", other, "--resume", run_copy)
    assert code == 2 and f"{other} is not the spec {run_copy} was trained on (sha256 differs" in err
    assert f"the run's copy is {run_copy / 'spec.stl'}" in err
    code, _, err = stlc_cli(capsys, "train", "--resume", run_copy, "--env", "Pendulum-v1")
    assert code == 2 and 'env_id: run.json has "stlc/TwoWheeledRobot-v0", this run has "Pendulum-v1"' in err
    assert "action_space: run.json has" in err
    with monkeypatch.context() as m:
        m.setattr("stlc.training.session_io.__version__", "99.0")
        code, _, err = stlc_cli(capsys, "train", "--resume", run_copy)
    assert code == 2 and f'stlc_version: run.json has "{stlc.__version__}", this run has "99.0"' in err
    code, _, err = stlc_cli(capsys, "train", "--resume", run_copy, "--set", "hidden=64")
    assert code == 2 and "hidden: ckpt_24 has 16, now 64" in err and "may change on resume" in err
    # a checkpoint copied in from a Pendulum run: run.json agrees, the checkpoint does not
    pend = tmp_path / "pend"
    assert stlc_cli(capsys, "train", PENDULUM, "--env", "Pendulum-v1", "--out", pend, *tiny(12))[0] == 0
    shutil.copytree(checkpoint.list_steps(pend)[-1], checkpoint.checkpoints_dir(run_copy) / "ckpt_36")
    code, _, err = stlc_cli(capsys, "train", "--resume", run_copy, "--steps", "48")
    assert code == 2 and "ckpt_36 was written by a different run; refusing to resume" in err
    assert 'env_id: ckpt_36 has "Pendulum-v1", this run has "stlc/TwoWheeledRobot-v0"' in err
    assert "spec_sha256: ckpt_36 has" in err
    code, _, err = stlc_cli(capsys, "eval", run_copy, "--checkpoint", "36")
    assert code == 2 and "ckpt_36 was written by a different run; refusing to load" in err
    assert "hint" not in err                                    # the resume's hints say nothing here


@pytest.mark.parametrize("poison", ["alpha", "q"])
def test_row23_nan_stops_with_the_step_and_keeps_good_checkpoints(capsys, tmp_path, monkeypatch, poison):
    # unit level: tests/training/test_loop.py::test_nan_stops_the_run_with_the_step_and_keeps_...
    from stlc.sac.agent import SACAgent

    spec, out = write_spec(tmp_path, SMALL_TEXT, "small.stl"), tmp_path / "run"
    assert stlc_cli(capsys, "train", spec, "--out", out, *tiny(12))[0] == 0
    before = snapshot(out)
    update, calls = SACAgent.update, {"n": 0}

    def diverging(self: SACAgent, batch: Any, noise: Any = None) -> Any:
        stats = update(self, batch, noise)
        calls["n"] += 1
        if calls["n"] == 3:  # step 15 of the resumed run
            if poison == "alpha":
                self.params["log_alpha"].fill_(float("nan"))
            else:
                self.params.block("critic.").fill_(float("nan"))
        return stats

    monkeypatch.setattr(SACAgent, "update", diverging)
    code, _, err = stlc_cli(capsys, "train", "--resume", out, "--steps", "48")
    assert code == 2, err
    # found at the first sync after it (a NaN action, an evaluation), with the step range
    assert re.search(r"training diverged: \w+ became non-finite \(NaN/inf\) for seed 0 "
                     r"by step (1[3-9]|2[0-4]) \(still finite at step 12\); stopping", err), err
    assert f"the last good checkpoint is {out / 'checkpoints' / 'ckpt_12'}" in err
    assert snapshot(out) == before            # ckpt_12 and best untouched, no ckpt_24
    monkeypatch.undo()
    code, _, err = stlc_cli(capsys, "train", "--resume", out, "--steps", "24")
    assert code == 0 and "from ckpt_12" in err


def test_row24_an_existing_output_folder_is_refused(capsys, tmp_path, trained):
    spec = write_spec(tmp_path, SMALL_TEXT, "small.stl")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("precious")
    a_file = tmp_path / "a_file"
    a_file.write_text("also precious")
    for out in (mine, a_file, trained):
        before = sorted(p.name for p in out.iterdir()) if out.is_dir() else out.read_text()
        code, _, err = stlc_cli(capsys, "train", spec, "--out", out, *tiny(12))
        assert code == 2 and f"{out} already exists; pass --resume to continue that run " \
                             "or --overwrite to replace it" in err
        assert (sorted(p.name for p in out.iterdir()) if out.is_dir() else out.read_text()) == before
    for out in (mine, a_file):  # --overwrite deletes only an stlc run folder
        code, _, err = stlc_cli(capsys, "train", spec, "--out", out, "--overwrite", *tiny(12))
        assert code == 2 and "is not an stlc run folder (no run.json); refusing to delete it" in err
    assert (mine / "notes.txt").read_text() == "precious" and a_file.read_text() == "also precious"
    code, _, err = stlc_cli(capsys, "train", spec, "--out", mine, "--resume")
    assert code == 2 and "no run to resume here (run.json not found)" in err
    code, _, err = stlc_cli(capsys, "train", spec, "--out", mine, "--resume", "--overwrite")
    assert code == 2 and "--resume and --overwrite contradict each other" in err
    # an stlc run folder with --overwrite is replaced; an empty folder is simply used
    run = Path(shutil.copytree(trained, tmp_path / "run"))
    (run / "checkpoints" / "ckpt_24" / "marker").write_text("old")
    assert stlc_cli(capsys, "train", spec, "--out", run, "--overwrite", *tiny(12))[0] == 0
    assert [p.name for p in checkpoint.list_steps(run)] == ["ckpt_12"]
    (tmp_path / "empty").mkdir()
    assert stlc_cli(capsys, "train", spec, "--out", tmp_path / "empty", *tiny(12))[0] == 0


def test_row25_a_run_diverging_without_a_nan_says_so_once_and_keeps_the_sound_checkpoint(
        capsys, tmp_path, monkeypatch):
    # unit level: tests/training/test_divergence.py (thresholds, the committed runs never fire)
    from stlc.sac.agent import SACAgent

    spec, out = write_spec(tmp_path, SMALL_TEXT, "small.stl"), tmp_path / "run"
    update, calls = SACAgent.update, {"n": 0}

    def blowing_up(self: SACAgent, batch: Any, noise: Any = None) -> dict[str, torch.Tensor]:
        stats = update(self, batch, noise)   # sound weights throughout: only the learner's numbers grow
        calls["n"] += 1
        if calls["n"] <= 26:
            return stats
        grow = 10.0 ** min(calls["n"] - 20, 12)   # 1e7 at once, then tenfold per update
        return {**stats, "critic_loss": stats["critic_loss"] * grow, "q": stats["q"] - 1e3 * grow}

    monkeypatch.setattr(SACAgent, "update", blowing_up)
    code, _, err = stlc_cli(capsys, "train", spec, "--out", out, *tiny(60), "--set", "keep_checkpoints=1")
    assert code == 0, err
    assert err.count("training is diverging") == 1, err
    found = re.search(r"warning: training is diverging at step (\d+), seed 0 \(critic loss, Q\): "
                      r"critic loss \S+ at the first evaluation after learning started, (\S+) now; "
                      r"α \S+, mean Q (\S+) against a bound of (\S+) \(\|r\| ≤ \S+ seen\); "
                      r"no NaN yet, the run goes on", err)
    assert found, err
    step, sound = int(found[1]), int(found[1]) - 12
    assert float(found[2]) > 1e6 and abs(float(found[3])) > 10 * float(found[4])
    assert "usual causes: observations far from unit scale" in err and "--obs-scale" in err
    assert "an episode or spec horizon shorter than the delay bound (this run: T = 12, delays up to 2)" in err
    assert "the time left missing from the state" in err and 'this run has horizon_end = "truncate"' in err
    assert f"the last sound checkpoint, ckpt_{sound}, is kept: stlc eval {out} --checkpoint {sound}" in err
    # keep_checkpoints = 1 rotates every other checkpoint away; the sound one stays
    assert [checkpoint.step_of(p) for p in checkpoint.list_steps(out)] == [sound, 60]
    record = json.loads((out / "run.json").read_text())["diverging"]
    assert record["step"] == step and record["sound_checkpoint"] == f"ckpt_{sound}"
    assert "critic loss" in record["reasons"] and "Q" in record["reasons"]
    monkeypatch.undo()
    # stlc eval says so for a checkpoint from the divergence on, not for the sound one
    code, out_text, err = stlc_cli(capsys, "eval", out, "--paths", "0")
    assert code == 0 and "success rate" in out_text, err
    assert err.strip() == f"note: this run was diverging from step {step} (critic loss, Q); " \
                          f"ckpt_{sound} is from before it"
    code, _, err = stlc_cli(capsys, "eval", out, "--checkpoint", sound, "--paths", "0")
    assert code == 0 and "diverging" not in err, err


# ============================================================================ your own plant
# detailed: tests/cli/test_plant_import.py, tests/training/test_obs_scaling.py,
# tests/training/test_margin_room.py, tests/check/test_normalize.py, tests/training/test_plant_interface.py

PLANTS = '''
import gymnasium as gym
import numpy as np
from gymnasium import spaces


class Rover(gym.Env):
    """A point in the plane, unbounded: its observation box is infinite."""

    def __init__(self, speed=1.0):
        self.observation_space = spaces.Box(-np.inf, np.inf, (2,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.speed = speed

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(0, 1, 2)
        return self.x.copy(), {}

    def step(self, u):
        self.x = self.x + 0.1 * self.speed * np.clip(u, -1, 1)
        return self.x.copy(), 0.0, False, False, {}


class Line(gym.Env):
    """A cart on a 5 m track (UNIT = 1: metres); LineKm is the same cart in km."""

    UNIT = 1.0

    def __init__(self):
        self.observation_space = spaces.Box(0.0, 5.0 * self.UNIT, (1,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(0.0, 1.0, 1) * self.UNIT
        return self.x.copy(), {}

    def step(self, u):
        self.x = np.clip(self.x + 0.5 * self.UNIT * np.clip(u, -1, 1), 0.0, 5.0 * self.UNIT)
        return self.x.copy(), 0.0, False, False, {}


class LineKm(Line):
    UNIT = 1e-3


class Far(Line):
    UNIT = 4e3   # a 20,000 m track in metres: the box's scale is 1e4


gym.register("ID", entry_point=Rover)
'''
OWN = ["--steps", "12", "--d-sc", "1", "--d-ca", "1", "--d-sc-max", "1", "--d-ca-max", "1",
       "--set", "hidden=16", "--set", "batch_size=8", "--set", "eval_episodes=2",
       "--set", "checkpoint_every=12", "--set", "threads=1", "--eval-every", "12"]
ROVER_SPEC = "signal x, y\nspec G[0,6] F[0,3] (x >= 1 and x <= 3 and y <= 2)\n"


@pytest.fixture
def own_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Path, str, str]:
    """The user's folder, the current one, with a plant module (a new name each time: imports are
    cached) on neither sys.path nor PYTHONPATH; the module's name and the id it registers."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    monkeypatch.delenv("PYTHONPATH", raising=False)
    tag = hashlib.sha256(str(tmp_path).encode()).hexdigest()[:8]
    module, env_id = f"row_plants_{tag}", f"Rover{tag}-v0"
    (tmp_path / f"{module}.py").write_text(PLANTS.replace('"ID"', repr(env_id)))
    (tmp_path / "rover.stl").write_text(ROVER_SPEC)
    return tmp_path, module, env_id


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_row26_a_plant_that_does_not_import_or_is_not_registered_is_one_line(capsys, own_folder):
    folder, module, env_id = own_folder
    forms = ("module:EnvId", "module:ClassName")
    for env, expected in [("nosuchmod_row26:MyPlant-v0", ["no module named 'nosuchmod_row26'",
                                                          "PYTHONPATH", "pip install -e", *forms]),
                          ("MyPlant-v0", ["--env MyPlant-v0: no gymnasium env has this id",
                                          "yourmodule:MyPlant-v0"]),
                          (f"{module}:MyPlant-v0", [f"module {module!r} registers no env 'MyPlant-v0'"])]:
        code, out, err = stlc_cli(capsys, "train", "rover.stl", "--env", env, "--out", "r", *OWN)
        assert code == 2 and out == "", err
        line = one_line(err)
        assert all(e in line for e in expected), line
        assert not (folder / "r").exists()
    (folder / "sweep.toml").write_text('spec = "rover.stl"\nenv = "nosuchmod_row26:X-v0"\n[variants.a]\n')
    code, _, err = stlc_cli(capsys, "sweep", "sweep.toml", "--out", "s", "--dry-run")
    assert code == 2 and not (folder / "s").exists(), err
    line = one_line(err)
    assert "[variants.a]" in line and "no module named 'nosuchmod_row26'" in line and "PYTHONPATH" in line

    # a run whose plant module is gone: eval and load_policy(...).make_env() say which, in one line
    code, _, err = stlc_cli(capsys, "train", "rover.stl", "--env", f"{module}:{env_id}", "--out", "run", *OWN)
    assert code == 0, err
    # first the module still imports but no longer registers the id (as in a fresh process): the
    # message names run.json's plant, not a --env the user never gave, and offers no other package's plant
    source = folder / f"{module}.py"
    source.write_text(PLANTS.replace('gym.register("ID", entry_point=Rover)', ""))
    sys.modules.pop(module, None)
    shutil.rmtree(folder / "__pycache__", ignore_errors=True)
    from gymnasium.envs.registration import registry
    registry.pop(env_id, None)
    code, out, err = stlc_cli(capsys, "eval", "run")
    assert code == 2 and out == "", err
    line = one_line(err)
    assert line.startswith(f"this run's plant '{module}:{env_id}' (recorded in its run.json) "
                           f"cannot be built: module {module!r} registers no env {env_id!r}"), line
    assert "--env" not in line and "stlc/" not in line and "?;" not in line, line
    assert line.endswith("make it importable as it was when the run trained"), line
    with pytest.raises(stlc.UsageError, match=r"recorded in its run\.json"):
        stlc.load_policy(folder / "run").make_env()
    (folder / f"{module}.py").unlink()
    sys.modules.pop(module, None)
    shutil.rmtree(folder / "__pycache__", ignore_errors=True)
    code, out, err = stlc_cli(capsys, "eval", "run")
    assert code == 2 and out == "", err
    line = one_line(err)
    assert f"no module named {module!r}" in line and "PYTHONPATH" in line and "pip install -e" in line
    assert line.startswith("this run's plant") and "--env" not in line   # the user named no plant here
    with pytest.raises(stlc.UsageError, match=f"no module named {module!r}") as raised:
        stlc.load_policy(folder / "run").make_env()
    assert "\n" not in str(raised.value)
    # exporting needs no plant: the controller is the policy and the spec
    code, _, err = stlc_cli(capsys, "export", "run", "-o", "controller.py")
    assert code == 0 and (folder / "controller.py").is_file(), err


def start_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if "observations " in line and "--obs-scale" in line]


def test_row27_an_infinite_box_or_a_far_scale_says_what_scaling_is_used_and_how_to_set_it(
        capsys, own_folder):
    folder, module, _ = own_folder
    how = 'set it with --obs-scale "SHIFT;SCALE" (or none) or obs_scale in the config'
    code, _, err = stlc_cli(capsys, "train", "rover.stl", "--env", f"{module}:Rover", "--out", "inf",
                            *OWN, "--progress", "log")
    assert code == 0, err
    # the box is infinite: x from the spec's constants 1 and 3, y from its one constant 2
    assert start_lines(err) == [
        "observations scaled as (x − shift)/scale: x: shift 2, scale 1; y: shift 2, scale 1 (derived: "
        "x from the spec's constants, y from the spec (one constant)); " + how], err
    info = json.loads((folder / "inf" / "run.json").read_text())
    assert info["obs_scale"] == [[2.0, 2.0], [1.0, 1.0]] and info["obs_scale_from"].startswith("derived")
    # what the line says to do works
    code, _, err = stlc_cli(capsys, "train", "rover.stl", "--env", f"{module}:Rover", "--out", "given",
                            *OWN, "--progress", "log", "--obs-scale", "0;10")
    assert code == 0 and start_lines(err) == [
        "observations scaled as (x − shift)/scale: x: shift 0, scale 10; y: shift 0, scale 10 "
        "(given (obs_scale)); " + how], err
    code, _, err = stlc_cli(capsys, "train", "rover.stl", "--env", f"{module}:Rover", "--out", "none",
                            *OWN, "--progress", "log", "--obs-scale", "none")
    assert code == 0 and start_lines(err) == ["observations unscaled (obs_scale: given (obs_scale)); " + how]
    # a scale far from 1 (a 20 km track in metres) is a warning on the same line
    (folder / "far.stl").write_text("signal x\nspec G[0,6] F[0,3] x >= 15000\n")
    code, _, err = stlc_cli(capsys, "train", "far.stl", "--env", f"{module}:Far", "--out", "far",
                            *OWN, "--progress", "log")
    assert code == 0, err
    (line,) = start_lines(err)
    assert line.startswith("warning: the scale of x is far from 1, so the agent's inputs are tiny or huge")
    assert "x: shift 1e+04, scale 1e+04 (derived: x from the observation box)" in line and line.endswith(how)


LINE_SPEC = "signal x\nspec G[0,6] F[0,3] (x >= {lo} and x <= {hi})\n"


def _line_run(plant: Any, spec: Any, config: Any, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The agent's observations and rewards along one episode of ``actions`` (fixed delays)."""
    from stlc.training import spec_units
    from stlc.training.envs import wrap

    config = spec_units.resolve(config, plant, spec)
    box = plant.observation_space
    env = wrap(plant, spec, config, ((box.high + box.low) / 2, (box.high - box.low) / 2))
    obs, _ = env.reset(seed=3)
    seen, rewards = [obs], []
    for u in actions:
        obs, reward, terminated, truncated, _ = env.step(u)
        seen.append(obs), rewards.append(reward)
        if terminated or truncated:
            break
    env.close()
    return np.array(seen), np.array(rewards)


def test_row28_a_spec_in_other_units_gets_margins_and_shaping_that_mean_the_same(capsys, own_folder):
    # detailed: tests/check/test_normalize.py, tests/training/test_margin_room.py
    from stlc.config import TrainConfig
    from stlc.training.margin_room import room_warning

    folder, module, _ = own_folder
    sys.path.insert(0, str(folder))
    plants = importlib.import_module(module)
    metres = stlc.loads(LINE_SPEC.format(lo=2.5, hi=3.75))
    km = stlc.loads(LINE_SPEC.format(lo=0.0025, hi=0.00375))
    actions = np.array([[1.0]] * 5 + [[0.2], [-1.0], [-1.0], [1.0], [1.0]], dtype=np.float32)  # in, out
    config = TrainConfig(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)   # spec_units = "auto", shaped
    assert config.spec_margin > 0 and config.reward_shaping != "none"
    obs_m, rew_m = _line_run(plants.Line(), metres, config, actions)
    obs_km, rew_km = _line_run(plants.LineKm(), km, config, actions)
    # the same cart, in metres and in km: the agent sees the same flags and gets the same reward
    np.testing.assert_allclose(obs_km, obs_m, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(rew_km, rew_m, rtol=1e-5, atol=1e-6)   # float32 robustness
    assert len(rew_m) == metres.horizon and np.ptp(rew_m) > 0
    # in the spec's own units the margin (0.02) is 2 cm of one and 20 m of the other
    raw = config.replace(spec_units="none")
    obs_m, rew_m = _line_run(plants.Line(), metres, raw, actions)
    obs_km, rew_km = _line_run(plants.LineKm(), km, raw, actions)
    assert not np.allclose(rew_km, rew_m)
    assert room_warning(metres, raw, plants.Line().observation_space) is None
    assert "x >= 0.0025 → x >= 0.0225 (x ∈ [0, 0.005])" in (
        room_warning(km, raw, plants.LineKm().observation_space) or "")

    # at the start of a run: what the margins are measured against, and a predicate left no room
    (folder / "km.stl").write_text("signal x\nspec G[0,6] (F[0,3] x >= 0.00499 and F[0,3] x <= 0.0025)\n")
    code, _, err = stlc_cli(capsys, "train", "km.stl", "--env", f"{module}:LineKm", "--out", "km",
                            *OWN, "--progress", "log")
    assert code == 0, err
    assert "spec_margin = 0.02 and shaping_rho_scale = 0.4 are fractions of each predicate's span " \
           "over x ∈ [0, 0.005] (spec_units; --set spec_units=none for the spec's own units)" in err
    crowded = [line for line in err.splitlines() if "leaves no room" in line]
    assert len(crowded) == 1 and "a fraction of each predicate's span (spec_units)" in crowded[0], err
    assert "for: x >= 0.00499 → x >= 0.00509 (x ∈ [0, 0.005]);" in crowded[0]   # 2 % of 0.005 km
    assert "x <= 0.0025 →" not in crowded[0]                                     # room to spare
    assert "--set spec_margin=0" in crowded[0]
