"""Polynomial extrapolation from past communication points, for blocks that step themselves.

A co-simulation FMU is only seen at communication points. Over the step [t_k, t_k + h]
the master predicts

- the FMU's *outputs* as the continuous blocks see them within the step, and
- the FMU's *inputs* (one value, held by the FMU over its doStep: the prediction's mean
  over the step, which makes the integral of the input over the step exact to the
  polynomial's order),

by the polynomial of order 0, 1 or 2 through the last 1, 2 or 3 communication points
(fewer at the start of a run). In Newton's form around the latest point t0,
p(t) = y0 + (t - t0)[y0, y1] + (t - t0)(t - t1)[y0, y1, y2], so p(t0) is y0 exactly: at
the communication point itself nothing is predicted. Times need not be equally spaced
(step control changes h).
"""
from __future__ import annotations

import math

#: the two Gauss-Legendre nodes on [0, 1]: the mean of a cubic over a step, exactly
GAUSS = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)


# The formulas, per element (the generated loop traces and writes these same ones:
# ``cosim.solvers.generated``).
def difference(ya, yb, ta, tb):
    """The divided difference of two values (or of two first differences, ``ta`` and
    ``tb`` then the outer times)."""
    return (ya - yb) / (ta - tb)


def linear(y0, d1, s0):
    """y0 + (t - t0)[y0, y1], with s0 = t - t0."""
    return y0 + s0 * d1


def quadratic(y0, d1, d2, s0, s1):
    """y0 + (t - t0)[y0, y1] + (t - t0)(t - t1)[y0, y1, y2], s1 = (t - t0)(t - t1)."""
    return y0 + s0 * d1 + s1 * d2


def midpoint(a, b):
    """The mean of the predictions at the two Gauss nodes."""
    return 0.5 * (a + b)


class Extrapolator:
    """The last ``order + 1`` points (t, values) of a signal, and predictions from them.

    The divided differences of the points are computed once when a point is added (or the
    history restored), not in every prediction: the same operations, so the same numbers,
    for the several predictions a step makes from them."""

    def __init__(self, order: int):
        self.order = order
        self.times: list[float] = []
        self.values: list[list[float]] = []
        self._d1: list[float] | None = None       # [y0, y1]
        self._d2: list[float] | None = None       # [y0, y1, y2]

    def push(self, t: float, values: list[float]) -> None:
        """Add the values at communication point t (s), newest first."""
        self.times.insert(0, t)
        self.values.insert(0, values)
        del self.times[self.order + 1:], self.values[self.order + 1:]
        self._differences()

    def restore(self, times: list[float], values: list[list[float]]) -> None:
        """Put back a saved history (a rolled-back step: ``cosim.solvers.step_control``)."""
        self.times, self.values = times, values
        self._differences()

    def _differences(self) -> None:
        times, values = self.times, self.values
        self._d1 = self._d2 = None
        if len(times) < 2:
            return
        t0, t1 = times[0], times[1]
        self._d1 = [difference(a, b, t0, t1) for a, b in zip(values[0], values[1])]
        if len(times) < 3:
            return
        t2 = times[2]
        d1_old = [difference(a, b, t1, t2) for a, b in zip(values[1], values[2])]
        self._d2 = [difference(a, b, t0, t2) for a, b in zip(self._d1, d1_old)]

    def at(self, t: float) -> list[float]:
        """The prediction at t (s)."""
        y0, d1 = self.values[0], self._d1
        if d1 is None:
            return y0
        s0 = t - self.times[0]
        d2 = self._d2
        if d2 is None:
            return [linear(a, b, s0) for a, b in zip(y0, d1)]
        s1 = s0 * (t - self.times[1])
        return [quadratic(a, b, c, s0, s1) for a, b, c in zip(y0, d1, d2)]

    def mean(self, t: float, h: float) -> list[float]:
        """The prediction's mean over [t, t + h] (s)."""
        if len(self.times) == 1:
            return self.values[0]
        first, second = (self.at(t + node * h) for node in GAUSS)
        return [midpoint(a, b) for a, b in zip(first, second)]
