"""The Gauss-Seidel coupling on the hybrid master: blocks advanced in sequence.

On ``coupling: gauss-seidel`` each segment of the hybrid master (``cosim.solvers.hybrid``:
it ends at the next grid point, sample instant, time event or located crossing) is a
sweep, as the held-input master's Gauss-Seidel step (``cosim.solvers.interpreted``): the
blocks with a continuous state are integrated one after the other in evaluation order,
each with its inputs held, read from the outputs of the segment's start except those of
the blocks already advanced, whose outputs at the segment's end (evaluated from their new
state with their own held inputs) they read. At the segment's end every output is
evaluated (the exchange) and the points' rules are the hybrid master's.

Where events are located (docs/master.md): as on the Jacobi hybrid master
(``cosim.solvers.hybrid_jacobi``), by the Illinois search inside the segment, a probe at
tau being the sweep over [t, tau]; the crossings read the outputs the sweep produced (the
advanced blocks' outputs at tau) and the others held at the segment's start. So a
crossing of a block's own state, or of an input wired straight to an advanced block's
output (a relay reading a room's temperature), is located to ``event_tolerance`` inside
the step; a crossing reading a block evaluated only at the exchange (a gain between) fires
at the step's end. Without events the numbers are those of the held-input Gauss-Seidel
master. Native blocks only (no FMUs, no step control: refused in
``cosim.solvers.hybrid_rules``).
"""
from __future__ import annotations

import math

from cosim.core.mathops import FLOAT_MATH
from cosim.core.methods import RK4
from cosim.solvers.hybrid_jacobi import JacobiHybridMaster


class GaussSeidelHybridMaster(JacobiHybridMaster):
    """The hybrid master with its integrated blocks advanced in sequence over a segment."""

    def __init__(self, diagram, wiring):
        super().__init__(diagram, wiring)
        self.swept: list = self.values[:]

    def integrate_from(self, t: float, state: list[float], h: float) -> list[float]:
        """The stacked state after h (s) from (t, state): each integrated block in turn by
        RK4 with ``substeps`` steps, its inputs held (those advanced before it at t + h)."""
        m, outputs = FLOAT_MATH, self.plan.outputs
        values = self.held_values[:]
        end = t + h
        if abs(h - self.h) <= 4.0 * math.ulp(abs(end)):   # a whole communication step (up
            h = self.h                                    # to the grid's rounding): its h
        dt = h / self.substeps
        new: list[float] = []
        for i, a, b, derivative, src in self.system.integrated:
            self.current = i
            u = [values[s][p][e] for s, p, e in src]

            def f(time: float, xi: list, u=u, derivative=derivative) -> list:
                return derivative(m, time, xi, u)
            xi = state[a:b]
            for j in range(self.substeps):
                xi = RK4.step(f, t + j * dt, xi, dt)
            values[i] = outputs[i](m, end, xi, u)
            new += xi
        self.swept = values
        return new

    def evaluate_state(self, t: float, state: list[float]) -> None:
        """The states at t; while the search probes, the outputs are those the sweep to t
        produced (the others held at the segment's start), else every output is evaluated
        at t (the exchange at the segment's end)."""
        for i, a, b, _, _ in self.system.integrated:
            self.x[i] = state[a:b]
        self.time = t
        if self.probing:
            self.values[:], self.inputs[:] = self.swept, self.held_inputs
            return
        self.now = set()
        self.evaluate_at(t)
