"""Using a trained controller: load one seed's policy, run it live, export it as plain numpy.

    >>> # policy = stlc.load_policy("runs/robot"); ctrl = policy.controller()
"""
from __future__ import annotations

from stlc.policy.controller import Controller
from stlc.policy.policy import Policy, load_policy

__all__ = ["Controller", "Policy", "load_policy"]
