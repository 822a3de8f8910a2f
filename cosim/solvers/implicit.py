"""Continuous states integrated by an implicit, variable-step method: scipy's BDF or Radau,
for stiff systems (Reference FMUs' Roberts) that fixed-step RK4 cannot follow at the
diagram's step: a model-exchange FMU stepping itself (``integrator: bdf | radau`` on its
block) or the master's whole continuous system (``simulation.method: bdf | radau``,
``cosim.solvers.continuous``).

The same interface as ``cosim.solvers.events.EventIntegrator`` (``start``, ``advance``,
``jumped``, ``x``, ``time``, ``event_times``), so the model is stepped with it over each
communication step, inputs held: each step is cut at the FMU's time events; state events
are solve_ivp's terminal events on the event indicators (a sign change, located by
solve_ivp to about machine precision); after each solve_ivp segment completedIntegratorStep
is called once (FMI allows fewer calls than integrator steps); each event runs the FMU's
event iteration (``ContinuousModel.handle_event``). solve_ivp restarts after every event,
and at every communication step (the inputs changed): its step-size history is not kept.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from cosim.core.errors import SimulationError
from cosim.solvers.events import ContinuousModel

METHODS = {"bdf": "BDF", "radau": "Radau"}
MAX_EVENTS_PER_STEP = 10_000
#: an indicator this close to zero at a segment's start takes the domain it heads into
ZERO_BAND = 1e-10


class ImplicitIntegrator:
    """Advances a ``ContinuousModel`` by scipy's BDF or Radau, handling its events;
    ``rtol`` and ``atol`` are solve_ivp's tolerances."""

    def __init__(self, model: ContinuousModel, method: str, rtol: float, atol: float,
                 block: str | None = None):
        self.model = model
        self.method = METHODS[method]
        self.rtol, self.atol = rtol, atol
        self.block = block
        self.x: list[float] = []
        self.z: list[float] = []
        self.next_time: float | None = None
        self.time = 0.0
        self.event_times: list[float] = []
        self._solver = None                 # no indicators: the solver kept across steps
        self._solver_time = 0.0             # the communication point it has reached

    def start(self, t0: float, x0: Sequence[float], next_time: float | None) -> None:
        """Begin at t0 after initialization (its event iteration already done)."""
        self.time, self.x, self.next_time = t0, list(x0), next_time
        self.z = self.model.indicators(t0, self.x)

    def jumped(self, t: float, x: Sequence[float], next_time: float | None) -> None:
        """An event handled outside the integrator (a discrete input): go on from x (with
        a new solver)."""
        self._solver = None
        self.time, self.x, self.next_time = t, list(x), next_time
        self.z = self.model.indicators(t, self.x)
        self.event_times.append(t)

    def advance(self, t: float, h: float, same_inputs: bool = False) -> list[float]:
        """Integrate from t to t + h (inputs held); return the state at t + h.
        ``same_inputs``: the inputs are those of the step before, so an FMU without event
        indicators goes on with the same solver (its step size kept across communication
        points, the state at t + h interpolated by its dense output)."""
        end = t + h
        if self.x and not self.z:                      # no indicators: a kept solver
            if not (same_inputs and self._solver is not None
                    and abs(self._solver_time - t) <= 1e-12 * max(1.0, abs(t))):
                self.time = t
                self._solver = self._new_solver()
            return self._continue(end)
        self.time = t
        z_now = self.model.indicators(t, self.x)
        if [a > 0 for a in self.z] != [b > 0 for b in z_now]:   # the inputs moved one
            self._event(t)
        else:
            self.z = z_now
        slack = 1e-12 * max(1.0, abs(end))
        for _ in range(MAX_EVENTS_PER_STEP):
            if self.time >= end - slack:
                self.time = end
                return self.x
            stop, timed = end, False
            if self.next_time is not None and self.next_time <= end + slack:
                stop, timed = min(self.next_time, end), True
            event = self._solve(stop)
            if event or timed and self.time >= stop - slack:
                self._event(self.time)
            elif self.model.step_completed():
                self._event(self.time)
        raise SimulationError(f"more than {MAX_EVENTS_PER_STEP} events in one communication "
                              f"step (chattering?)", block=self.block, time=t)

    def _continue(self, end: float) -> list[float]:
        """No indicators: step the kept solver to or past ``end`` (it stops at a time
        event, its t_bound: the event is handled and a new solver made), interpolate the
        state at ``end``, completedIntegratorStep there."""
        model = self.model
        for _ in range(MAX_EVENTS_PER_STEP):
            solver = self._solver
            while solver.t < end and solver.status == "running":
                message = solver.step()
                if solver.status == "failed":
                    raise SimulationError(f"scipy {self.method} failed at t = {solver.t:.6g} "
                                          f"s: {message}", block=self.block, time=solver.t)
            if solver.t < end:                          # stopped at a time event
                self.time, self.x = float(solver.t), [float(v) for v in solver.y]
                self._event(self.time)
                continue
            x = solver.y if solver.t == end else solver.dense_output()(end)
            self.time, self.x, self._solver_time = end, [float(v) for v in x], end
            model.indicators(end, self.x)               # the FMU at (end, x)
            timed = self.next_time is not None and abs(self.next_time - end) <= 1e-12 * max(
                1.0, abs(end))
            if model.step_completed() or timed:
                self._event(end)
            return self.x
        raise SimulationError(f"more than {MAX_EVENTS_PER_STEP} time events in one "
                              f"communication step", block=self.block, time=end)

    def _event(self, t: float) -> None:
        """Handle an event at (t, self.x) and continue from the states after it (a new
        solver where one is kept)."""
        model = self.model
        model.indicators(t, self.x)           # put the FMU at (t, x) before event mode
        self.x, self.next_time = model.handle_event(t, self.x)
        self.z = model.indicators(t, self.x)
        self.time = t
        self.event_times.append(t)
        if self._solver is not None:
            self._solver = self._new_solver()
            self._solver_time = t

    def _solve(self, stop: float) -> bool:
        """solve_ivp from the current time to ``stop``; True if it ended at a state event."""
        from scipy.integrate import solve_ivp

        model = self.model
        if not self.x:                               # no states: nothing to integrate
            self.time = stop
            return False
        signs = self._domains()
        events = [_indicator(model, k, sign) for k, sign in enumerate(signs)]
        solution = solve_ivp(lambda t, x: model.state_derivatives(t, list(x)),
                             (self.time, stop), np.asarray(self.x, dtype=float),
                             method=self.method, rtol=self.rtol, atol=self.atol,
                             events=events or None, dense_output=True)
        if solution.status == -1:
            raise SimulationError(f"scipy {self.method} failed from t = {self.time:.6g} s: "
                                  f"{solution.message}", block=self.block, time=self.time)
        self.time, self.x = float(solution.t[-1]), [float(v) for v in solution.y[:, -1]]
        self.z = model.indicators(self.time, self.x)
        if solution.status == 1:
            self._past_the_root(solution, signs)
        return solution.status == 1

    def _past_the_root(self, solution, signs: list[bool]) -> None:
        """solve_ivp's root may lie on either side of the crossing: move to just after it
        (the indicator in its new domain, as the RK4 path's location ends), by the
        solution's dense output, so the FMU's event iteration sees the crossing."""
        k = next(i for i, times in enumerate(solution.t_events) if len(times))
        t_event, model = self.time, self.model
        delta = 1e-14 * max(1.0, abs(t_event))
        while (self.z[k] > 0) == signs[k] and delta < 1e-6 * max(1.0, abs(t_event)):
            t = t_event + delta
            self.time, self.x = t, [float(v) for v in solution.sol(t)]
            self.z = model.indicators(t, self.x)
            delta *= 4.0

    def _domains(self) -> list[bool]:
        """Each indicator's domain (z > 0) at the segment's start; one at about zero (just
        located, or left there by an event) takes the domain it is heading into (one
        explicit Euler step ahead), so that solve_ivp does not find the same root again
        at the start (hysteresis, as CVODE ignores a root at its initial point)."""
        near = [k for k, z in enumerate(self.z) if abs(z) <= ZERO_BAND]
        signs = [z > 0 for z in self.z]
        if near:
            model, t = self.model, self.time
            delta = 1e-8 * max(1.0, abs(t))
            dx = model.state_derivatives(t, self.x)
            ahead = model.indicators(t + delta, [a + delta * b for a, b in zip(self.x, dx)])
            model.indicators(t, self.x)                 # the FMU back at (t, x)
            for k in near:
                signs[k] = ahead[k] > self.z[k]
        return signs

    def _new_solver(self):
        """scipy's solver object from (time, x), bounded by the next time event."""
        from scipy.integrate import BDF, Radau

        model = self.model
        bound = self.next_time if self.next_time is not None else np.inf
        solver = {"BDF": BDF, "Radau": Radau}[self.method]
        return solver(lambda t, x: model.state_derivatives(t, list(x)), self.time,
                      np.asarray(self.x, dtype=float), bound, rtol=self.rtol, atol=self.atol)


def _indicator(model: ContinuousModel, k: int, positive: bool):
    """solve_ivp's terminal event for indicator k leaving its domain (z > 0 or z <= 0)."""
    def event(t: float, x) -> float:
        return model.indicators(t, list(x))[k]
    event.terminal = True
    event.direction = -1.0 if positive else 1.0
    return event
