"""The Gauss-Seidel coupling with hybrid blocks (issue 22): blocks advanced in sequence
over each segment of the hybrid master, crossings located inside the step on what the
sweep produced (docs/master.md)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.errors import DiagramError
from cosim.solvers.run import check_before_run
from tests.hybrid_blocks import BouncingBall, FirstOrder, Relay, Room, diagram, impact_times
from tests.system.test_hybrid_jacobi import Never
from tests.system.test_hybrid_thermostat import analytic_switches


def test_the_balls_impacts_are_the_analytic_ones():
    results = cosim.run(diagram(BouncingBall("ball"), t_end=11.5, coupling="gauss-seidel"))
    assert results.summary["status"] == "ok"
    assert results.summary["engine"] == "interpreted"
    times = np.array([e[0] for e in results.events])
    assert len(times) == 10
    assert np.max(np.abs(times - impact_times(n=10))) < 1e-9     # measured 2.8e-11


def test_a_relay_reading_a_block_advanced_before_it_switches_at_the_analytic_times():
    """The room is advanced first; the relay's crossing reads the temperature the sweep
    produced, so its switches are located inside the step (on jacobi they fire at the
    step end: tests/system/test_hybrid_jacobi.py)."""
    results = cosim.run(diagram(Room("room"), Relay("relay"), t_end=6.0,
                                coupling="gauss-seidel",
                                connections=[("room.temperature", "relay.u"),
                                             ("relay.y", "room.q")]))
    assert results.summary["status"] == "ok"
    times = np.array([e[0] for e in results.events])
    assert len(times) == 13
    assert np.max(np.abs(times - analytic_switches(13))) < 1e-9  # measured 1.5e-12


def two_lags(hybrid: bool) -> cosim.Diagram:
    blocks = [FirstOrder("a"), FirstOrder("b", gain=-1.0, y0=1.0)]
    connections = [("a.y", "b.u"), ("b.y", "a.u")]
    if hybrid:
        blocks.append(Never("n"))
        connections.append(("a.y", "n.u"))
    return diagram(*blocks, connections=connections, coupling="gauss-seidel", t_end=2.0)


def test_without_events_it_gives_the_held_input_gauss_seidel_masters_numbers():
    hybrid, plain = cosim.run(two_lags(True)), cosim.run(two_lags(False))
    assert hybrid.summary["engine"] == "interpreted" and plain.summary["engine"] == "interpreted"
    assert np.array_equal(hybrid.time, plain.time)
    for name in ("a.y[0]", "b.y[0]"):
        assert np.array_equal(hybrid[name], plain[name])          # bit for bit
    jacobi = two_lags(False)
    jacobi.settings.coupling = "jacobi"
    jacobi = cosim.run(jacobi)                    # the sequence matters: not jacobi's numbers
    assert np.max(np.abs(hybrid["b.y[0]"] - jacobi["b.y[0]"])) > 1e-6


def test_fmus_on_gauss_seidel_are_refused_naming_the_block():
    from tests.unit.solvers.test_hybrid_engine_choice import SelfStepping
    d = diagram(BouncingBall("ball"), SelfStepping("fmu"), coupling="gauss-seidel")
    with pytest.raises(DiagramError, match="block 'fmu' is an FMU"):
        check_before_run(d, d.check())
