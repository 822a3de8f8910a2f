"""The Jacobi coupling with hybrid blocks (issue 22): inputs held over each segment of
the hybrid master; a crossing of a block's own state located inside the step, a crossing
of another block's output at the step's end (docs/master.md)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.block import Block
from cosim.core.errors import DiagramError
from cosim.solvers.run import check_before_run
from tests.hybrid_blocks import BouncingBall, FirstOrder, Relay, Room, diagram, impact_times
from tests.system.test_hybrid_thermostat import analytic_switches


def test_a_crossing_of_the_blocks_own_state_is_located_inside_the_step():
    results = cosim.run(diagram(BouncingBall("ball"), t_end=8.0, coupling="jacobi"))
    assert results.summary["status"] == "ok"
    assert results.summary["engine"] == "interpreted"
    times = [e[0] for e in results.events]
    assert len(times) == 4
    assert np.max(np.abs(np.array(times) - impact_times(n=4))) < 1e-9    # measured 7.9e-12


@pytest.mark.parametrize("step", [1e-3, 2.5e-4])
def test_a_crossing_of_another_blocks_output_fires_at_the_step_end(step):
    """The relay reads the room's temperature, held over the step: each switch is the
    first grid point after the held signal crossed; late by up to a step each, the delays
    carry on (measured 8.3 ms after 13 switches at 1 ms, 2.0 ms at 0.25 ms)."""
    results = cosim.run(diagram(Room("room"), Relay("relay"), t_end=6.0, step=step,
                                coupling="jacobi",
                                connections=[("room.temperature", "relay.u"),
                                             ("relay.y", "room.q")]))
    assert results.summary["status"] == "ok"
    times = np.array([e[0] for e in results.events])
    assert len(times) == 13
    assert np.max(np.abs(times / step - np.round(times / step))) < 1e-6      # on the grid
    late = times - analytic_switches(13)
    assert np.all(late > 0) and late[0] < step
    assert np.max(late) < 10 * step                  # O(step): it converges


class Never(Block):
    """A crossing of its input that never fires (u + 100)."""

    type_name = "test_never_crossing"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.add_zero_crossing("z")

    def outputs(self, m, t, x, u):
        return [[0.0]]

    def zero_crossings(self, m, t, x, u):
        return [u[0][0] + 100.0]


def two_lags(hybrid: bool) -> cosim.Diagram:
    blocks = [FirstOrder("a"), FirstOrder("b", gain=-1.0, y0=1.0)]
    connections = [("a.y", "b.u"), ("b.y", "a.u")]
    if hybrid:
        blocks.append(Never("n"))
        connections.append(("a.y", "n.u"))
    return diagram(*blocks, connections=connections, coupling="jacobi", t_end=2.0)


def test_without_events_it_gives_the_held_input_masters_numbers():
    hybrid, plain = cosim.run(two_lags(True)), cosim.run(two_lags(False))
    assert hybrid.summary["engine"] == "interpreted" and plain.summary["engine"] == "generated"
    assert np.array_equal(hybrid.time, plain.time)
    for name in ("a.y[0]", "b.y[0]"):
        assert np.max(np.abs(hybrid[name] - plain[name])) <= 1e-15


def test_model_exchange_fmus_on_jacobi_are_refused_naming_the_block():
    """Co-simulation FMUs run on jacobi (tests/system/test_hybrid_jacobi_fmus.py); blocks
    joining the continuous system (model-exchange FMUs) do not."""
    from tests.unit.solvers.test_hybrid_engine_choice import SelfStepping

    class Joined(SelfStepping):
        type_name = "test_joined"
        joins_continuous_system = True
    d = diagram(BouncingBall("ball"), SelfStepping("fmu"), coupling="jacobi", t_end=0.01)
    assert check_before_run(d, d.check())[0].engine == "interpreted"
    assert cosim.run(d).summary["status"] == "ok"
    d = diagram(BouncingBall("ball"), Joined("fmu"), coupling="jacobi")
    with pytest.raises(DiagramError, match="block 'fmu' is an FMU .* model-exchange FMUs on "
                                           "coupling: continuous only"):
        check_before_run(d, d.check())


def test_a_discrete_controller_on_jacobi_equals_the_continuous_coupling():
    """The PI's output is piecewise constant and the plant the only state: holding the
    plant's input over each segment changes nothing (bit for bit)."""
    from tests.hybrid_blocks import DiscretePI

    def loop(coupling):
        return cosim.run(diagram(FirstOrder("plant"), DiscretePI("pi"), coupling=coupling,
                                 connections=[("plant.y", "pi.y"), ("pi.u", "plant.u")],
                                 engine="interpreted"))
    jacobi, continuous = loop("jacobi"), loop("continuous")
    assert np.array_equal(jacobi.time, continuous.time)
    assert np.array_equal(jacobi["plant.y[0]"], continuous["plant.y[0]"])
    assert np.array_equal(jacobi["pi.u[0]"], continuous["pi.u[0]"])
