"""Small blocks written for the tests, each showing one property the engine must handle.

Shared by the test modules that need them (import them from here, do not copy them).
"""
from __future__ import annotations

from cosim.core.block import Block


class StateAndDirect(Block):
    """Output ``state`` depends on no input; output ``direct`` = u (fed through). Closed in
    a loop through ``state`` it is evaluated twice per step (before and after u is known)."""

    type_name = "state_and_direct"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("state", 1)
        self.add_output("direct", 1, depends_on=["u"])
        self.initial_state = [1.0]

    def outputs(self, m, t, x, u):
        return [[x[0]], [u[0][0]]]

    def derivatives(self, m, t, x, u):
        return [0.0]


class BranchesInPython(Block):
    """y = 1 if u > 0 else -1, written with a Python ``if``: runs on floats, cannot be traced."""

    type_name = "branches_in_python"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])

    def outputs(self, m, t, x, u):
        return [[1.0 if u[0][0] > 0 else -1.0]]


class CubeInPython(Block):
    """y = u^3 written with a Python ``if``: runs on floats but cannot be traced, so an
    algebraic loop through it gets its Jacobian by finite differences (as an FMU would)."""

    type_name = "cube_in_python"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])

    def outputs(self, m, t, x, u):
        v = u[0][0]
        return [[v * v * v if v >= 0 else -((-v) ** 3)]]
