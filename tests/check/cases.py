"""Spec texts for the golden-message tests: one per checker error (and fragment problem).

Each name is the golden file's stem (``tests/check/golden/<name>.txt``).  Keyword
cases are written with a same-length placeholder and renamed after parsing (see
``test_golden.module_for``), so they test the checker whatever the parser does with
``signal G``.
"""
from __future__ import annotations

from tests.short_spec import REGIONS as PAPER_REGIONS

ERRORS: dict[str, str] = {
    # names
    "unknown_signal": "signal x, y\nspec G[0,10] z <= 1\n",
    "unknown_signal_close": "signal speed, angle\nspec G[0,10] sped <= 1\n",
    "unknown_formula": "signal x\nregion1 = x <= 1\nspec G[0,10] F[0,2] regoin1\n",
    "unknown_inf": "signal x\nspec G[0,10] x <= inf\n",
    "unknown_nan": "signal x\nspec G[0,10] F[0,1] nan\n",
    "unknown_bound_constant": "signal x\nspec G[0,N] x <= 1\n",
    "duplicate_signal": "signal x, y\nsignal x\nspec G[0,1] x <= 1\n",
    "duplicate_const_formula": "signal x\nconst a = 1\na = x <= 1\nspec G[0,1] a\n",
    "formula_cycle": "signal x\na = b and x <= 1\nb = F[0,2] a\nspec G[0,5] a\n",
    "formula_self_cycle": "signal x\na = not a\nspec G[0,5] a\n",
    "constant_cycle": "const c = d + 1\nconst d = 2 * c\nsignal x\nspec G[0,5] x <= c\n",
    "keyword_signal": "signal Q\nspec G[0,1] true\n",
    "keyword_const": "const qqq = 1\nsignal x\nspec G[0,1] x <= 1\n",
    "keyword_formula": "signal x\nqqqqqqq = x <= 1\nspec G[0,1] x <= 1\n",
    "no_spec_empty": "",
    "no_spec_comments": "# only a comment\n\n# and another\n",
    "two_specs": "signal x\nspec G[0,1] x <= 1\nspec F[0,1] x >= 0\n",
    # numbers
    "literal_1e400": "signal x\nspec G[0,10] x <= 1e400\n",
    "literal_5000_digits": "signal x\nspec G[0,10] x <= " + "9" * 5000 + "\n",
    "const_1e400": "const big = 1e400\nsignal x\nspec G[0,1] x <= big\n",
    "const_overflow": "const big = 1e300 * 1e300\nsignal x\nspec G[0,1] x <= big\n",
    "division_by_zero": "signal x\nspec G[0,1] x / 0 <= 1\n",
    "division_by_folded_zero": "const c = 2\nsignal x\nspec G[0,1] x / (c - 2) <= 1\n",
    "interval_reversed": "signal x\nspec G[10,0] x <= 1\n",
    "interval_negative": "signal x\nspec G[-1,5] x <= 1\n",
    "interval_fractional": "signal x\nspec G[0,1.5] x <= 1\n",
    "interval_huge": "signal x\nspec G[0,1e12] x <= 1\n",
    "interval_const_fractional": "const T = 2.5\nsignal x\nspec G[0,T] x <= 1\n",
    "interval_const_reversed": "const A = 9\nconst B = 3\nsignal x\nspec F[A,B] x <= 1\n",
    "interval_signal": "signal x\nspec G[0,x] x <= 1\n",
    "horizon_total": "signal x\nspec G[0,900000] F[0,900000] x <= 1\n",
    "const_uses_signal": "signal x\nconst c = x + 1\nspec G[0,1] x <= c\n",
    "const_is_formula": "signal x\nconst c = x <= 1\nspec G[0,1] x <= 1\n",
    "const_uses_formula": "signal x\nr = x <= 1\nconst c = r + 1\nspec G[0,1] x <= c\n",
    # types
    "signal_as_formula": "signal x\nspec G[0,5] x\n",
    "not_arithmetic": "signal x\nspec G[0,5] not (x + 1)\n",
    "and_of_signals": "signal x, y\nspec G[0,5] (x and y)\n",
    "formula_plus_one": "signal x\nregion1 = x <= 1\nspec G[0,5] region1 + 1 <= 2\n",
    "abs_of_formula": "signal x\nspec G[0,5] abs(x <= 1) <= 2\n",
    "comparison_of_formula": "signal x\nspec G[0,5] (x <= 1) <= 2\n",
    "true_in_arithmetic": "signal x\nspec G[0,5] x + true <= 1\n",
    "named_arithmetic": "signal x\nspeed = abs(x)\nspec G[0,5] speed <= 1\n",
    "named_number": "signal x\nvmax = 1.5\nspec G[0,5] x <= vmax\n",
    "spec_is_number": "signal x\nspec 1 + 2\n",
    # several at once, sorted by position
    "many_problems": "signal x, x\nconst k = 1 / 0\nspec G[5,2] F[0,1.5] (y <= k and x)\n",
}

FRAGMENT: dict[str, str] = {
    "fragment_not_eventually": "signal x\nspec G[0,9] not F[0,5] x <= 1\n",
    "fragment_not_always": PAPER_REGIONS + "spec G[0,900] (not G[0,99] region1 and F[0,99] region2)\n",
    "fragment_outer_start": PAPER_REGIONS + "spec G[5,900] (F[0,99] region1 and F[0,99] region2)\n",
    "fragment_nested": "signal p\nspec G[0,10] G[0,5] F[0,3] p > 0\n",
    "fragment_nested_same_kind": "signal p\nspec G[0,10] F[0,5] F[1,3] p > 0\n",
    "fragment_until": "signal x, y\nspec G[0,10] (x > 0 U[0,5] y > 0)\n",
    "fragment_true_until": "signal y\nspec G[0,10] (true U[0,5] y > 0)\n",
    "fragment_bare_inner": "signal x, y\nspec F[0,99] x > 0 and F[0,99] y > 0\n",
    "fragment_state_only": "signal x\nspec x <= 1\n",
    "fragment_state_under_outer": "signal x\nspec G[0,100] abs(x) <= 0.1\n",
    "fragment_outer_and": PAPER_REGIONS + "spec G[0,900] F[0,99] region1 and G[0,900] F[0,99] region2\n",
    "fragment_outer_or": "signal x\nspec G[0,9] F[0,3] x > 0 or G[0,9] F[0,3] x < -1\n",
    "fragment_implies": "signal x, y\nspec G[0,20] (F[0,3] x > 1 implies G[0,5] y < 0)\n",
    "fragment_negated_outer": "signal x\nspec not F[0,9] G[0,2] x > 1\n",
}

#: keyword cases: placeholder -> keyword
KEYWORDS = {"keyword_signal": ("Q", "G"), "keyword_const": ("qqq", "and"),
            "keyword_formula": ("qqqqqqq", "implies")}
