"""Bad inputs for the syntax stage: name -> (text or bytes, expected error class).

Each case's full rendered message lives in ``golden/<name>.txt``.
"""
from __future__ import annotations

from stlc.errors import SpecEncodingError, SpecError, SpecErrors, SpecSyntaxError, SpecTooDeepError

HEAD = "signal x, y\n"

CASES: dict[str, tuple[str | bytes, type[SpecError]]] = {
    # ---- intervals
    "missing_interval": (HEAD + "spec G x <= 1\n", SpecSyntaxError),
    "missing_interval_after_until": (HEAD + "spec x <= 1 U y <= 2\n", SpecSyntaxError),
    "missing_interval_bound_hi": (HEAD + "spec G[0,] x <= 1\n", SpecSyntaxError),
    "missing_interval_bound_lo": (HEAD + "spec F[,5] x <= 1\n", SpecSyntaxError),
    "missing_interval_bound_nested": (HEAD + "spec G[0,10] (F[0,] x <= 1 and y > 0)\n", SpecSyntaxError),
    "single_interval_bound": (HEAD + "spec G[5] x <= 1\n", SpecSyntaxError),
    "unclosed_interval": (HEAD + "spec G[0,5 x <= 1\n", SpecSyntaxError),
    "interval_expression": (HEAD + "const T = 5\nspec G[0,T+1] x <= 1\n", SpecSyntaxError),
    "interval_without_operator": (HEAD + "spec [0,5] x <= 1\n", SpecSyntaxError),
    # ---- parentheses
    "unclosed_parenthesis": (HEAD + "spec G[0,5] (x <= 1 and y <= 2\n", SpecSyntaxError),
    "unclosed_parenthesis_before_next_statement": (
        HEAD + "spec G[0,5] (x <= 1 and\n  (y <= 2)\nsignal z\n", SpecSyntaxError),
    "unmatched_parenthesis": (HEAD + "spec G[0,5] x <= 1)\n", SpecSyntaxError),
    "abs_without_parentheses": (HEAD + "spec abs x <= 1\n", SpecSyntaxError),
    # ---- statements
    "missing_spec": (HEAD + "G[0,5] x <= 1\n", SpecSyntaxError),
    "missing_spec_bare_comparison": (HEAD + "x <= 1\n", SpecSyntaxError),
    "missing_spec_parenthesis": (HEAD + "(x <= 1)\n", SpecSyntaxError),
    "misspelled_spec": (HEAD + "sepc G[0,5] x <= 1\n", SpecSyntaxError),
    "const_without_equals": (HEAD + "const c 1.5\n", SpecSyntaxError),
    "two_statements_on_one_line": ("signal x spec G[0,5] x <= 1\n", SpecSyntaxError),
    "signal_trailing_comma": ("signal x, y,\n", SpecSyntaxError),
    "ascii_mesh_file": ("solid cube\n  facet normal 0 0 1\n  endfacet\nendsolid cube\n", SpecSyntaxError),
    # ---- operators and operands
    "equals_is_not_a_comparison": (HEAD + "spec G[0,5] x = 1\n", SpecSyntaxError),
    "double_equals": (HEAD + "spec G[0,5] x == 1\n", SpecSyntaxError),
    "missing_operator": (HEAD + "spec G[0,5] x <= 1 y <= 2\n", SpecSyntaxError),
    "missing_operator_before_temporal": (HEAD + "spec G[0,5] x <= 1 F[0,2] y <= 2\n", SpecSyntaxError),
    "number_times_name": (HEAD + "spec G[0,5] 2x <= 1\n", SpecSyntaxError),
    "malformed_exponent": (HEAD + "spec G[0,5] x <= 1e\n", SpecSyntaxError),
    "keyword_glued_to_name": (HEAD + "spec G[0,5] x <= 1 andy <= 2\n", SpecSyntaxError),
    "incomplete_and": (HEAD + "spec G[0,5] x <= 1 and\n", SpecSyntaxError),
    "incomplete_comparison": (HEAD + "spec G[0,5] x <=\n", SpecSyntaxError),
    "operator_instead_of_operand": (HEAD + "spec G[0,5] x <= * 2\n", SpecSyntaxError),
    "empty_parentheses": (HEAD + "spec G[0,5] ()\n", SpecSyntaxError),
    "statement_starts_with_operator": (HEAD + "spec x <= 1\n\nand y <= 2\n", SpecSyntaxError),
    # ---- characters
    "unexpected_character": (HEAD + "spec G[0,5] x <= $1\n", SpecSyntaxError),
    "semicolon": (HEAD + "spec G[0,5] x <= 1; y <= 2\n", SpecSyntaxError),
    "power_operator": (HEAD + "spec G[0,5] x ^ 2 <= 1\n", SpecSyntaxError),
    "string_quote": (HEAD + "spec G[0,5] x <= '1'\n", SpecSyntaxError),
    "braces_interval": (HEAD + "spec G{0,5} x <= 1\n", SpecSyntaxError),
    # ---- encoding and look-alikes
    "invalid_utf8": (HEAD.encode() + b"spec G[0,5] x <= \xff1\n", SpecEncodingError),
    "truncated_utf8": (HEAD.encode() + b"spec G[0,5] x \xe2\x89", SpecEncodingError),
    "nul_character": (HEAD + "spec G[0,5] x <= 1\x00\n", SpecEncodingError),
    "nul_in_comment": (HEAD + "# \x00\nspec x\n", SpecEncodingError),
    "control_character": (HEAD + "spec G[0,5] x <= \x071\n", SpecEncodingError),
    "lone_carriage_return": (HEAD + "spec x\rspec y\n", SpecEncodingError),
    "line_separator_in_comment": (HEAD + "# a\u2028b\nspec x\n", SpecEncodingError),
    "unicode_minus": (HEAD + "spec G[0,5] x <= \u22121\n", SpecEncodingError),
    "en_dash": (HEAD + "spec G[0,5] x \u2013 y <= 1\n", SpecEncodingError),
    "arabic_indic_digits": (HEAD + "spec G[0,\u0661\u0660] x <= 1\n", SpecErrors),
    "fullwidth_letter": (HEAD + "spec G[0,5] \uff58 <= 1\n", SpecEncodingError),
    "no_break_space": (HEAD + "spec G[0,5]\u00a0x <= 1\n", SpecEncodingError),
    "smart_quotes": (HEAD + "spec G[0,5] x <= \u201c1\u201d\n", SpecErrors),
    "greek_name": ("signal \u03b8\n", SpecEncodingError),
    "zero_width_space": (HEAD + "spec G[0,5] x\u200b <= 1\n", SpecEncodingError),
    "slanted_less_equal": (HEAD + "spec G[0,5] x \u2a7d 1\n", SpecEncodingError),
    "many_lookalikes": (HEAD + "spec " + " \u2227 ".join(f"x \u2264 \u2212{i}" for i in range(12)) + "\n",
                        SpecErrors),
    # ---- size and depth
    "too_large": ("#" * 1_000_001, SpecSyntaxError),
    "too_large_bytes": (b"#" * 1_000_001, SpecSyntaxError),
    "too_deep_nots": (HEAD + "spec " + "not " * 5000 + "x <= 1\n", SpecTooDeepError),
    "too_deep_sum": (HEAD + "spec " + " + ".join(["x"] * 20_000) + " <= 1\n", SpecTooDeepError),
    "too_deep_and_chain": (HEAD + "spec " + " and ".join(["x <= 1"] * 300) + "\n", SpecTooDeepError),
}
