"""Iterative traversal of AST nodes, shared by the checker's passes.

Specs can nest thousands of levels deep (long ``and`` chains, piles of ``not``), and a
resolved formula is a DAG (a named formula used twice is one shared object), so every
pass here walks with an explicit stack and visits a shared node once, keyed by
``id()``: frozen dataclasses hash and compare recursively, which would both recurse
and cost O(size) per lookup.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator

from stlc.syntax.ast import Abs, Always, And, BinOp, Comparison, Eventually, Implies, Neg, Node, Not, Or, Until


def children(node: Node) -> tuple[Node, ...]:
    """Direct sub-expressions in source order (interval bounds excluded).

    >>> from stlc.syntax.ast import Name
    >>> children(Not(Name("p")))
    (Name(id='p'),)
    """
    get = _CHILDREN.get(type(node))
    return get(node) if get is not None else ()


def _operand(node: Node) -> tuple[Node, ...]:
    return (node.operand,)  # type: ignore[union-attr]


def _sides(node: Node) -> tuple[Node, ...]:
    return (node.left, node.right)  # type: ignore[union-attr]


# Dispatch on the exact type: a chain of isinstance tests per node is the hot spot of
# checking a 2,000-sub-formula spec.
_CHILDREN: dict[type, Callable[[Node], tuple[Node, ...]]] = {
    **dict.fromkeys((Not, Neg, Abs, Always, Eventually), _operand),
    **dict.fromkeys((And, Or, Implies, Until, BinOp, Comparison), _sides),
}


def preorder(root: Node, descend: Callable[[Node], bool] = lambda n: True) -> Iterator[Node]:
    """Each distinct node once, parents before children, left to right.

    ``descend(node)`` says whether to look inside ``node`` (it is yielded either way).
    """
    seen: set[int] = set()
    stack = [root]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        yield node
        if descend(node):
            stack.extend(reversed(children(node)))

