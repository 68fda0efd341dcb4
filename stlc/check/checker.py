"""``check(module) -> CheckedSpec``: everything that can be wrong with a parsed spec.

The checker reports *all* problems in one go (a user fixing a spec should not need
one run per typo), sorted by position, through a single :func:`raise_all`.  Order of
work: declarations (duplicates, keywords, exactly one ``spec``), constants (folded in
dependency order, cycles reported), named formulas (resolved in dependency order,
cycles reported), the spec itself; then, only for a spec free of errors, the horizon
cap and the τd-MDP fragment.  Being outside the fragment is not an error: general
bounded STL is valid input, and the reasons travel in ``fragment_problems``.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping

from stlc.check.fragment import fragment_of
from stlc.check.horizon import MAX_HORIZON, hrz
from stlc.check.names import Table, declare, dependency_order, missing_spec
from stlc.check.resolve import ARITH, ERROR, FORMULA, Resolved, Resolver
from stlc.check.rewrite import default_show
from stlc.check.spec import CheckedSpec, Fragment
from stlc.check.walk import preorder
from stlc.errors import (
    Source,
    Span,
    SpecError,
    SpecFragmentError,
    SpecNameError,
    SpecTypeError,
    SpecValueError,
    raise_all,
)
from stlc.syntax.ast import Module, Name, Node, SignalRef, SpecDecl


def check(module: Module) -> CheckedSpec:
    """Resolve, fold and validate ``module``; raise every problem at once.

    >>> from stlc.syntax.ast import Comparison, Interval, Always, Number, SignalDecl
    >>> p = Comparison("<=", Name("x"), Number(1.0))
    >>> spec = SpecDecl(Always(Interval(Number(0.0), Number(5.0)), p))
    >>> checked = check(Module((SignalDecl("x"), spec)))
    >>> checked.horizon, checked.signals, checked.in_fragment
    (5, ('x',), False)
    """
    errors: list[SpecError] = []
    table = declare(module, errors)
    resolver = Resolver(table, errors, source_show(module.source))
    _resolve_constants(resolver)
    inlined = _resolve_formulas(resolver)
    bodies = [_resolve_spec(resolver, s) for s in table.specs]
    if not table.specs:
        errors.append(missing_spec())
    source = Source(module.source, module.filename)
    raise_all(sorted(errors, key=_position), source)
    formula = bodies[0]
    horizon = _capped_horizon(formula, table.specs[0], source)
    show = lambda n: inlined.get(id(n)) or resolver.show(n)  # noqa: E731
    fragment, problems = _fragment(formula, show, source)
    unrolled = None
    if fragment is None:
        unrolled, refused = _unrolled(formula, horizon, show, table.specs[0])
        problems += tuple(p.with_source(source) for p in refused)  # type: ignore[misc]
    return CheckedSpec(
        module=module, signals=tuple(table.signals), constants=dict(resolver.constants),
        formula=formula, horizon=horizon, fragment=fragment, fragment_problems=problems,
        unrolled=unrolled)


def _capped_horizon(formula: Node, spec: SpecDecl, source: Source) -> int:
    """hrz(Φ), refused above MAX_HORIZON (plain integers: nothing is allocated)."""
    horizon = hrz(formula)
    if horizon > MAX_HORIZON:
        raise_all([SpecValueError(
            f"the spec's horizon is {horizon:,} steps, beyond the cap of {MAX_HORIZON:,}",
            spec.body.span,
            hint="every trace needs horizon + 1 samples; nested intervals add up")], source)
    return horizon


def _fragment(formula: Node, show: Callable[[Node], str],
              source: Source) -> tuple[Fragment | None, tuple[SpecFragmentError, ...]]:
    found = fragment_of(formula, show=show)
    if isinstance(found, Fragment):
        return found, ()
    return None, tuple(p.with_source(source) for p in found)  # type: ignore[misc]


def _unrolled(formula: Node, horizon: int, show: Callable[[Node], str],
              spec: SpecDecl) -> tuple[Fragment | None, list[SpecFragmentError]]:
    """The exact unrolling into the fragment (stlc.check.unroll), or why there is none."""
    from stlc.check.unroll import refusal_text, unroll

    try:
        result = unroll(formula, horizon)
    except RecursionError:
        return None, [SpecFragmentError(
            "the spec nests too deeply around its temporal operators to unroll into the τd-MDP "
            "fragment", spec.body.span, hint="write it with fewer nested operators")]
    if result.fragment is not None:
        return result.fragment, []
    message, hint = refusal_text(result, show)
    return None, [SpecFragmentError(message, spec.body.span, hint=hint)]


def source_show(source: str) -> Callable[[Node], str]:
    """How messages quote a node: its source text when spans allow, else the printer's."""
    def show(node: Node) -> str:
        span = getattr(node, "span", None)
        if span is not None and span.end_pos > span.start_pos and source:
            text = " ".join(source[span.start_pos:span.end_pos].split())
        else:
            text = _printed(node)
        return text if len(text) <= 60 else text[:57] + "..."
    return show


