"""Step control with hybrid blocks (issue 22): the continuous system's steps adapted by
step doubling inside each segment of the hybrid master, so a step is never judged across
an event. The thermostat at a 0.1 s communication step against its analytic switching
times, on the interpreted and generated engines."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.settings import StepControl
from tests.hybrid_blocks import Room, diagram
from tests.system.test_hybrid_thermostat import analytic_switches
from tests.unit.fmi.test_fmu_export_hybrid import ModeRelay


def thermostat(control=None, engine=None):
    return diagram(Room("room"), ModeRelay("relay"), t_end=6.0, step=0.1,
                   connections=[("room.temperature", "relay.u"), ("relay.y", "room.q")],
                   step_control=control, engine=engine)


def switching_error(results) -> float:
    times = np.array([e[0] for e in results.events])
    expected = [t for t in analytic_switches(40) if t < 6.0]
    assert len(times) == len(expected) == 13
    return float(np.max(np.abs(times - expected)))


@pytest.mark.parametrize("engine", ["interpreted", None])
def test_step_control_locates_the_switches_to_the_tolerance(engine):
    fixed = cosim.run(thermostat(engine=engine))
    controlled = cosim.run(thermostat(StepControl(tolerance=1e-12), engine))
    assert controlled.summary["status"] == "ok", controlled.summary.get("message")
    assert controlled.summary["engine"] == (engine or "generated")
    # RK4 at the fixed 0.1 s: 2.6e-7 s off; adapted inside the segments: 2.9e-10 s
    assert switching_error(fixed) > 1e-7
    assert switching_error(controlled) < 1e-9
    stats = controlled.summary["step_control"]
    assert stats["steps"] > 60 and stats["largest_step"] <= 0.1
    # the rows stay on the 0.1 s grid, plus two at each event
    assert len(controlled.time) == 61 + 2 * 13


def test_the_engines_agree_with_step_control():
    a = cosim.run(thermostat(StepControl(tolerance=1e-10), "interpreted"))
    b = cosim.run(thermostat(StepControl(tolerance=1e-10)))
    assert b.summary["engine"] == "generated"
    assert np.array_equal(a.time, b.time)
    assert np.max(np.abs(a["room.temperature[0]"] - b["room.temperature[0]"])) <= 1e-13
    assert a.summary["step_control"]["steps"] == b.summary["step_control"]["steps"]
