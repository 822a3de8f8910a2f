"""Hysteresis on the sign of event indicators (``cosim.solvers.events``): an indicator the
event iteration leaves at about zero is neutral until it has left ``ZERO_BAND``, so it does
not re-fire at every step (MapleSim's Rectifier: thousands of events in a millisecond).

The test FMU tests/fmus/ratchet_me.c sets its indicator to exactly 0 at every event and
counts the events the master asks for; FMPy (Euler and CVode) asks for two over 3 s."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

import cosim
from cosim.solvers.events import ZERO_BAND, EventIntegrator
from tests.fmu_helpers import build_fmus, compiler

needs_fmu = [pytest.mark.needs_cc,
             pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]
CROSSINGS = [math.asin(0.5), math.pi - math.asin(0.5)]      # x = sin t through 0.5


class Ratchet:
    """The ratchet as a Python ContinuousModel: x' = cos t, z = x - level (+ ``noise``,
    alternating in sign at every call: an indicator left at ~0, not exactly 0)."""

    def __init__(self, noise: float = 0.0):
        self.level, self.noise, self.calls, self.events = 0.5, noise, 0, []

    def state_derivatives(self, t, x):
        return [math.cos(t)]

    def indicators(self, t, x):
        self.calls += 1
        return [x[0] - self.level + self.noise * (-1) ** self.calls]

    def step_completed(self):
        return False

    def handle_event(self, t, x):
        self.events.append(t)
        self.level = x[0]
        return x, None


def integrate(model, t_end=3.0, h=1e-3):
    integrator = EventIntegrator(model)
    integrator.start(0.0, [0.0], None)
    for k in range(int(round(t_end / h))):
        integrator.advance(k * h, h)
    return integrator


@pytest.mark.parametrize("noise", [0.0, 1e-14])
def test_an_indicator_left_at_zero_does_not_refire(noise):
    model = Ratchet(noise)
    integrate(model)
    assert len(model.events) == 2, model.events[:5]
    for t, expected in zip(model.events, CROSSINGS):
        assert abs(t - expected) < 1e-9


def test_a_neutral_indicator_crosses_again_once_it_left_the_band():
    """After the first event the indicator is 0 (neutral); x rises, leaves the band (its
    reference becomes positive, no event), then falls through the level: a real crossing."""
    model = Ratchet()
    integrator = integrate(model, t_end=2.0)
    assert model.events == pytest.approx([CROSSINGS[0]], abs=1e-9)
    assert integrator.z[0] > ZERO_BAND
    for k in range(1000):
        integrator.advance(2.0 + k * 1e-3, 1e-3)
    assert len(model.events) == 2 and abs(model.events[1] - CROSSINGS[1]) < 1e-9


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    if compiler() is None:
        pytest.skip("no C compiler to build test FMUs")
    return build_fmus(tmp_path_factory.mktemp("ratchet"), "ratchet_me")


@pytest.mark.parametrize("coupling", ["continuous", "jacobi"])
@pytest.mark.needs_cc
def test_the_ratchet_fmu_has_fmpys_events(fmus, coupling):
    import fmpy
    path = fmus / f"ratchet_{coupling}.yaml"
    path.write_text(f"""\
simulation: {{t_end: 3.0, step: 0.001, error_estimate: none, coupling: {coupling}}}
blocks:
  r: {{type: fmu, path: ratchet_me.fmu}}
""")
    diagram = cosim.load(path)
    run = cosim.run(diagram)
    assert run.summary["status"] == "ok", run.summary.get("message")
    times = diagram.blocks["r"].event_times
    assert len(times) == 2 and max(abs(a - b) for a, b in zip(times, CROSSINGS)) < 1e-9
    for solver in ("Euler", "CVode"):
        theirs = fmpy.simulate_fmu(str(fmus / "ratchet_me.fmu"), fmi_type="ModelExchange",
                                   stop_time=3.0, output_interval=0.001, solver=solver,
                                   output=["events"])
        assert run["r.events"][-1, 0] == theirs["events"][-1] == 2.0, solver
