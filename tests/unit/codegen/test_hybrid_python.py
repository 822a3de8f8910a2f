"""A traced hybrid block's generated Python functions (cosim.codegen.hybrid_python)
compute what the block's own methods compute, on floats."""
from __future__ import annotations

import sys
from pathlib import Path

from cosim.codegen.hybrid_python import block_functions
from cosim.codegen.hybrid_tracing import trace_equations
from cosim.core.block import TIME_EVENT
from cosim.core.mathops import FLOAT_MATH as M

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from hybrid_blocks import DiscretePI, Room, Step  # noqa: E402
from hybrid_traceable_blocks import CountingBall, Saturating  # noqa: E402


def functions(block):
    return block_functions(trace_equations(block, parameters_as_symbols=False))


def test_outputs_update_and_derivatives_are_the_blocks():
    pi, room = DiscretePI("pi"), Room("room")
    f, g = functions(pi), functions(room)
    for y, i in ((0.25, 0.5), (-3.0, 1e-3)):
        assert f.outputs(M, 0.1, [], [[y]], [i]) == pi.outputs(M, 0.1, [], [[y]], [i])
        assert f.update(M, 0.1, [], [[y]], [i]) == pi.update(M, 0.1, [], [[y]], [i])
        assert g.derivatives(M, 0.0, [y], [[i]]) == room.derivatives(M, 0.0, [y], [[i]])


def test_crossings_and_events_are_the_blocks():
    ball, sat = CountingBall("ball", stop_at=2.0), Saturating("sat")
    f, g = functions(ball), functions(sat)
    assert f.zero_crossings(M, 0.0, [0.5, -1.0], [], [0.0]) == [0.5]
    for d in (0.0, 1.0):
        new_x, new_d, stop = f.events["impact"](1.0, [0.0, -4.0], [], [d])
        reset = ball.on_event(M, 1.0, [0.0, -4.0], [], [d], "impact")
        assert (new_x, new_d, stop != 0.0) == (reset.x, reset.d, bool(reset.stop))
    for d, u in ((0.0, 0.7), (1.0, 0.7), (1.0, -0.2)):
        assert g.zero_crossings(M, 0.0, [0.3], [[u]], [d]) == \
            sat.zero_crossings(M, 0.0, [0.3], [[u]], [d])
        assert g.derivatives(M, 0.0, [0.3], [[u]], [d]) == \
            sat.derivatives(M, 0.0, [0.3], [[u]], [d])
        assert g.events["leave"](0.0, [0.3], [[u]], [d])[1] == \
            sat.on_event(M, 0.0, [0.3], [[u]], [d], "leave").d
    assert functions(Step("step", final=3.0)).events[TIME_EVENT](0.25, [], [], [0.0]) == \
        (None, [3.0], 0.0)
