"""The monolithic solver for hybrid diagrams: the hybrid master's points, events and
updates (``cosim.solvers.hybrid``), its continuous system integrated by scipy instead of
RK4.

From each point where something jumped (an event, a sample instant) to the next instant,
time event or t_end, one ``solve_ivp`` call with ``simulation.method``, ``rtol``, ``atol``,
``max_step`` and a dense output gives the state at every grid point and to the crossing
search (the same Illinois search, probing the dense output): a crossing is located to
``event_tolerance`` on scipy's interpolant, whose own error is of the order of rtol. The
crossings are looked at on the grid, as on the master. ``method: adams`` (odeint only, no
dense output) is refused for hybrid diagrams.
"""
from __future__ import annotations

import math

from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import SimulationError
from cosim.solvers.hybrid import HybridMaster, simulate_hybrid
from cosim.solvers.raw import Progress, RawRun


class MonolithicHybridMaster(HybridMaster):
    """The hybrid master with scipy's ``solve_ivp`` over each segment."""

    def __init__(self, diagram: Diagram, wiring: Wiring):
        super().__init__(diagram, wiring)
        settings = diagram.settings
        self.method, self.rtol, self.atol = settings.method, settings.rtol, settings.atol
        self.max_step = settings.max_step or math.inf
        self.t_end = settings.t_end
        self._from: int | None = None          # the epoch the dense output starts in
        self._solution = None
        self._start, self._reach = math.inf, -math.inf

    def integrate_from(self, t: float, state: list[float], h: float) -> list[float]:
        """The stacked state at t + h, from the dense output of one solve_ivp from the last
        point where something jumped (an event, an instant: ``epoch``) on to the next
        instant or time event or t_end; (t, state) start a new solve after a jump."""
        if h == 0.0 or not state:
            return list(state)
        if self._from != self.epoch or not self._start <= t + h <= self._reach:
            self._solve(t, state, max(t + h, min(self.upcoming, self.t_end)))
        return [float(v) for v in self._solution(t + h)]

    def _solve(self, t: float, state: list[float], until: float) -> None:
        from scipy.integrate import solve_ivp           # the engines': when it runs
        derivatives = self.system.derivatives
        solution = solve_ivp(lambda s, y: derivatives(s, [float(v) for v in y]),
                             (t, until), state, method=self.method, rtol=self.rtol,
                             atol=self.atol, max_step=self.max_step, dense_output=True)
        if not solution.success:
            raise SimulationError(f"scipy {self.method} failed: {solution.message}",
                                  time=t)
        self._from, self._solution = self.epoch, solution.sol
        self._start, self._reach = t, until
        self.system.t_now = None           # the buffers hold the solver's last stage


def simulate_hybrid_monolithic(diagram: Diagram, wiring: Wiring,
                               recorded: list[tuple[int, int, slice]] | None = None,
                               progress: Progress | None = None) -> RawRun:
    """A hybrid diagram on the monolithic solver (module docstring)."""
    return simulate_hybrid(diagram, wiring, recorded, progress,
                           master=MonolithicHybridMaster)

