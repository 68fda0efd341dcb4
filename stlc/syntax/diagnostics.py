"""Turn lark's parse failures into messages that speak the spec language.

Users never see terminal names such as ``LPAR``: the expected terminals are put into
words ("an interval like [0, 10]", "a formula", "')'"), and common mistakes get a
label and a hint ("missing interval bound", "unclosed parenthesis", "missing 'spec'").
Labels come from example errors, as with lark's ``match_examples``; we match on the
LR state number alone, because lark's own matcher also compares stack depth and so
misses the same mistake one parenthesis deeper.

    >>> from stlc.syntax.parser import parse
    >>> try:
    ...     parse("signal x\\nspec G x <= 1")
    ... except SpecSyntaxError as err:
    ...     print(err.message)
    missing interval: expected an interval like [0, 10] after 'G', found name 'x'
"""
from __future__ import annotations

import difflib
import functools
import re
from typing import Any

from lark import Token
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.parsers.lalr_parser_state import ParserState

from stlc.errors import Span, SpecSyntaxError
from stlc.syntax.build import span_of
from stlc.syntax.grammar import get_parser
from stlc.syntax.source import span_at

WORDS = {  # in the order they are listed in a message
    "RPAR": "')'", "RSQB": "']'", "COMMA": "','", "EQUAL": "'='", "LPAR": "'('",
    "LSQB": "an interval like [0, 10]", "NAME": "a name", "NUMBER": "a number",
    "TRUE": "'true'", "FALSE": "'false'", "_ABS": "'abs(...)'", "_NOT": "'not'",
    "_ALWAYS": "'G[a,b]'", "_EVENTUALLY": "'F[a,b]'", "_UNTIL": "'U[a,b]'",
    "_AND": "'and'", "_OR": "'or'", "_IMPLIES": "'implies'",
    "CMP": "a comparison (<=, <, >=, >)", "PLUS": "'+'", "MINUS": "'-'", "STAR": "'*'",
    "SLASH": "'/'", "_SIGNAL": "'signal'", "_CONST": "'const'", "_SPEC": "'spec'",
    "_NL": "the end of the line", "$END": "the end of the file",
}
OPERATORS = frozenset({"_AND", "_OR", "_IMPLIES", "_UNTIL", "CMP", "PLUS", "MINUS", "STAR", "SLASH"})
OPERAND_START = frozenset({"NAME", "NUMBER", "LPAR", "TRUE", "FALSE", "_ABS", "MINUS"})
FORMULA_START = frozenset({"_NOT", "_ALWAYS", "_EVENTUALLY"})
STATEMENT_START = frozenset({"_SIGNAL", "_CONST", "_SPEC"})
CONTINUING_WORDS = frozenset({"and", "or", "implies", "U", "until"})
STATEMENT_HINT = ("write the specification as 'spec <formula>', or name a formula "
                  "with 'name = <formula>'")

# label -> (example errors, hint); an error in the same LR state gets the label
EXAMPLES: dict[str, tuple[tuple[str, ...], str]] = {
    "missing interval bound": (
        ("spec G[,1] x", "spec G[0,] x", "spec G[0] x"),
        "an interval has two bounds, e.g. [0, 10]",
    ),
    "missing interval": (
        ("spec G x", "spec F x", "spec x U y"),
        "temporal operators take integer step bounds, e.g. G[0, 10] x <= 1",
    ),
    "missing 'spec'": (("(x)", "signal x\n(x)"), STATEMENT_HINT),
}

CHAR_HINTS = {
    ";": "a statement ends at the end of its line; remove the ';'",
    "^": "there is no power operator; write x * x",
    "%": "there is no remainder operator",
    "'": "the spec language has no strings", '"': "the spec language has no strings",
    "{": "intervals are written [a, b]", "}": "intervals are written [a, b]",
    "\\": "a statement continues on the next line after an operator or inside ( ); "
          "no '\\' is needed",
    ":": "name a formula with '=', e.g. region = x <= 1",
    "~": "negation is 'not' (or '!', '¬')",
}


_MESH = re.compile(r"\s*solid\b[^\n]*\n\s*(?:facet|endsolid)\b")  # an ASCII mesh file's start
MESH_HINT = ("this looks like a 3D-mesh STL file; stlc's .stl files are Signal Temporal "
             "Logic specs in plain text")


def syntax_error(exc: LarkError, text: str) -> SpecSyntaxError:
    """The user-facing error for a lark exception raised while parsing ``text``."""
    if isinstance(exc, UnexpectedCharacters):
        err = _bad_character(exc, text)
    elif isinstance(exc, UnexpectedInput) and isinstance(getattr(exc, "token", None), Token):
        err = _bad_token(exc, text)
    else:
        err = SpecSyntaxError("the spec could not be parsed")
    if _MESH.match(text):
        err.hint = MESH_HINT
    return err


