"""Iterative walks over the AST, and the one nesting-depth limit every stage relies on.

Why a limit at all: the AST nodes are frozen dataclasses, and their generated
``__eq__``, ``__hash__`` and ``__repr__`` recurse, costing about three Python frames
per level; under CPython's default recursion limit of 1000 they fail near 330
levels.  Parsing and printing are iterative and would cope with any depth, but the
checker and compiler hash, compare and walk these trees, so the parser refuses
anything nested deeper than :data:`MAX_DEPTH` with a clean
:class:`~stlc.errors.SpecTooDeepError` instead of letting a ``RecursionError``
escape later.  Depth counts nodes on the longest root-to-leaf path (a leaf is 1,
``not x`` is 2, an interval and its bounds count too); parentheses add nothing.
A left-nested chain such as a 300-term ``a and b and ...`` or ``x + x + ...`` is
300 levels deep: group it with parentheses to stay below the limit.

    >>> from stlc.syntax.ast import Name, Not
    >>> nesting_depth(Not(Not(Name("x"))))
    3
"""
from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from stlc.errors import SpecTooDeepError
from stlc.syntax import ast

# Leaves 3 frames/level * 200 = 600 frames of head-room below the default limit of
# 1000 for whatever stack the caller (CLI, pytest, a notebook) already uses.
MAX_DEPTH = 200

_CHILD_FIELDS: dict[type, tuple[str, ...]] = {
    ast.Neg: ("operand",),
    ast.Abs: ("operand",),
    ast.Not: ("operand",),
    ast.BinOp: ("left", "right"),
    ast.Comparison: ("left", "right"),
    ast.And: ("left", "right"),
    ast.Or: ("left", "right"),
    ast.Implies: ("left", "right"),
    ast.Interval: ("lo", "hi"),
    ast.Always: ("interval", "operand"),
    ast.Eventually: ("interval", "operand"),
    ast.Until: ("interval", "left", "right"),
    ast.ConstDecl: ("value",),
    ast.FormulaDecl: ("body",),
    ast.SpecDecl: ("body",),
}


def children(node: Any) -> tuple[Any, ...]:
    """The direct sub-nodes of ``node`` in source order (intervals included)."""
    names = _CHILD_FIELDS.get(type(node), ())
    return tuple(getattr(node, name) for name in names)


def iter_nodes(root: Any) -> Iterator[Any]:
    """Every node below ``root`` (included), pre-order, without recursion."""
    stack = [root]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(children(node)))


def _depths(root: Any) -> dict[int, int]:
    """The depth of every node below ``root`` (included), by ``id``."""
    depth: dict[int, int] = {}
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if id(node) in depth:
            continue  # a shared sub-tree (the checker inlines named formulas)
        kids = children(node)
        if expanded or not kids:
            depth[id(node)] = 1 + max((depth[id(k)] for k in kids), default=0)
        else:
            stack.append((node, True))
            stack.extend((k, False) for k in reversed(kids))
    return depth


_UNARY = (ast.Not, ast.Neg, ast.Abs)
_TEMPORAL = (ast.Always, ast.Eventually)


def _deepest_path(root: Any, depth: dict[int, int]) -> list[Any]:
    """The nodes from ``root`` down its longest root-to-leaf path (the first deepest child each time)."""
    path = [root]
    while kids := children(path[-1]):
        path.append(max(kids, key=lambda k: depth[id(k)]))
    return path


def _chain_hint(path: list[Any]) -> str:
    """What to do about the chain that makes ``path`` long: each kind is shortened its own way."""
    unary = sum(isinstance(n, _UNARY) for n in path)
    temporal = sum(isinstance(n, _TEMPORAL) for n in path)
    other = len(path) - unary - temporal
    if unary > max(temporal, other):
        return ("every operator nests one level (parentheses do not); in a chain of `not` (or of "
                "unary `-`) two cancel, `not not a` is `a`, and `abs(abs(e))` is `abs(e)`")
    if temporal > other:
        return ("every operator nests one level (parentheses do not); consecutive G (or F) merge: "
                "`G[a,b] G[c,d] φ` is `G[a+c,b+d] φ`; alternating F and G do not, and stop at "
                f"{MAX_DEPTH} levels")
    return ("every operator nests one level (parentheses do not); a long chain like "
            "'a and b and c ...' nests once per operator: group it, e.g. '(a and b) and (c and d)'")


def nesting_depth(node: Any) -> int:
    """The number of nodes on the longest path from ``node`` down to a leaf."""
    return _depths(node)[id(node)]


def check_depth(node: Any, limit: int = MAX_DEPTH) -> None:
    """Raise :class:`SpecTooDeepError` if ``node`` nests deeper than ``limit``.

    The error points at the sub-formula where the limit is crossed, and the hint says how to
    shorten the kind of chain that makes the depth.
    """
    depth = _depths(node)
    if depth[id(node)] > limit:
        path = _deepest_path(node, depth)   # the error points where the hint's chain crosses the limit
        crossing = next(n for n in path if depth[id(n)] == limit + 1)
        span = getattr(crossing, "span", None) or getattr(node, "span", None)
        raise SpecTooDeepError(f"nested too deeply ({depth[id(node)]} > {limit})", span,
                               hint=_chain_hint(path))
