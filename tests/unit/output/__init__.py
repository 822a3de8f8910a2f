"""Tests of cosim.output."""
