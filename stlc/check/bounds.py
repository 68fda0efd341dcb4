"""Numbers the checker must vet: literals, folded constants and interval bounds.

Interval bounds count time steps, so they are integers with ``0 <= a <= b``; each way
of getting that wrong (negative, fractional, reversed, absurdly large) has its own
message, because the fix differs.  Nothing here allocates: a bound of ``1e12`` is
refused as a Python number before any evaluator sees it.
"""
from __future__ import annotations

import math
from collections.abc import Callable

from stlc.check.horizon import MAX_HORIZON
from stlc.errors import SpecError, SpecTypeError, SpecValueError
from stlc.syntax.ast import Interval, Node, Number

Show = Callable[[Node], str]
FINITE_HINT = "numbers are double precision: their magnitude must stay below about 1.8e308"


def format_number(value: float) -> str:
    """How a folded value is written back: integers without a trailing ``.0``.

    >>> format_number(900.0), format_number(1.5), format_number(-0.0)
    ('900', '1.5', '0')
    """
    if value.is_integer() and abs(value) < 1e16:
        return str(int(value))
    return repr(value)


def literal_text(number: Number) -> str:
    """A literal as the user wrote it, shortened when it is thousands of digits long."""
    text = number.text or format_number(number.value)
    if len(text) > 24:
        return f"{text[:12]}...{text[-4:]} ({len(text)} characters)"
    return text


def check_literal(number: Number, errors: list[SpecError]) -> bool:
    """True when the literal is finite; ``1e400`` or a 5,000-digit integer are not."""
    if math.isfinite(number.value):
        return True
    errors.append(SpecValueError(f"`{literal_text(number)}` is not a finite number",
                                 number.span, hint=FINITE_HINT))
    return False


def bound_error(src: Node, found: str) -> SpecTypeError:
    """A bound that is not a constant at all (a signal, a formula)."""
    return SpecTypeError(
        f"an interval bound must be a constant integer, found {found}", src.span,
        hint="bounds are time steps: a literal like `10` or a name declared with `const`")


def check_interval(interval: Interval, lo: float | None, hi: float | None, show: Show,
                   errors: list[SpecError]) -> Interval:
    """Validate folded bounds (None: already reported) and rebuild the interval as Numbers."""
    texts = (show(interval.lo), show(interval.hi))
    good = [_check_bound(src, v, texts, i, errors)
            for i, (src, v) in enumerate(((interval.lo, lo), (interval.hi, hi)))]
    a, b = good
    if a is not None and b is not None and a > b:
        values = "" if texts == (str(a), str(b)) else f" (= [{a}, {b}])"
        errors.append(SpecValueError(
            f"interval [{texts[0]}, {texts[1]}]{values} is reversed: its start is after its end",
            interval.span or interval.lo.span, hint=f"write [{texts[1]}, {texts[0]}]"))
    return Interval(_step(a, interval.lo), _step(b, interval.hi), interval.span)


def _step(value: int | None, src: Node) -> Number:
    value = value or 0
    return Number(float(value), str(value), getattr(src, "span", None))


def _check_bound(src: Node, value: float | None, texts: tuple[str, str], which: int,
                 errors: list[SpecError]) -> int | None:
    if value is None:
        return None
    text = texts[which]
    if text != format_number(value) and not isinstance(src, Number):
        text = f"{text} (= {format_number(value)})"

    def written(replacement: object) -> str:
        pair = list(texts)
        pair[which] = str(replacement)
        return f"[{pair[0]}, {pair[1]}]"

    if value < 0:
        hint = ("bounds count steps into the future, so they are >= 0: "
                + (f"write {written(0)}" if which == 0 else "e.g. [0, 10]"))
        errors.append(SpecValueError(f"interval bound {text} is negative", src.span, hint=hint))
    elif not value.is_integer():
        errors.append(SpecValueError(
            f"interval bound {text} is not an integer", src.span,
            hint=f"bounds count whole time steps: write {written(math.floor(value))} "
                 f"or {written(math.ceil(value))}"))
    elif value > MAX_HORIZON:
        errors.append(SpecValueError(
            f"interval bound {text} is beyond the horizon cap of {MAX_HORIZON:,} steps",
            src.span, hint="such a spec needs more samples per trace than stlc will allocate; "
                           "check the units (bounds are steps, not seconds)"))
    else:
        return int(value)
    return None
