"""Zero crossings' sides and directions (cosim.solvers.crossings), and the one Illinois
search (cosim.solvers.events.locate_crossing)."""
from __future__ import annotations

import math

import pytest

from cosim.solvers.crossings import Crossing, CrossingSet
from cosim.solvers.events import locate_crossing


def one(direction: str, start: float) -> CrossingSet:
    crossings = CrossingSet([Crossing(0, "b", "c", direction)])
    crossings.start([start])
    return crossings


@pytest.mark.parametrize("direction, start, value, fires", [
    ("rising", -1.0, 1.0, True), ("rising", -1.0, 0.0, True), ("rising", 1.0, -1.0, False),
    ("falling", 1.0, -1.0, True), ("falling", 1.0, 0.0, True), ("falling", -1.0, 1.0, False),
    ("either", 1.0, -1.0, True), ("either", -1.0, 1.0, True), ("either", 1.0, 2.0, False),
    ("either", 0.0, 1.0, False),                    # no side yet at the start: no event
])
def test_a_sign_change_in_the_direction_is_an_event(direction, start, value, fires):
    assert one(direction, start).fired([value]) == ([0] if fires else [])


def test_a_value_that_stays_at_zero_fires_once():
    crossings = one("either", -1.0)
    assert crossings.fired([0.0]) == [0]
    crossings.accept([0.0])
    for _ in range(3):
        assert crossings.fired([0.0]) == []
        crossings.accept([0.0])                  # accepting again changes nothing
    assert crossings.fired([1.0]) == []          # it went on upwards: crossed already
    assert crossings.fired([-1.0]) == [0]        # back down: a crossing


def test_a_reset_to_zero_keeps_the_side_it_came_from_and_asks_for_a_probe():
    crossings = one("falling", 5.0)                # the ball above the floor
    before = crossings.side[:]
    crossings.accept([-1e-13])                     # located just past the floor
    assert crossings.settle(before, [-1e-13], [0.0]) == []   # put back on it: no event again
    assert crossings.side == [1] and crossings.at_zero == [0]
    assert crossings.fired([1e-3]) == [] and crossings.fired([-1e-3]) == [0]


def test_settle_reports_the_crossings_a_reset_made_fire():
    crossings = one("either", -1.0)
    before = crossings.side[:]
    crossings.accept([0.5])
    assert crossings.settle(before, [0.5], [-1.0]) == [0]


def test_locate_crossing_finds_a_root_to_the_tolerance_on_the_crossed_side():
    root = 1.0 / math.pi

    def probe(tau):
        return [math.sin(tau - root) + 0.1 * (tau - root)], tau

    crossed = lambda z: [0] if z[0] >= 0.0 else []           # noqa: E731
    b, payload, zb = locate_crossing(probe, 0.0, probe(0.0)[0], 1.0, probe(1.0)[0],
                                     crossed, lambda b: 1e-12)
    assert 0.0 <= b - root <= 1e-12 and zb[0] >= 0.0 and payload == b


def test_locate_crossing_takes_the_earliest_of_two():
    def probe(tau):
        return [tau - 0.7, tau - 0.3], tau

    def crossed(z):
        return [j for j, v in enumerate(z) if v >= 0.0]

    b, _, _ = locate_crossing(probe, 0.0, [-0.7, -0.3], 1.0, [0.3, 0.7], crossed,
                              lambda b: 1e-13)
    assert abs(b - 0.3) <= 1e-13


def test_a_value_at_zero_the_event_did_not_move_keeps_its_crossed_side():
    crossings = one("rising", -1.0)
    before = crossings.side[:]
    crossings.accept([0.0])                         # reached 0: fired, now past it
    assert crossings.settle(before, [0.0], [0.0]) == [] and crossings.at_zero == []
    assert crossings.fired([1e-3]) == []            # going on up is no second event