def _bad_character(exc: UnexpectedCharacters, text: str) -> SpecSyntaxError:
    char = exc.char
    expected = _expected(exc)
    message = f"unexpected character {char!r}"
    if expected:
        message += f": expected {describe_expected(expected)}"
    return SpecSyntaxError(message, span_at(text, exc.pos_in_stream or 0), hint=CHAR_HINTS.get(char))


def _bad_token(exc: UnexpectedInput, text: str) -> SpecSyntaxError:
    token: Token = exc.token  # type: ignore[attr-defined]
    expected = _expected(exc)
    found = describe_found(token)
    span = _token_span(token)
    stack = getattr(getattr(exc, "state", None), "value_stack", None) or []
    previous = stack[-1] if stack and isinstance(stack[-1], Token) else None
    words = describe_expected(expected)
    if previous is not None and expected in ({"LSQB"}, {"EQUAL"}, {"LPAR"}):
        words += f" after '{previous}'"
    if expected == {"EQUAL"} and previous is not None and previous.type == "NAME":
        return _after_statement_name(stack, previous, f"expected {words}, found {found}", span)
    special = _special_case(token, expected, text, found)
    if special is not None:
        return special
    label, hint = _label(exc)
    used_as_operand = token.type in OPERATORS | {"_NL", "$END", "RPAR"}
    if label == "missing interval" and used_as_operand and str(previous) in ("G", "F", "U"):
        hint = f"{hint}; '{previous}' is an operator, so no signal or formula can be called '{previous}'"
    message = f"expected {words}, found {found}"
    return SpecSyntaxError(f"{label}: {message}" if label else message, span, hint=hint)


def _after_statement_name(stack: list[Any], name: Token, message: str, span: Span) -> SpecSyntaxError:
    """A line starting with a name that is not followed by '=': usually a missing 'spec'."""
    if len(stack) > 1 and getattr(stack[-2], "type", None) == "_CONST":
        return SpecSyntaxError(f"missing '=': {message}", span)
    if str(name) in CONTINUING_WORDS:
        hint = (f"a line starting with '{name}' continues the statement above only when it "
                "follows it directly (no blank or comment line between); or use parentheses")
    else:
        hint = _near_keyword(str(name)) or STATEMENT_HINT
    return SpecSyntaxError(f"missing 'spec' or '=': {message}", span, hint=hint)


def _special_case(token: Token, expected: set[str], text: str, found: str) -> SpecSyntaxError | None:
    """Mistakes recognised by what was found rather than by parser state."""
    span = _token_span(token)
    start = span.start_pos
    if token.type == "RPAR" and "RPAR" not in expected and _open_paren(text, start) is None:
        return SpecSyntaxError("unmatched ')'", span, hint="remove it, or add the '(' it closes")
    if "RPAR" in expected and token.type in STATEMENT_START | {"$END", "_NL"}:
        opened = _open_paren(text, start if token.type != "$END" else len(text))
        if opened is not None:
            return SpecSyntaxError(
                "unclosed parenthesis", span_at(text, opened),
                hint=f"add the ')' that closes it; the formula reaches {found} without one")
    if token.type == "EQUAL" and expected & OPERATORS:
        return SpecSyntaxError(
            "'=' is not a comparison", span,
            hint="compare with <=, <, >= or >; '=' only names a formula or constant")
    if expected in ({"RSQB"}, {"COMMA"}) and token.type in OPERATORS:
        return SpecSyntaxError(
            f"interval bounds are numbers or constant names: expected {describe_expected(expected)}, "
            f"found {found}", span, hint="compute the bound in a constant, e.g. const T1 = T + 1")
    if token.type == "LSQB" and "LSQB" not in expected:
        return SpecSyntaxError(f"expected {describe_expected(expected)}, found {found}", span,
                               hint="an interval follows 'G', 'F' or 'U', e.g. G[0, 10] x <= 1")
    if token.type in STATEMENT_START:
        return SpecSyntaxError(
            f"expected {describe_expected(expected)}, found {found}", span,
            hint="each statement goes on its own line")
    operand = OPERAND_START - {"MINUS"}  # '-' after an operand is a binary minus
    if token.type in operand | FORMULA_START and expected & OPERATORS and not expected & operand:
        return _missing_operator(token, expected, text, found)
    return None


