"""Tests of the command line (check/compile here)."""
