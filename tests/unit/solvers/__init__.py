"""Tests of cosim.solvers."""
