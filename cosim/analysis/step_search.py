"""The searches for the largest stable step (s) of the stability predictor: doubling then
bisection over a continuous step, or the largest T_base / N when sampled blocks allow only
the steps dividing their sample times. Each takes ``stable(h) -> bool``; one boundary
between stable and unstable steps is assumed.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from cosim.core.block_options import whole_multiple
from cosim.core.diagram import Diagram

#: relative width the largest stable step is bisected to
BISECTION = 1e-3


def search_step(stable: Callable[[float], bool], h0: float, largest: float) -> float | None:
    """The largest stable step by doubling from h0 (up to ``largest``) or halving (down to
    1e-6 h0), then bisection to BISECTION; None when every step tried is unstable."""
    if stable(h0):
        low, high = h0, None
        while high is None:
            if low * 2 > largest:
                return largest if stable(largest) else bisect(stable, low, largest)
            if stable(low * 2):
                low *= 2
            else:
                high = low * 2
        return bisect(stable, low, high)
    high = h0
    while high > h0 * 1e-6:
        if stable(high / 2):
            return bisect(stable, high / 2, high)
        high /= 2
    return None


def base_period(diagram: Diagram) -> float | None:
    """The largest step that divides every sample time (s): the diagram's step times the
    greatest common divisor of the sample times in steps; None without sampled blocks."""
    h0 = diagram.settings.step
    periods = [whole_multiple(o.sample_time, h0) for o in diagram.options.values()
               if o.sampled]
    if not periods:
        return None
    return h0 * int(np.gcd.reduce([int(p) for p in periods]))


#: the largest N tried for a step T_base / N
MAX_DIVISOR = 1 << 16


def largest_divisor_step(stable, base: float, h0: float) -> float | None:
    """The largest stable base / N, N = 1, 2, ...: doubling N until stable, then bisection
    over the integers between (one boundary assumed, as for the step itself)."""
    if stable(base):
        return base
    low = 1                                  # unstable at base / low
    high = 2
    while not stable(base / high):
        low, high = high, high * 2
        if high > MAX_DIVISOR:
            return None
    while high - low > 1:                    # unstable at low, stable at high
        middle = (low + high) // 2
        low, high = (low, middle) if stable(base / middle) else (middle, high)
    return base / high


def bisect(stable, low: float, high: float) -> float:
    """The stable end (s) of [low, high] (stable at low, not at high) bisected to
    BISECTION relative width."""
    while high - low > BISECTION * low:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stable(middle) else (low, middle)
    return low


def largest_multiple_step(stable, base: float, largest: float) -> float | None:
    """The largest stable M base (M = 1, 2, ...; up to ``largest``), by doubling M then
    bisection over the integers; below base: the largest stable base / N. For diagrams
    whose periods (discrete clocks, recurring time events) allow any step commensurate
    with them: the map then spans a few steps (``cosim.analysis.map_period``)."""
    if not stable(base):
        return largest_divisor_step(stable, base, base)
    top = max(1, int(largest / base * (1 + 1e-12)))
    low, high = 1, 2                         # stable at low base
    while high <= top and stable(base * high):
        low, high = high, high * 2
    if high > top:
        if low == top or stable(base * top):
            return base * top
        high = top
    while high - low > 1:                    # stable at low, unstable at high
        middle = (low + high) // 2
        low, high = (middle, high) if stable(base * middle) else (low, middle)
    return base * low


def period_tick(periods: list[float]) -> float | None:
    """The largest time (s) every period (and offset) is a whole multiple of (None if
    there is none): the greatest common divisor of them as fractions of 1 ns."""
    from fractions import Fraction
    from math import gcd, lcm

    fractions = [Fraction(p).limit_denominator(10 ** 9) for p in periods if p > 0]
    if not fractions:
        return None
    denominator = lcm(*[f.denominator for f in fractions])
    numerators = [int(f * denominator) for f in fractions]
    return gcd(*numerators) / denominator
