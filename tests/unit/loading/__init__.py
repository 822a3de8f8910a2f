"""Tests of cosim.loading."""
