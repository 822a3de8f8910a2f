"""How many communication steps the stability predictor's map spans: one hyperperiod of
every periodic thing the master does besides its steps, so that the map is the same from
one hyperperiod to the next (a time-invariant map, whose spectral radius means growth).

Periodic are: sampled continuous blocks (a diagram entry's ``sample_time``, whole
multiples of the step, with their ``sample_offset``), discrete blocks' sample instants
(their own ``sample_time`` / ``sample_offset``, anywhere between grid points), and time
events that recur with a period (a block's ``event_period``: a transport delay's
``history_step``). An offset shifts the instants but not their period: the map from a grid
point over the hyperperiod is conjugate to the map from any other (the same spectrum), so
offsets only need the held outputs in the map's state (``cosim.analysis.hybrid_map``).
Non-recurring time events (a step source's switch) are not periods: a map that contains
one is a map of that span only (reported as an event within the map).
"""
from __future__ import annotations

from fractions import Fraction
from math import lcm

from cosim.core.diagram import Diagram
from cosim.core.errors import LinearizationError

#: the longest map, in communication steps
MAX_STEPS = 10_000
#: times are read as fractions with denominators up to this (1 ns resolution)
RESOLUTION = 10 ** 9


def periods(diagram: Diagram) -> list[tuple[str, float, float]]:
    """(block, period, offset) (s) of every sampled block, discrete clock and recurring
    time event of the diagram (module docstring)."""
    found = []
    for name, block in diagram.blocks.items():
        options = diagram.options_of(name)
        if getattr(block, "has_update", False) and block.sample_time is not None:
            found.append((name, float(block.sample_time), float(block.sample_offset)))
        elif options.sampled:
            found.append((name, float(options.sample_time), float(options.sample_offset)))
        recurring = getattr(block, "event_period", None)
        if recurring:
            found.append((name, float(recurring), 0.0))
    return found


def _fraction(value: float) -> Fraction:
    return Fraction(value).limit_denominator(RESOLUTION)


def map_steps(diagram: Diagram) -> int:
    """Communication steps in one hyperperiod of the diagram's periods and its step (1 if
    it has none); a LinearizationError if it is longer than MAX_STEPS."""
    h = _fraction(diagram.settings.step)
    n = 1
    for name, period, _ in periods(diagram):
        ratio = _fraction(period) / h               # the period in steps, a fraction
        # the smallest number of steps that is a whole number of periods
        n = lcm(n, ratio.numerator)
        if n > MAX_STEPS:
            raise LinearizationError(
                f"block '{name}': its period {period:g} s and the step "
                f"{float(h):g} s repeat together only after more than {MAX_STEPS} steps: "
                f"the predictor's map would span them all (choose a step that divides the "
                f"period or is a multiple of it)")
    return n
