"""The τd-MDP fragment of Ikemoto & Ushio (Sec. II) as named predicates.

    Φ ::= G[0,Te] φ | F[0,Te] φ                      (is_fragment_spec)
    φ ::= G[ts,te] ϕ | F[ts,te] ϕ | φ ∧ φ | φ ∨ φ   (is_inner; its leaves: is_subformula)
    ϕ ::= ψ | ¬ϕ | ϕ ∧ ϕ | ϕ ∨ ϕ                     (is_state_formula)

Decisions: ``implies`` is sugar for ``¬a ∨ b``, so it is allowed *inside* ϕ, where
negation is; it is not allowed between sub-formulae (φ has no negation).  ``true`` and
``false`` are predicates.  The sub-formulae φ_1..φ_M are counted *as written*: a
sub-formula that occurs twice (also through a named formula used twice) counts twice,
so flag i always belongs to the i-th occurrence read left to right.  All predicates
work on resolved formulas (named formulas are already inlined, so they are transparent)
and iterate, so deep formulas are fine.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from stlc.check import rewrite as rw
from stlc.check.spec import Fragment, SubFormula
from stlc.check.state_formula import _BOOLEAN, is_predicate, is_state_formula
from stlc.check.walk import preorder
from stlc.errors import SpecFragmentError
from stlc.syntax.ast import Always, And, BoolConst, Eventually, Implies, Node, Not, Or, Until, interval_bounds

RULE_SPEC = "Φ ::= G[0,Te] φ | F[0,Te] φ"
RULE_INNER = "φ ::= G[ts,te] ϕ | F[ts,te] ϕ | φ ∧ φ | φ ∨ φ"
RULE_STATE = "ϕ ::= ψ | ¬ϕ | ϕ ∧ ϕ | ϕ ∨ ϕ"
#: More sub-formulae than this means a spec blown up through shared named formulas.
MAX_SUBFORMULAS = 100_000
GENERAL = ("it is valid STL: `robustness` and `satisfied` evaluate it; only `flags`, `reward`, "
           "the τd-MDP and training need the fragment")
UNROLLS = ("stlc unrolls it exactly into the fragment (one sub-formula per step of a nested "
           "interval; `stlc check` shows the rewrite), so the τd-MDP takes it as written")

Show = Callable[[Node], str]


def is_subformula(node: Node) -> bool:
    """φ_i: ``G[ts,te] ϕ`` or ``F[ts,te] ϕ`` over a state formula."""
    return isinstance(node, (Always, Eventually)) and is_state_formula(node.operand)


def is_inner(node: Node) -> bool:
    """φ: sub-formulae combined by and/or only (no negation, no implies)."""
    for n in preorder(node, lambda n: isinstance(n, (And, Or))):
        if not isinstance(n, (And, Or)) and not is_subformula(n):
            return False
    return True


is_fragment_inner = is_inner  # the name docs/DESIGN.md uses


def is_fragment_spec(node: Node) -> bool:
    """Φ: ``G[0,Te] φ`` or ``F[0,Te] φ``: what the τd-MDP accepts."""
    return (isinstance(node, (Always, Eventually)) and interval_bounds(node.interval)[0] == 0
            and is_inner(node.operand))


def fragment_of(formula: Node, show: Show | None = None) -> Fragment | list[SpecFragmentError]:
    """The τd-MDP view of a resolved spec, or every reason it has none.

    Each problem names the rule it breaks and, where one exists, the rewrite that
    fixes it.  ``show`` quotes a node in messages (the checker passes one that uses
    named formulas' names and the source text).
    """
    show = show or rw.default_show
    problems: list[SpecFragmentError] = []
    if not isinstance(formula, (Always, Eventually)):
        return [_outer_problem(formula, show)]
    subs = _subformulas(formula.operand, show, problems)
    lo, hi = interval_bounds(formula.interval)
    if lo != 0:
        problems.insert(0, _outer_start(formula, lo, hi, show, bool(problems)))
    if problems:
        return _unique(problems)
    kind: Literal["G", "F"] = "G" if isinstance(formula, Always) else "F"
    return Fragment(kind=kind, outer_end=hi, inner=formula.operand, subformulas=tuple(subs))


def _unique(problems: list[SpecFragmentError]) -> list[SpecFragmentError]:
    """A problem inside a named formula used twice is reported once."""
    seen, out = set(), []
    for p in problems:
        key = (p.message, p.span)
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out


def _subformulas(inner: Node, show: Show, problems: list[SpecFragmentError]) -> list[SubFormula]:
    """φ_1..φ_M left to right, every occurrence counted; problems appended on the way."""
    subs: list[SubFormula] = []
    judged: dict[int, bool] = {}
    stack, visits = [inner], 0
    while stack:
        node = stack.pop()
        visits += 1
        if len(subs) > MAX_SUBFORMULAS or visits > 4 * MAX_SUBFORMULAS:  # > 2·MAX leaves
            problems.append(SpecFragmentError(
                f"more than {MAX_SUBFORMULAS:,} sub-formulae", inner.span,
                hint="named formulas used many times multiply; the τd-MDP needs one flag each"))
            break
        if isinstance(node, (And, Or)):
            stack.extend((node.right, node.left))
            continue
        if id(node) not in judged:
            judged[id(node)] = _judge_leaf(node, show, problems)
        if judged[id(node)]:
            subs.append(node)  # type: ignore[arg-type]
    return subs


def _judge_leaf(node: Node, show: Show, problems: list[SpecFragmentError]) -> bool:
    """True for a good sub-formula; otherwise the reason is appended."""
    if isinstance(node, (Always, Eventually)):
        nested = next((n for n in preorder(node.operand, lambda n: isinstance(n, _BOOLEAN))
                       if not isinstance(n, _BOOLEAN) and not is_predicate(n)), None)
        if nested is None:
            return True
        problems.append(_nested(node, nested, show))
    elif isinstance(node, Until):
        problems.append(SpecFragmentError(
            f"until `{show(node)}` has no τd-MDP form (rule {RULE_INNER})", node.span,
            hint=_until_hint(node, show)))
    elif isinstance(node, Not):
        text = rw.attempt(lambda: rw.negation(node.operand, show))
        problems.append(SpecFragmentError(
            f"negated sub-formula `{show(node)}`: φ has no negation above G/F "
            f"(rule {RULE_INNER})", node.span,
            hint=f"push the negation inside: write `{text}`" if text else
            "push the negation inside: `not G[a,b] p` is `F[a,b] not p`, "
            "`not F[a,b] p` is `G[a,b] not p`"))
    elif isinstance(node, Implies):
        text = rw.attempt(lambda: rw.implication(node, show))
        problems.append(SpecFragmentError(
            f"`implies` between sub-formulae in `{show(node)}`: only and/or combine them "
            f"(rule {RULE_INNER})", node.span,
            hint=f"`a implies b` is `not a or b`: write `{text}`" if text else
            "`a implies b` is `not a or b`; push the `not` into `a`"))
    else:
        problems.append(SpecFragmentError(
            f"state formula `{show(node)}` where a sub-formula G[ts,te] ϕ or F[ts,te] ϕ is "
            f"expected (rule {RULE_INNER})", node.span,
            hint=f"wrap it as `G[0,0] {rw.under_prefix(rw.piece(node, show))}`, "
                 "which means the same"))
    return False


def _nested(sub: Always | Eventually, nested: Node, show: Show) -> SpecFragmentError:
    inner = sub.operand
    if isinstance(nested, Until):
        hint = _until_hint(nested, show)
    elif (isinstance(inner, (Always, Eventually)) and type(inner) is type(sub)
          and is_state_formula(inner.operand)):
        (a, b), (c, d) = interval_bounds(sub.interval), interval_bounds(inner.interval)
        letter = "G" if isinstance(sub, Always) else "F"
        body = rw.under_prefix(rw.piece(inner.operand, show))
        hint = (f"`{letter}[a,b] {letter}[c,d] ϕ` is `{letter}[a+c,b+d] ϕ`: "
                f"write `{letter}[{a + c},{b + d}] {body}`")
    else:
        hint = UNROLLS
    return SpecFragmentError(
        f"nested temporal operator: `{show(sub)}` is full STL; the τd-MDP needs each "
        f"sub-formula to be G[ts,te] ϕ or F[ts,te] ϕ with no temporal operator in ϕ "
        f"(rule {RULE_STATE})", nested.span or sub.span, hint=hint)


def _until_hint(node: Until, show: Show) -> str:
    if isinstance(node.left, BoolConst) and node.left.value:
        body = rw.under_prefix(rw.piece(node.right, show))
        return f"`true U[a,b] q` is `F[a,b] q`: write `F{rw.op_text(node)[1:]} {body}`"
    return "p U[a,b] q is ⋁_{t'=a..b} (G[t',t'] q ∧ G[0,t'−1] p): " + UNROLLS


def _outer_start(formula: Always | Eventually, lo: int, hi: int, show: Show,
                 inner_bad: bool) -> SpecFragmentError:
    letter = "G" if isinstance(formula, Always) else "F"
    text = None if inner_bad else rw.attempt(
        lambda: rw.prefixed(f"{letter}[0,{hi - lo}]", rw.shifted(formula.operand, lo, show)))
    hint = (f"shift the sub-formulae instead: `{text}` is equivalent" if text else
            f"shift every sub-formula's interval by {lo} and write {letter}[0,{hi - lo}] (...): "
            f"equivalent, with τ larger by {lo}")
    return SpecFragmentError(
        f"the outer interval {rw.op_text(formula)} starts at {lo}, not 0 (rule {RULE_SPEC})",
        formula.interval.span or formula.span, hint=hint)


def _outer_problem(formula: Node, show: Show) -> SpecFragmentError:
    """The spec is not ``G[0,Te] φ`` / ``F[0,Te] φ`` at all: say what it is instead."""
    shown = rw.piece(formula, show)
    if isinstance(formula, Until):
        return SpecFragmentError(
            f"until at the top of the spec has no τd-MDP form (rule {RULE_SPEC})",
            formula.span, hint=_until_hint(formula, show))
    if is_state_formula(formula):
        return SpecFragmentError(
            f"the spec `{shown[0]}` has no temporal operator; the τd-MDP needs G[0,Te] φ or "
            f"F[0,Te] φ (rule {RULE_SPEC})", formula.span,
            hint=f"wrap it as `G[0,0] G[0,0] {rw.under_prefix(shown)}` (decided at step 0)")
    if is_inner(formula):
        return SpecFragmentError(
            f"the spec has no outer G[0,Te] or F[0,Te] (rule {RULE_SPEC})", formula.span,
            hint=f"wrap it as `G[0,0] {rw.under_prefix(shown)}` (or F[0,0], the same): "
                 "it is then decided on one window covering the whole trace")
    if isinstance(formula, (And, Or)):
        return _outer_junction(formula, show)
    text = rw.attempt(lambda: rw.negation(formula.operand, show) if isinstance(formula, Not)
                      else rw.implication(formula, show))  # type: ignore[arg-type]
    return SpecFragmentError(
        f"the spec `{shown[0]}` is not of the form G[0,Te] φ or F[0,Te] φ (rule {RULE_SPEC})",
        formula.span, hint=f"push the negation inward: `{text}`" if text else UNROLLS)


def _outer_junction(formula: And | Or, show: Show) -> SpecFragmentError:
    word, kind = ("and", Always) if isinstance(formula, And) else ("or", Eventually)
    found = rw.flatten(formula, type(formula)) or []
    parts = [p for p in found if isinstance(p, (Always, Eventually)) and type(p) is kind]
    same = bool(parts) and len(parts) == len(found) and all(
        rw.op_text(p) == rw.op_text(parts[0]) and is_inner(p.operand) for p in parts)
    text = None
    if same and interval_bounds(parts[0].interval)[0] == 0:
        text = rw.attempt(lambda: rw.prefixed(rw.op_text(parts[0]), rw.joined(
            word, [rw.piece(p.operand, show) for p in parts])))
    letter = "G" if kind is Always else "F"
    hint = (f"{letter} distributes over `{word}`: write `{text}`" if text else
            f"no single outer operator covers it (only G over `and` and F over `or` merge, "
            f"with equal intervals); {UNROLLS}")
    return SpecFragmentError(
        f"`{word}` of temporal formulas at the top of the spec (rule {RULE_SPEC})",
        formula.span, hint=hint)

