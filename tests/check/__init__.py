"""Tests of stlc.check: names, numbers, types, horizon, the τd-MDP fragment."""
