"""A block whose parameters leave its width open takes the width of the signal connected
to it (cosim.loading.sizes): down a chain, from a slice, inside a subsystem; a width its
parameters or its entry fix is kept (and a mismatch stays the one-line error)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.errors import DiagramError

CHAIN = """
simulation: {t_end: 1.0, step: 0.01, error_estimate: none}
blocks:
  s: {type: sine, amplitude: [0.3, 1.0, 2.0], frequency: 3.0}
  g: {type: gain, k: 2.0}
  sat: {type: saturation, lower: -1.0, upper: 1.0}
  d: {type: unit_delay, sample_time: 0.1}
  i: {type: integrator}
connections: [[s.y, g.u], [g.y, sat.u], [sat.y, d.u], [d.y, i.u]]
"""


def widths(diagram) -> dict[str, int]:
    return {n: b.output_ports[0].size for n, b in diagram.blocks.items()}


def test_the_width_flows_down_a_chain_of_scalar_blocks():
    diagram = cosim.diagram_from_text(CHAIN)
    assert widths(diagram) == {"s": 3, "g": 3, "sat": 3, "d": 3, "i": 3}
    results = cosim.run(diagram)
    t = results.time
    expected = np.clip(2.0 * np.outer(np.sin(3.0 * t), [0.3, 1.0, 2.0]), -1.0, 1.0)
    np.testing.assert_allclose(results["sat.y"], expected, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(results["d.y"][0], [0.0, 0.0, 0.0])   # the delay's initial


def test_a_slice_and_a_subsystem_give_their_width():
    diagram = cosim.diagram_from_text("""
simulation: {t_end: 0.1, step: 0.01}
blocks:
  s: {type: constant, value: [1.0, 2.0, 3.0, 4.0]}
  g: {type: gain, k: -1.0}
  c:
    type: subsystem
    blocks: {q: {type: quantizer, interval: 0.5}, h: {type: gain, k: 3.0}}
    connections: [[q.y, h.u]]
    inputs: {u: q.u}
    outputs: {y: h.y}
connections: [["s.y[1:3]", g.u], [s.y, c.u]]
""")
    assert widths(diagram)["g"] == 2 and widths(diagram)["c.q"] == widths(diagram)["c.h"] == 4
    results = cosim.run(diagram)
    np.testing.assert_array_equal(results["g.y"][-1], [-2.0, -3.0])
    np.testing.assert_array_equal(results["c.y"][-1], [3.0, 6.0, 9.0, 12.0])


@pytest.mark.parametrize("entry", ["{type: saturation, lower: [-1.0, -1.0], upper: 1.0}",
                                   "{type: gain, k: 2.0, size: 1}"])
def test_a_width_the_entry_fixes_is_kept(entry):
    with pytest.raises(DiagramError, match="size mismatch"):
        cosim.diagram_from_text(CHAIN.replace("{type: gain, k: 2.0}", entry))
