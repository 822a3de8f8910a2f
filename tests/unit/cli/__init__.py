"""Tests of cosim.cli."""
