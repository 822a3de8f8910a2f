"""Tests of cosim.paper."""