def _missing_operator(token: Token, expected: set[str], text: str, found: str) -> SpecSyntaxError:
    """Two operands in a row: usually a missing 'and', '*', or a malformed number."""
    span = _token_span(token)
    glued = span.start_pos > 0 and text[span.start_pos - 1] in "0123456789."
    if glued and token.type == "NAME" and token[0] in "eE":
        return SpecSyntaxError("malformed number", span, hint="an exponent needs digits, e.g. 1e3 or 2.5e-4")
    hint = ("write '2 * x' to multiply" if glued else
            "join formulas with 'and' or 'or'; each statement goes on its own line")
    return SpecSyntaxError(f"missing operator: expected {describe_expected(expected)}, found {found}",
                           span, hint=hint)


def describe_expected(expected: set[str]) -> str:
    """The expected terminals in words, e.g. "')' or an operator"."""
    rest = set(expected)
    parts: list[str] = []
    if rest & FORMULA_START:
        parts.append("a formula")
        rest -= FORMULA_START | OPERAND_START
    elif {"NAME", "NUMBER", "LPAR"} <= rest:
        parts.append("an expression")
        rest -= OPERAND_START
    elif rest & STATEMENT_START:
        parts.append("a statement (signal, const, spec or name = ...)")
        rest -= STATEMENT_START | {"NAME", "$END"}
    elif "NUMBER" in rest and rest <= {"NUMBER", "NAME", "MINUS"}:
        parts.append("an interval bound (a number or a constant name)")
        rest = set()
    many_operators = len(rest & OPERATORS) >= 3
    if many_operators:
        rest -= OPERATORS
    parts += [word for name, word in WORDS.items() if name in rest and name != "_NL"]
    if many_operators:
        parts.append("an operator")
    if "_NL" in rest:
        parts.append(WORDS["_NL"])
    return _join(parts) or "something else"


def describe_found(token: Token) -> str:
    """What the parser found, in words."""
    if token.type == "$END" or (token.type == "_NL" and token.value == ""):
        return "the end of the file"
    if token.type == "_NL":
        return "the end of the line"
    value = str(token) if len(token) <= 24 else str(token)[:20] + "..."
    if token.type == "NAME":
        return f"name '{value}'"
    if token.type == "NUMBER":
        return f"number {value}"
    return f"'{value}'"


def _join(parts: list[str]) -> str:
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " or " + parts[-1] if parts else ""


def _expected(exc: UnexpectedInput) -> set[str]:
    """Terminals the parser would really take at the failure.

    The LR table over-approximates (LALR merges look-aheads, so ')' shows up outside
    any parenthesis); feeding each candidate to a copy of the parser state is exact.
    The copy is shallow: a deep copy of a deeply nested value stack would recurse.
    """
    state = getattr(exc, "state", None)
    if not isinstance(state, ParserState):
        return set(getattr(exc, "expected", None) or getattr(exc, "allowed", None) or ())
    accepted = set()
    for name in state.parse_conf.states[state.position]:
        if not name.isupper():
            continue
        trial = state.copy(deepcopy_values=False)
        try:
            trial.feed_token(Token(name, ""), is_end=name == "$END")
        except UnexpectedToken:
            continue
        accepted.add(name)
    return accepted


def _token_span(token: Token) -> Span:
    span = span_of(token)
    if token.type == "$END":  # lark borrows the last token's position: point past it
        return Span(span.end_line, span.end_column, span.end_line, span.end_column,
                    span.end_pos, span.end_pos)
    return span


def _label(exc: UnexpectedInput) -> tuple[str | None, str | None]:
    """The label of the example error raised in the same LR state, if any."""
    position = getattr(getattr(exc, "state", None), "position", None)
    return _example_states().get(position, (None, None))


@functools.lru_cache(maxsize=1)
def _example_states() -> dict[Any, tuple[str, str]]:
    """LR state of each example's error -> (label, hint); computed once."""
    table: dict[Any, tuple[str, str]] = {}
    parser = get_parser()
    for label, (examples, hint) in EXAMPLES.items():
        for example in examples:
            try:
                parser.parse(example)
            except UnexpectedInput as err:
                table.setdefault(err.state.position, (label, hint))
            else:  # pragma: no cover - an example that parses is a bug in EXAMPLES
                raise AssertionError(f"example parses: {example!r}")
    return table


_PARENS = re.compile(r"#[^\n]*|[()]")


def _open_paren(text: str, end: int) -> int | None:
    """Offset of the innermost '(' still open at ``end`` (comments skipped)."""
    stack: list[int] = []
    for match in _PARENS.finditer(text, 0, end):
        if match.group() == "(":
            stack.append(match.start())
        elif match.group() == ")" and stack:
            stack.pop()
    return stack[-1] if stack else None


def _near_keyword(name: str) -> str | None:
    close = difflib.get_close_matches(name, ["signal", "const", "spec"], n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None
