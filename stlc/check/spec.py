"""The checker's output: a spec whose names are resolved and whose numbers are valid.

Everything downstream (compiler, τd-MDP, trainer) accepts only a
:class:`CheckedSpec`, never a raw :class:`~stlc.syntax.ast.Module`.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

from stlc.errors import SpecFragmentError
from stlc.syntax.ast import Always, Eventually, Module, Node

SubFormula = Always | Eventually


@dataclass(frozen=True)
class Fragment:
    """The τd-MDP view of a spec ``Φ = G[0,Te] φ`` or ``F[0,Te] φ`` (paper, Sec. II).

    ``subformulas`` are φ_1..φ_M left to right; each is ``Always``/``Eventually``
    over a state formula ϕ_i (no temporal operator inside).
    """

    kind: Literal["G", "F"]
    outer_end: int          # Te
    inner: Node             # φ, resolved
    subformulas: tuple[SubFormula, ...]

    @property
    def tau(self) -> int:
        """τ = hrz(φ) + 1, the length of the state window x^τ."""
        from stlc.check.horizon import hrz

        return hrz(self.inner) + 1

    @property
    def M(self) -> int:
        return len(self.subformulas)

    @property
    def formula(self) -> SubFormula:
        """Φ = G/F[0,Te] φ as a node (no spans): the spec itself, or its unrolling."""
        from stlc.syntax.ast import Interval, Number

        cls = Always if self.kind == "G" else Eventually
        return cls(Interval(Number(0.0, "0"), Number(float(self.outer_end), str(self.outer_end))), self.inner)


@dataclass(frozen=True)
class CheckedSpec:
    """A valid spec: resolved formula (SignalRef/Number leaves, named formulas inlined)."""

    module: Module
    signals: tuple[str, ...]
    constants: Mapping[str, float]
    formula: Node
    horizon: int                                   # T = hrz(Φ)
    fragment: Fragment | None                      # None when outside the fragment as written
    fragment_problems: tuple[SpecFragmentError, ...] = field(default=())
    unrolled: Fragment | None = None
    """Outside the fragment as written: its exact unrolling Φ' (stlc.check.unroll), if small enough."""

    @property
    def in_fragment(self) -> bool:
        """The spec *as written* is ``G/F[0,Te] φ`` (see :attr:`tau_d` for what the τd-MDP uses)."""
        return self.fragment is not None

    @property
    def tau_d(self) -> Fragment | None:
        """The fragment the τd-MDP trains on: the spec's own, else its exact unrolling, else None."""
        return self.fragment if self.fragment is not None else self.unrolled

    def require_fragment(self) -> Fragment:
        """:attr:`tau_d`, or the reasons why the τd-MDP cannot use this spec.

        The one place flags, reward, the τd-MDP and training ask for the fragment: an unrollable
        spec answers with its unrolling, whose robustness and verdicts equal the spec's."""
        frag = self.tau_d
        if frag is None:
            from stlc.errors import raise_all

            raise_all(self.fragment_problems or [SpecFragmentError("spec is outside the τd-MDP fragment")])
        assert frag is not None
        return frag

    def state_dims(self, n_u: int, d: int) -> tuple[int, int]:
        """Table I: (τ·n_x + d·n_u, n_x + M + d·n_u) for the extended/preprocessed state."""
        frag = self.require_fragment()
        n_x = len(self.signals)
        return frag.tau * n_x + d * n_u, n_x + frag.M + d * n_u
