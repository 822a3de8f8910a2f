"""Sample instants (cosim.solvers.discrete): computed from their number, never summed."""
from __future__ import annotations

from cosim.solvers.discrete import SampleClock, coincident


def test_instants_are_computed_from_their_number():
    clock = SampleClock(0, period=0.1, offset=0.0, t_start=0.0)
    for _ in range(1000):
        clock.taken()
    assert clock.next == 1000 * 0.1                 # not 0.1 summed 1000 times
    assert clock.next == 100.0


def test_an_offset_shifts_every_instant():
    clock = SampleClock(0, period=3e-4, offset=1e-4, t_start=1.0)
    assert clock.next == 1.0 + 1e-4
    clock.taken()
    assert coincident(clock.next, 1.0004)


def test_coincident_is_rounding_only():
    assert coincident(0.07, 70 * 0.001) and coincident(1e6, 1e6 * (1 + 1e-13))
    assert not coincident(0.07, 0.07 + 1e-11)
