"""Evaluation order and algebraic loops with per-output feedthrough."""
from __future__ import annotations

import pytest

import blocks
import cosim
from cosim.core.errors import AlgebraicLoopError
from tests.helper_blocks import StateAndDirect


def test_order_follows_fed_through_edges(figure2_yaml):
    d = cosim.load(figure2_yaml)
    wiring = d.check()
    order = [wiring.names[i] for i in wiring.schedule]
    for before, after in [("plant", "reference"), ("reference", "adaptive_law"),
                          ("adaptive_law", "torque"), ("vsc", "torque")]:
        assert order.index(before) < order.index(after)


def test_a_loop_through_a_state_output_is_not_algebraic():
    """block.state -> gain -> block.u is fine: the block is evaluated before and after."""
    d = cosim.Diagram()
    d.add(StateAndDirect("b"), blocks.Gain("g", k=[2.0]))
    d.connect("b.state", "g.u")
    d.connect("g.y", "b.u")
    wiring = d.check()
    assert [wiring.names[i] for i in wiring.schedule] == ["b", "g", "b"]
    d.settings.t_end, d.settings.step = 0.1, 0.1
    results = cosim.run(d)
    assert results["b.direct[0]"].tolist() == [2.0, 2.0]


def test_a_loop_through_a_fed_through_output_is_algebraic():
    d = cosim.Diagram()
    d.add(StateAndDirect("b"), blocks.Gain("g", k=[2.0]))
    d.connect("b.direct", "g.u")
    d.connect("g.y", "b.u")
    with pytest.raises(AlgebraicLoopError, match=r"b\.direct -> g\.u.*g\.y -> b\.u"):
        d.check()
