"""FMUs inside hybrid diagrams (issue 22): a discrete PI controller and a relay with
hysteresis driving co-simulation FMU plants, against the native version of the same
diagram (itself checked against the difference equation, python-control and the analytic
switching and impact times in test_hybrid_discrete.py, test_hybrid_thermostat.py and
test_hybrid_ball.py); model-exchange FMUs (a bouncing ball, a step with an integrator, the
discrete PI) whose events run in the master's one event loop beside native crossings.

The FMUs are the native blocks exported by the project's own export (FMI 2 CS or ME)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.fmi.exporter.package import export_fmu
from cosim.fmi.importer.factory import make_fmu_block
from cosim.core.block import Block, Param, Reset
from tests.hybrid_blocks import (
    BouncingBall,
    DiscretePI,
    FirstOrder,
    Integrator,
    Relay,
    Room,
    Sampler,
    Step,
    diagram,
    impact_times,
)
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


# -- model-exchange FMUs: their events in the master's running loop ---------------------
class Ball(BouncingBall):
    """The test ball with its reset an expression, so it exports (no Python counter)."""

    type_name = "test_exported_ball"

    def on_event(self, m, t, x, u, event):
        return Reset(x=[0.0, -self.p.e * x[1]])


class Level(Block):
    """Counts the passes of its input through ``level`` (a native crossing, either way)."""

    type_name = "test_level"
    params = (Param("level", "float", default=5.0),)

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [0.0]
        self.add_zero_crossing("passes", direction="either")

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def zero_crossings(self, m, t, x, u, d):
        return [u[0][0] - self.p.level]

    def on_event(self, m, t, x, u, d, event):
        return Reset(d=[d[0] + 1.0])


def ball_diagram(ball, h="ball.h"):
    return diagram(ball, Level("level"), Sampler("s", period=0.0037), t_end=8.0,
                   connections=[(h, "level.u"), (h, "s.u")])


def step_diagram(*blocks, connections):
    return diagram(*blocks, Sampler("s", period=0.0037), t_end=1.0, connections=connections)


def me_fmu(folder, name, native, blocks):
    path = export_fmu(native, blocks, folder / f"{name}_me.fmu", "2", "me").path
    return make_fmu_block(name, {"path": str(path), "interface": "me"}, folder)


def last_rows(results):
    """The last row at each time (after an event), as the native run's grid rows."""
    return np.append(np.diff(results.time) > 0, True)


def test_a_model_exchange_ball_and_native_crossings_share_one_event_loop(plants):
    """The ball's event indicator (an ME FMU) and a native level crossing on its height
    are located by the same search in the same loop: the native diagram's events and
    values (measured: equal, difference 0.0)."""
    native = cosim.run(ball_diagram(Ball("ball")))
    ball = me_fmu(plants["folder"], "ball", diagram(Ball("ball"), t_end=8.0), ["ball"])
    assert ball.joins_continuous_system and ball.has_state_events
    mixed = cosim.run(ball_diagram(ball, "ball.ball_h_0_"))
    assert mixed.summary["status"] == "ok", mixed.summary.get("message")
    assert [e[3] for e in mixed.events] == [
        "indicator_0" if e[3] == "impact" else e[3] for e in native.events]
    times = np.array([e[0] for e in mixed.events])
    assert len(times) == 7
    assert np.max(np.abs(times - [e[0] for e in native.events])) < 1e-12
    assert np.max(np.abs(mixed["ball.ball_h_0_[0]"] - native["ball.h[0]"])) < 1e-12
    assert np.max(np.abs(mixed["s.y[0]"] - native["s.y[0]"])) < 1e-12
    assert impact_times()[0] == pytest.approx(times[1], abs=1e-9)


def test_a_model_exchange_fmus_time_event_cuts_the_masters_step(plants):
    """A step at 0.2503 s inside an ME FMU (with an integrator): its nextEventTime is a
    time event of the master, landed on exactly: the integral is exact."""
    native_blocks = lambda: (Step("step"), Integrator("integral"))     # noqa: E731
    native = cosim.run(step_diagram(*native_blocks(), connections=[
        ("step.y", "integral.u"), ("integral.y", "s.u")]))
    export = diagram(*native_blocks(), connections=[("step.y", "integral.u")])
    fmu_block = me_fmu(plants["folder"], "g", export, ["step", "integral"])
    mixed = cosim.run(step_diagram(fmu_block, connections=[("g.integral_y_0_", "s.u")]))
    assert mixed.summary["status"] == "ok", mixed.summary.get("message")
    assert [(e[0], e[2], e[3]) for e in mixed.events] == [(0.2503, "time", "nextEventTime")]
    assert abs(mixed["g.integral_y_0_[0]"][-1] - (1.0 - 0.2503)) < 1e-12
    assert np.max(np.abs(mixed["s.y[0]"] - native["s.y[0]"])) < 1e-12


def test_a_stateless_model_exchange_pi_drives_a_native_plant(plants):
    """The discrete PI exported as an ME FMU (no state; its instants are time events known
    only after its initialization) on the native plant: the native loop's numbers on every
    time. Such an FMU steps itself (cosim.fmi.importer.model_exchange: its time events are
    handled inside its own step, as a CS FMU's), so they are not the master's events."""
    native = cosim.run(_pi_with_sampler(FirstOrder("plant"), DiscretePI("pi")))
    pi = me_fmu(plants["folder"], "pi", pi_loop(FirstOrder("plant")), ["pi"])
    mixed = cosim.run(_pi_with_sampler(FirstOrder("plant"), pi, y="pi.pi_y_0_",
                                       u="pi.pi_u_0_"))
    assert mixed.summary["status"] == "ok", mixed.summary.get("message")
    assert not mixed.events and len(mixed.time) == len(native.time)
    last = last_rows(mixed)
    assert np.array_equal(mixed.time[last], native.time)
    assert np.max(np.abs(mixed["plant.y[0]"][last] - native["plant.y[0]"])) < 1e-12
    assert np.max(np.abs(mixed["pi.pi_u_0_[0]"][last] - native["pi.u[0]"])) < 1e-12


def _pi_with_sampler(plant, pi, y="pi.y", u="pi.u"):
    return diagram(plant, pi, Sampler("s", period=0.0037),
                   connections=[("plant.y", y), (u, "plant.u"), ("plant.y", "s.u")])
