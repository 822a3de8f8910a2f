"""A linear block's parameters that its equations use are folded in at export: its ZOH
matrices are computed once from their values, so they cannot be tuned afterwards."""
from __future__ import annotations

from blocks import Constant
from cosim.codegen.group_model import group_model
from cosim.core.block import Block, Param
from cosim.core.diagram import Diagram


class TunableLag(Block):
    """dx = -a x + a u, y = x: linear, with a non-structural parameter a (1/s)."""

    type_name = "tunable_lag_test"
    params = (Param("a", "float", default=10.0, minimum=0.0, exclusive_minimum=True),
              Param("x0", "float", default=0.0))

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1)
        self.initial_state = [self.p.x0]

    def outputs(self, m, t, x, u):
        return [[x[0]]]

    def derivatives(self, m, t, x, u):
        return [-self.p.a * x[0] + self.p.a * u[0][0]]

    def linear_model(self):
        a = self.p.a
        return [[-a]], [[a]], [[1.0]], [[0.0]]


def test_linear_parameters_are_frozen_and_the_initial_state_stays_settable():
    d = Diagram()
    d.add(TunableLag("lag"), Constant("one", value=[1.0]))
    d.connect("one.y", "lag.u")
    w = d.check()
    model = group_model(w, [w.names.index("lag")], 1e-3, 1)
    assert model.frozen == ["lag.a"]
    assert [p.name for p in model.params] == ["lag.x0"] and model.params[0].fixed
