"""A room heated through a relay with hysteresis (on below 19, off above 21 degC): the
switching times against the analytic ones, on the hybrid master."""
from __future__ import annotations

import math

import numpy as np

import cosim
from tests.hybrid_blocks import Relay, Room, diagram


def analytic_switches(n: int, ta=10.0, tau=2.0, k=10.0, t0=15.0, low=19.0, high=21.0):
    """The first n switching times (s): heating towards ta + k tau, cooling towards ta."""
    hot = ta + k * tau
    times = [tau * math.log((hot - t0) / (hot - high))]
    while len(times) < n:
        times.append(times[-1] + tau * math.log((high - ta) / (low - ta)))
        times.append(times[-1] + tau * math.log((hot - low) / (hot - high)))
    return times[:n]


def test_the_switching_times_are_within_1e9_s_of_the_analytic_ones():
    results = cosim.run(diagram(Room("room"), Relay("relay"),
                                connections=[("room.temperature", "relay.u"),
                                             ("relay.y", "room.q")], t_end=6.0))
    assert results.summary["status"] == "ok"
    times = [t for t, _, _, _ in results.events]
    functions = [f for _, _, _, f in results.events]
    expected = [t for t in analytic_switches(40) if t < 6.0]
    assert len(times) == len(expected) == 13
    assert functions[:4] == ["above_high", "below_low", "above_high", "below_low"]
    error = np.max(np.abs(np.array(times) - expected))
    assert error < 1e-9, error
    # within the band, but for the overshoot of a located event: slope (<= 5.5 degC/s)
    # x event_tolerance (1e-12 s)
    temperature = results["room.temperature[0]"][results.time > times[0]]
    assert np.max(temperature) < 21.0 + 1e-11 and np.min(temperature) > 19.0 - 1e-11
