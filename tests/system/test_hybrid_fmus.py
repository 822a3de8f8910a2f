"""FMUs inside hybrid diagrams (issue 22): a discrete PI controller and a relay with
hysteresis driving co-simulation FMU plants, against the native version of the same
diagram (itself checked against the difference equation, python-control and the analytic
switching times in test_hybrid_discrete.py and test_hybrid_thermostat.py).

The FMUs are the native plants exported by the project's own export (FMI 2 CS)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.fmi.exporter.package import export_fmu
from cosim.fmi.importer.factory import make_fmu_block
from tests.hybrid_blocks import DiscretePI, FirstOrder, Relay, Room, diagram
from tests.system.test_hybrid_thermostat import analytic_switches

pytestmark = pytest.mark.needs_cc


def pi_loop(plant, period=0.01, offset=0.0, y="plant.y", u="plant.u"):
    return diagram(plant, DiscretePI("pi", period=period, offset=offset),
                   connections=[(y, "pi.y"), ("pi.u", u)])


def thermostat(room, y="room.temperature", q="room.q"):
    return diagram(room, Relay("relay"), connections=[(y, "relay.u"), ("relay.y", q)],
                   t_end=10.0)


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    """The first-order plant and the room exported as FMI 2 co-simulation FMUs."""
    folder = tmp_path_factory.mktemp("hybrid_fmu_plants")
    return {"plant": export_fmu(pi_loop(FirstOrder("plant")), ["plant"],
                                folder / "plant.fmu", "2", "cs").path,
            "room": export_fmu(thermostat(Room("room")), ["room"], folder / "room.fmu",
                               "2", "cs").path, "folder": folder}


def fmu(plants, name):
    return make_fmu_block(name, {"path": str(plants[name]), "interface": "cs"},
                          plants["folder"])


@pytest.mark.parametrize("period, offset", [(0.01, 0.0), (2.5e-3, 0.3e-3)])
def test_a_discrete_pi_driving_a_cs_fmu_plant_equals_the_native_loop(plants, period,
                                                                     offset):
    """At instants on the grid and off it (2.5 ms with a 0.3 ms phase in a 1 ms diagram:
    the FMU is stepped to each instant), bit for bit the native loop (measured 0.0)."""
    native = cosim.run(pi_loop(FirstOrder("plant"), period, offset))
    mixed = cosim.run(pi_loop(fmu(plants, "plant"), period, offset,
                              y="plant.plant_y_0_", u="plant.plant_u_0_"))
    assert mixed.summary["status"] == "ok", mixed.summary.get("message")
    assert mixed.summary["engine"] == "interpreted"
    assert np.array_equal(mixed.time, native.time)
    assert np.max(np.abs(mixed["pi.u[0]"] - native["pi.u[0]"])) <= 1e-14
    assert np.max(np.abs(mixed["plant.plant_y_0_[0]"] - native["plant.y[0]"])) <= 1e-14


def test_a_relay_on_a_cs_fmu_room_switches_at_the_native_and_analytic_times(plants):
    """The relay's crossings read the FMU's output: located on its extrapolation, the
    FMU rolled back and stepped to each event (measured 2.3e-12 s from the native run)."""
    native = cosim.run(thermostat(Room("room")))
    room = fmu(plants, "room")
    mixed = cosim.run(thermostat(room, y="room.room_temperature_0_", q="room.room_q_0_"))
    assert mixed.summary["status"] == "ok", mixed.summary.get("message")
    times = np.array([e[0] for e in mixed.events])
    reference = np.array([e[0] for e in native.events])
    assert len(times) == len(reference) == 23
    assert [e[3] for e in mixed.events] == [e[3] for e in native.events]
    assert np.max(np.abs(times - reference)) < 1e-9
    assert np.max(np.abs(times - analytic_switches(23))) < 1e-9
    assert room.held_inputs() == [0]          # the relay's mode is held, not extrapolated


def test_without_rollback_the_fmu_sees_an_event_at_its_step_end(plants, monkeypatch):
    """An FMU that cannot save its state stays ahead: each switch reaches it at the end
    of its step, an error of up to one step per switch (measured 0.6 ms on average)."""
    from cosim.fmi.importer.block import CoSimulationFmu
    monkeypatch.setattr(CoSimulationFmu, "can_save_state", lambda self: False)
    native = cosim.run(thermostat(Room("room")))
    mixed = cosim.run(thermostat(fmu(plants, "room"), y="room.room_temperature_0_",
                                 q="room.room_q_0_"))
    assert mixed.summary["status"] == "ok"
    times = np.array([e[0] for e in mixed.events])
    reference = np.array([e[0] for e in native.events])
    assert len(times) == len(reference)
    # the first switch located on the FMU's linear extrapolation: O(h^2) (measured 2.7e-7 s)
    assert abs(times[0] - reference[0]) < 1e-6
    errors = np.abs(times - reference)
    assert 1e-6 < np.max(errors) < 1e-3 * len(times)   # O(h) per switch, not exact