def _printed(node: Node) -> str:
    return getattr(node, "text", "") or getattr(node, "id", "") or default_show(node)


def _position(err: SpecError) -> tuple[int, int, int]:
    span: Span | None = err.span
    return (1, 0, 0) if span is None else (0, span.line, span.column)


def _references(body: Node, pool: Mapping[str, object]) -> tuple[list[str], dict[str, Span | None]]:
    """Names in ``pool`` used by ``body`` (in order), with the span of each first use."""
    spans: dict[str, Span | None] = {}
    for node in preorder(body):
        if isinstance(node, Name) and node.id in pool and node.id not in spans:
            spans[node.id] = node.span
    return list(spans), spans


def _order(resolver: Resolver, pool: Mapping[str, object], bodies: dict[str, Node], what: str) -> list[str]:
    """Dependency order of ``pool``'s names, with each cycle reported once (and skipped)."""
    graph, first_use = {}, {}
    for name, body in bodies.items():
        graph[name], first_use[name] = _references(body, pool)
    order, cycles = dependency_order(graph)
    broken = {name for cycle in cycles for name in cycle}
    for cycle in cycles:
        resolver.errors.append(SpecNameError(
            f"{what} form a cycle: {' -> '.join(cycle)}", first_use[cycle[0]][cycle[1]],
            hint="a name cannot be defined through itself; write one of them out in full"))
    return [name for name in order if name not in broken]


def _resolve_constants(resolver: Resolver) -> None:
    table: Table = resolver.table
    bodies = {name: decl.value for name, decl in table.constants.items()}
    resolver.in_constant = True
    for name in _order(resolver, table.constants, bodies, "constants"):
        decl = table.constants[name]
        got = resolver.resolve(decl.value, ARITH)
        if got.kind == ARITH and got.value is not None:
            resolver.constants[name] = got.value
        elif got.kind == ARITH:
            signal = next(n for n in preorder(got.node) if isinstance(n, SignalRef))
            resolver.errors.append(SpecTypeError(
                f"constant `{name}` is not a number: it uses the signal `{signal.name}`",
                decl.value.span or decl.span,
                hint=f"constants are known before any trace; drop `const` to make `{name}` "
                     "part of a formula, or write the expression where it is used"))
        elif got.kind == FORMULA:
            resolver.errors.append(SpecTypeError(
                f"constant `{name}` is a formula, not a number", decl.value.span or decl.span,
                hint=f"name a formula without `const`: `{name} = ...`"))
    resolver.in_constant = False


def _resolve_formulas(resolver: Resolver) -> dict[int, str]:
    """Resolve named formulas; returns id(resolved body) -> name, for quoting by name."""
    table: Table = resolver.table
    bodies = {name: decl.body for name, decl in table.formulas.items()}
    inlined: dict[int, str] = {}
    for name in _order(resolver, table.formulas, bodies, "named formulas"):
        decl = table.formulas[name]
        got = resolver.resolve(decl.body, FORMULA)
        if got.kind == ARITH:
            hint = (f"declare a number with `const {name} = ...`" if got.value is not None
                    else f"compare it, e.g. `{name} = {resolver.show(decl.body)} <= 1`")
            resolver.errors.append(SpecTypeError(
                f"`{name}` is an arithmetic expression, not a formula",
                decl.body.span or decl.span, hint=hint))
            got = Resolved(got.node, ERROR)
        resolver.formulas[name] = got
        inlined.setdefault(id(got.node), name)
    return inlined


def _resolve_spec(resolver: Resolver, decl: SpecDecl) -> Node:
    got = resolver.resolve(decl.body, FORMULA)
    resolver.expect(decl.body, got, FORMULA, None)
    return got.node
