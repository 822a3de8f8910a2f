"""Tests of cosim.codegen."""
