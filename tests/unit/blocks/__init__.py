"""Tests of the block library (blocks/)."""
