"""The model-exchange integrator against analytic solutions, on plain Python models."""
from __future__ import annotations

import math

import pytest

from cosim.core.errors import SimulationError
from cosim.solvers.events import EventIntegrator, rk4_step
from cosim.solvers.steppers import method_stepper as rk4_stepper

G, E = 9.81, 0.8


class Ball:
    """A bouncing ball as a ContinuousModel: x = [h, v], z = [h]."""

    def __init__(self):
        self.events = []

    def state_derivatives(self, t, x):
        return [x[1], -G]

    def indicators(self, t, x):
        return [x[0]]

    def step_completed(self):
        return False

    def handle_event(self, t, x):
        h, v = x
        if v >= 0:
            return x, None
        self.events.append(t)
        return [abs(h), -E * v], None            # reflected: z > 0 again after the bounce


def analytic_bounces(h0: float, n: int) -> list[float]:
    t = math.sqrt(2 * h0 / G)
    v = G * t
    times = [t]
    for _ in range(n - 1):
        v *= E
        t += 2 * v / G
        times.append(t)
    return times


def run(model, x0, t_end, h, substeps=1, next_time=None):
    integrator = EventIntegrator(model, substeps)
    integrator.start(0.0, x0, next_time)
    n = int(round(t_end / h))
    for k in range(n):
        integrator.advance(k * h, h)
    return integrator


def test_rk4_step_is_the_masters_formula():
    f = lambda t, x: [x[1], -math.sin(x[0]) + 0.1 * t]
    master = rk4_stepper(lambda m, t, x, u: f(t, x), 0.01, 1)
    assert rk4_step(f, 0.3, [0.2, -0.4], 0.01) == master(0.3, [0.2, -0.4], [])


def test_bounce_times_are_located_to_the_tolerance():
    ball = Ball()
    integrator = run(ball, [1.0, 0.0], 3.0, 0.01)
    expected = analytic_bounces(1.0, len(ball.events))
    assert len(ball.events) >= 6
    # each crossing is located to 1e-12 s * max(1, t), on the late side; the lateness is
    # carried into the next flight, so the error grows with the bounce count k
    # (measured: 2e-16, 1e-12, 4e-12, 7e-12, 1.0e-11, 1.2e-11 s)
    for k, (a, b) in enumerate(zip(ball.events, expected), start=1):
        assert abs(a - b) < 3e-12 * k
    assert abs(ball.events[0] - expected[0]) < 1e-14
    assert integrator.event_times == ball.events


def test_state_between_bounces_is_exact():
    # RK4 is exact on the quadratic h(t); at t = 0.3 (before the first bounce)
    integrator = run(Ball(), [1.0, 0.0], 0.3, 0.01)
    assert integrator.x[0] == pytest.approx(1.0 - 0.5 * G * 0.09, abs=1e-13)


class Clock:
    """x' = 1; a time event every 0.25 s resets x to 0; counts events."""

    def __init__(self):
        self.events = []

    def state_derivatives(self, t, x):
        return [1.0]

    def indicators(self, t, x):
        return []

    def step_completed(self):
        return False

    def handle_event(self, t, x):
        self.events.append(t)
        k = round(t / 0.25)
        return [0.0], (k + 1) * 0.25


def test_time_events_cut_the_step_exactly():
    clock = Clock()
    integrator = run(clock, [0.0], 1.0, 0.1, next_time=0.25)
    assert clock.events == pytest.approx([0.25, 0.5, 0.75, 1.0], abs=1e-14)
    assert integrator.x == [0.0]             # reset by the event at t = 1.0


class Stuck(Clock):
    def handle_event(self, t, x):
        return x, t                           # asks for another time event right now


def test_endless_events_stop_with_a_simulation_error():
    with pytest.raises(SimulationError, match="time events in one communication step"):
        run(Stuck(), [0.0], 0.1, 0.1, next_time=0.05)
