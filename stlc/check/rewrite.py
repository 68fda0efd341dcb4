"""Rewrites suggested by fragment problems, composed as source text.

A problem outside the τd-MDP fragment is most useful with the equivalent formula that
is inside it (``not F[a,b] p`` is ``G[a,b] not p``).  These helpers build that text from
the user's own pieces (named formulas by name, the rest as written), parenthesising
by shape.  They give up (return None) on very deep or very long results: a hint must
fit on a line, and the caller then falls back to describing the rewrite in words.
"""
from __future__ import annotations

from collections.abc import Callable

from stlc.check.state_formula import is_state_formula
from stlc.check.walk import children
from stlc.syntax.ast import (
    Always,
    And,
    BoolConst,
    Comparison,
    Eventually,
    Implies,
    Node,
    Not,
    Or,
    Until,
    interval_bounds,
)

Show = Callable[[Node], str]
Temporal = Always | Eventually | Until
Piece = tuple[str, str]          # (text, shape): shape is atom | prefix | cmp | binary
MAX_HINT = 160                   # characters
_DEPTH = 40                      # recursion budget of the composers below
PRINT_NODES = 2_000              # largest formula default_show hands to the printer


class NoRewrite(Exception):
    """The rewrite does not exist (until) or would not fit in a hint."""


def default_show(node: Node) -> str:
    """The printer's text, for quoting a node that has no source span.

    Quotes are clipped to a line anyway, so a formula of more than :data:`PRINT_NODES`
    nodes once shared sub-trees are expanded (a DAG of named formulas can be
    exponentially large) is named by its node type instead of being printed.
    """
    try:
        from stlc.syntax.printer import to_text
    except ImportError:
        return type(node).__name__
    return type(node).__name__ if _larger_than(node, PRINT_NODES) else to_text(node)


def _larger_than(node: Node, limit: int) -> bool:
    stack, count = [node], 0
    while stack:
        count += 1
        if count > limit:
            return True
        stack.extend(children(stack.pop()))
    return False


def op_text(node: Temporal, shift: int = 0) -> str:
    """``G[0,99]`` / ``F[2,5]`` / ``U[0,3]`` for a checked temporal node."""
    lo, hi = interval_bounds(node.interval)
    letter = "G" if isinstance(node, Always) else "F" if isinstance(node, Eventually) else "U"
    return f"{letter}[{lo + shift},{hi + shift}]"


def piece(node: Node, show: Show) -> Piece:
    text = show(node)
    if text.isidentifier() or isinstance(node, BoolConst):
        return text, "atom"
    if isinstance(node, (Not, Always, Eventually)):
        return text, "prefix"
    return text, "cmp" if isinstance(node, Comparison) else "binary"


def under_prefix(p: Piece) -> str:
    """Operand text of ``not`` / ``G[a,b]`` / ``F[a,b]``."""
    return p[0] if p[1] in ("atom", "prefix") else f"({p[0]})"


def under_binary(p: Piece) -> str:
    """Operand text of ``and`` / ``or``."""
    return f"({p[0]})" if p[1] == "binary" else p[0]


def prefixed(op: str, p: Piece) -> Piece:
    return _short(f"{op} {under_prefix(p)}", "prefix")


def joined(word: str, parts: list[Piece]) -> Piece:
    return _short(f" {word} ".join(under_binary(p) for p in parts), "binary")


def _short(text: str, shape: str) -> Piece:
    """Give up as soon as a hint outgrows a line: this also bounds the work on DAGs."""
    if len(text) > MAX_HINT:
        raise NoRewrite
    return text, shape


def fits(p: Piece) -> str | None:
    return p[0] if len(p[0]) <= MAX_HINT else None


def negation(node: Node, show: Show, depth: int = 0) -> Piece:
    """``not node`` with the negation pushed through G/F/and/or/implies down to ϕ level.

    Raises :class:`NoRewrite` for until (its dual is not an until) or when too deep.
    """
    if depth > _DEPTH:
        raise NoRewrite
    if isinstance(node, Not):
        return piece(node.operand, show)
    if is_state_formula(node):
        return prefixed("not", piece(node, show))
    if isinstance(node, (Always, Eventually)):
        dual = "F" if isinstance(node, Always) else "G"
        return prefixed(dual + op_text(node)[1:], negation(node.operand, show, depth + 1))
    if isinstance(node, (And, Or)):
        word = "or" if isinstance(node, And) else "and"
        return joined(word, [negation(node.left, show, depth + 1),
                             negation(node.right, show, depth + 1)])
    if isinstance(node, Implies):
        return joined("and", [piece(node.left, show), negation(node.right, show, depth + 1)])
    raise NoRewrite  # until


def implication(node: Implies, show: Show) -> Piece:
    """``a implies b`` as ``(not a) or b`` with the negation pushed into ``a``."""
    return joined("or", [negation(node.left, show), piece(node.right, show)])


def shifted(inner: Node, by: int, show: Show, depth: int = 0) -> Piece:
    """The inner φ with every sub-formula's interval moved ``by`` steps later."""
    if depth > _DEPTH:
        raise NoRewrite
    if isinstance(inner, (And, Or)):
        word = "and" if isinstance(inner, And) else "or"
        return joined(word, [shifted(inner.left, by, show, depth + 1),
                             shifted(inner.right, by, show, depth + 1)])
    if isinstance(inner, (Always, Eventually)):
        return prefixed(op_text(inner, by), piece(inner.operand, show))
    raise NoRewrite


def flatten(node: Node, kind: type[And] | type[Or], limit: int = 1_000) -> list[Node] | None:
    """The operands of a chain ``a and b and c`` (any bracketing), left to right.

    None beyond ``limit`` operands: a hint cannot quote them, and a DAG of shared
    named formulas could otherwise expand exponentially here.
    """
    out, stack = [], [node]
    while stack:
        n = stack.pop()
        if isinstance(n, kind):
            stack.extend((n.right, n.left))
        else:
            out.append(n)
            if len(out) > limit:
                return None
    return out


def attempt(build: Callable[[], Piece]) -> str | None:
    """The rewrite's text, or None when it does not exist or is too long for a hint."""
    try:
        return fits(build())
    except NoRewrite:
        return None

