"""Co-simulation FMUs on coupling: jacobi in a hybrid diagram (issue 22): each FMU stepped
over every segment of the hybrid master with its inputs held at the segment's start,
against the same diagram with the FMU's native block (itself checked in
test_hybrid_jacobi.py) and against the held-input Jacobi master without hybrid blocks.
The FMUs are native blocks exported by the project's own export (FMI 2 CS)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from tests.hybrid_blocks import DiscretePI, FirstOrder, Relay, Room, diagram
from tests.system.test_hybrid_fmus import fmu, pi_loop, plants, thermostat  # noqa: F401
from tests.system.test_hybrid_jacobi import Never

pytestmark = pytest.mark.needs_cc


def jacobi(d: cosim.Diagram) -> cosim.Diagram:
    d.settings.coupling = "jacobi"
    return d


def test_a_discrete_pi_driving_a_cs_fmu_plant_on_jacobi_equals_the_native_loop(plants):
    native = cosim.run(jacobi(pi_loop(FirstOrder("plant"), 2.5e-3, 0.3e-3)))
    mixed = cosim.run(jacobi(pi_loop(fmu(plants, "plant"), 2.5e-3, 0.3e-3,
                                     y="plant.plant_y_0_", u="plant.plant_u_0_")))
    assert mixed.summary["status"] == "ok", mixed.summary.get("message")
    assert mixed.summary["engine"] == "interpreted"
    assert np.array_equal(mixed.time, native.time)
    assert np.max(np.abs(mixed["pi.u[0]"] - native["pi.u[0]"])) <= 1e-14
    assert np.max(np.abs(mixed["plant.plant_y_0_[0]"] - native["plant.y[0]"])) <= 1e-14


def test_a_relay_on_a_cs_fmu_room_on_jacobi_switches_where_the_native_one_does(plants):
    """The relay reads the FMU's output held over each step: it switches at the step's
    end, on the grid, as the native room's relay on jacobi."""
    native = cosim.run(jacobi(thermostat(Room("room"))))
    mixed = cosim.run(jacobi(thermostat(fmu(plants, "room"), y="room.room_temperature_0_",
                                        q="room.room_q_0_")))
    assert mixed.summary["status"] == "ok", mixed.summary.get("message")
    times = np.array([e[0] for e in mixed.events])
    reference = np.array([e[0] for e in native.events])
    assert len(times) == len(reference) > 10
    assert np.max(np.abs(times - reference)) < 1e-12
    assert np.max(np.abs(times / 1e-3 - np.round(times / 1e-3))) < 1e-6     # on the grid


def test_without_events_it_gives_the_held_input_masters_numbers(plants):
    """A CS FMU plant in a loop with a native lag on jacobi: with a never-firing crossing
    (hybrid master) as without (the held-input master)."""
    def loop(hybrid):
        blocks = [fmu(plants, "plant"), FirstOrder("lag", gain=-1.0, y0=1.0)]
        connections = [("plant.plant_y_0_", "lag.u"), ("lag.y", "plant.plant_u_0_")]
        if hybrid:
            blocks.append(Never("n"))
            connections.append(("lag.y", "n.u"))
        return diagram(*blocks, connections=connections, coupling="jacobi", t_end=2.0,
                       engine="interpreted")
    hybrid, plain = cosim.run(loop(True)), cosim.run(loop(False))
    assert hybrid.summary["status"] == plain.summary["status"] == "ok"
    assert np.array_equal(hybrid.time, plain.time)
    for name in ("plant.plant_y_0_[0]", "lag.y[0]"):
        assert np.max(np.abs(hybrid[name] - plain[name])) <= 1e-14
