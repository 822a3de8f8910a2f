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


# -- algebraic_loops: refuse (the default) and solve ---------------------------------------
def _linear_loop(algebraic_loops: str | None = None) -> cosim.Diagram:
    """u -> s = u - k y, y = k s fed back: one loop through s and k, a block after it."""
    d = cosim.Diagram()
    d.add(blocks.Gain("after", k=[1.0]), blocks.Constant("u", value=[3.0]),
          blocks.Sum("s", signs="+-", size=1), blocks.Gain("k", k=[2.0]))
    d.connect("u.y", "s.u1")
    d.connect("k.y", "s.u2")
    d.connect("s.y", "k.u")
    d.connect("s.y", "after.u")
    if algebraic_loops:
        d.settings.algebraic_loops = algebraic_loops
    return d


def test_the_refusal_names_the_cycle_and_the_option():
    with pytest.raises(AlgebraicLoopError) as caught:
        _linear_loop().check()
    message = str(caught.value)
    assert "algebraic loop through blocks k, s" in message
    assert "(set simulation.algebraic_loops: solve to solve it by Newton iteration)" in message


def test_solve_makes_the_cycle_one_group_ordered_as_one_node():
    wiring = _linear_loop("solve").check()
    assert len(wiring.loops) == 1
    loop = wiring.loops[0]
    names = [wiring.names[i] for i in loop.blocks]
    assert names == ["s", "k"]
    assert [(wiring.names[b], wiring.blocks[b].output_ports[p].name)
            for b, p in loop.ports] == [("s", "y"), ("k", "y")]
    order = [wiring.names[i] for i in wiring.schedule]
    # the source before the group, the group's blocks in a row, the block it feeds after
    assert order == ["u", "s", "k", "after"]
    assert order[loop.position:loop.position + 2] == ["s", "k"]
    assert loop.description == "loop through blocks s, k (s.y, k.y)"


def test_two_separate_loops_and_a_self_loop_are_three_groups():
    d = cosim.Diagram()
    d.add(blocks.Gain("a", k=[0.5]), blocks.Gain("b", k=[0.5]),
          blocks.Sum("c", signs="++", size=1), blocks.Constant("one", value=[1.0]),
          blocks.Sum("d", signs="+-", size=1), blocks.Gain("e", k=[0.1]))
    d.connect("a.y", "b.u")
    d.connect("b.y", "a.u")
    d.connect("one.y", "c.u1")
    d.connect("c.y", "c.u2")          # c = 1 + c: a self-loop
    d.connect("c.y", "d.u1")
    d.connect("e.y", "d.u2")
    d.connect("d.y", "e.u")
    d.settings.algebraic_loops = "solve"
    wiring = d.check()
    groups = [[wiring.names[i] for i in loop.blocks] for loop in wiring.loops]
    assert groups == [["a", "b"], ["c"], ["d", "e"]]
    order = [wiring.names[i] for i in wiring.schedule]
    assert order.index("c") < order.index("d")      # the self-loop feeds the third loop


def test_a_state_output_loop_is_no_group_under_solve_either():
    d = cosim.Diagram()
    d.add(StateAndDirect("b"), blocks.Gain("g", k=[2.0]))
    d.connect("b.state", "g.u")
    d.connect("g.y", "b.u")
    d.settings.algebraic_loops = "solve"
    wiring = d.check()
    assert wiring.loops == []
    assert [wiring.names[i] for i in wiring.schedule] == ["b", "g", "b"]


def test_a_state_output_needed_before_a_loop_is_evaluated_before_and_in_it():
    """b.state -> g -> s; s and b.direct form a loop: b runs once for its state, then again
    inside the group (per-output feedthrough with a loop group)."""
    d = cosim.Diagram()
    d.add(StateAndDirect("b"), blocks.Gain("g", k=[2.0]), blocks.Sum("s", signs="+-", size=1))
    d.connect("b.state", "g.u")
    d.connect("g.y", "s.u1")
    d.connect("b.direct", "s.u2")
    d.connect("s.y", "b.u")
    d.settings.algebraic_loops = "solve"
    d.settings.t_end, d.settings.step = 0.1, 0.1
    wiring = d.check()
    assert [[wiring.names[i] for i in loop.blocks] for loop in wiring.loops] == [["b", "s"]]
    assert [wiring.names[i] for i in wiring.schedule] == ["b", "g", "b", "s"]
    results = cosim.run(d)
    # direct = s = 2 state - direct  ->  direct = state = 1
    assert results.summary["status"] == "ok"
    assert results["b.direct[0]"].tolist() == pytest.approx([1.0, 1.0], abs=1e-13)
