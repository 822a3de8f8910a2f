"""Tests of cosim.fmi."""
