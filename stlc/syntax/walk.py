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


def _depths(root: Any, limit: int | None) -> tuple[dict[int, int], Any]:
    """(depth of every node by id, first node found exactly ``limit + 1`` deep, or None)."""
    depth: dict[int, int] = {}
    crossing = None
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if id(node) in depth:
            continue  # a shared sub-tree (the checker inlines named formulas)
        kids = children(node)
        if expanded or not kids:
            d = 1 + max((depth[id(k)] for k in kids), default=0)
            depth[id(node)] = d
            if limit is not None and crossing is None and d == limit + 1:
                crossing = node
        else:
            stack.append((node, True))
            stack.extend((k, False) for k in reversed(kids))
    return depth, crossing


_UNARY = (ast.Not, ast.Neg)
_TEMPORAL = (ast.Always, ast.Eventually)


def _chain_hint(root: Any, depth: dict[int, int]) -> str:
    """What to do about the chain on the deepest path: each kind of chain is shortened its own way."""
    unary = temporal = other = 0
    node = root
    while kids := children(node):
        if isinstance(node, _UNARY):
            unary += 1
        elif isinstance(node, _TEMPORAL):
            temporal += 1
        else:
            other += 1
        node = max(kids, key=lambda k: depth[id(k)])
    if unary > max(temporal, other):
        return ("every operator nests one level (parentheses do not); in a chain of `not` (or of "
                "unary `-`) two cancel: `not not a` is `a`, so keep one or none")
    if temporal > other:
        return ("every operator nests one level (parentheses do not); consecutive G (or F) merge: "
                "`G[a,b] G[c,d] φ` is `G[a+c,b+d] φ`; alternating F and G do not, and stop at "
                f"{MAX_DEPTH} levels")
    return ("every operator nests one level (parentheses do not); a long chain like "
            "'a and b and c ...' nests once per operator: group it, e.g. '(a and b) and (c and d)'")


def nesting_depth(node: Any) -> int:
    """The number of nodes on the longest path from ``node`` down to a leaf."""
    return _depths(node, None)[0][id(node)]


def check_depth(node: Any, limit: int = MAX_DEPTH) -> None:
    """Raise :class:`SpecTooDeepError` if ``node`` nests deeper than ``limit``.

    The error points at the sub-formula where the limit is crossed, and the hint says how to
    shorten the kind of chain that makes the depth.
    """
    depth, crossing = _depths(node, limit)
    if depth[id(node)] > limit:
        span = getattr(crossing, "span", None) or getattr(node, "span", None)
        raise SpecTooDeepError(f"nested too deeply ({depth[id(node)]} > {limit})", span,
                               hint=_chain_hint(node, depth))
