"""Tests of cosim.analysis."""
