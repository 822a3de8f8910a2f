"""Integrating a model-exchange FMU over a communication step, with its events.

The continuous states are advanced by classic RK4 with ``substeps`` equal steps per
communication step (the master's method, ``cosim.core.methods.RK4``), inputs held.
Events, in the order FMI asks for them:

- time events: the step is cut at the FMU's ``nextEventTime`` and the event handled there;
- state events: after each RK4 step the event indicators are compared with their
  reference (those at its start); an indicator crossed if its reference was strictly
  positive and it is now <= 0, or strictly negative and now >= 0 (FMPy's rule); the
  crossing is located inside the step by the Illinois variant of regula falsi on the RK4
  step from its start (to a time tolerance ``event_tolerance``), the state is moved there
  and the event handled;
- step events: ``completedIntegratorStep`` asked for event mode.

Handling an event (the FMU's event iteration, new states, next event time) is the model's
business (``ContinuousModel.handle_event``); this module only decides when.

Hysteresis on the sign: after an event the indicators of the event iteration are the new
reference, and one left at about zero (``|z| <= ZERO_BAND``) is neutral: it crosses
nothing until it has left the band, and then takes the side it went to as its reference
without an event (as CVODE deactivates a root function that is zero where it restarts).
An FMU that leaves an indicator at 0 after its event therefore does not re-fire at every
step (MapleSim's Rectifier: thousands of events in a millisecond otherwise).
"""
from __future__ import annotations

from typing import Any, Callable, Protocol, Sequence

from cosim.core.errors import SimulationError
from cosim.core.methods import RK4

MAX_EVENTS_PER_STEP = 10_000
MAX_LOCATE_ITERATIONS = 200
#: an indicator this close to zero after an event is neutral until it leaves the band
ZERO_BAND = 1e-10


class ContinuousModel(Protocol):
    """What the integrator needs from a model-exchange FMU (inputs already set)."""

    def state_derivatives(self, t: float, x: list[float]) -> list[float]: ...

    def indicators(self, t: float, x: list[float]) -> list[float]:
        """Event indicators at (t, x); leaves the FMU at time t and state x."""

    def step_completed(self) -> bool:
        """completedIntegratorStep at the point last set; True if it asks for event mode."""

    def handle_event(self, t: float, x: list[float]) -> tuple[list[float], float | None]:
        """Event mode at (t, x): iterate, return the states after it and the next time
        event (None if there is none)."""


def rk4_step(f: Callable, t: float, x: list[float], dt: float) -> list[float]:
    """One RK4 step of size ``dt`` (s): the master's method, ``cosim.core.methods.RK4``."""
    return RK4.step(f, t, x, dt)


def _changed(reference: Sequence[float], after: Sequence[float]) -> list[int]:
    """Indices of indicators that crossed from their reference: strictly positive to
    <= 0, or strictly negative to >= 0 (a reference of exactly 0 is neutral)."""
    return [i for i, (a, b) in enumerate(zip(reference, after))
            if (a > 0.0 and b <= 0.0) or (a < 0.0 and b >= 0.0)]


def after_event(z: Sequence[float]) -> list[float]:
    """The reference after an event: the new indicators, those within ``ZERO_BAND`` of
    zero neutral (0.0)."""
    return [0.0 if -ZERO_BAND <= v <= ZERO_BAND else v for v in z]


def moved_on(reference: Sequence[float], z: Sequence[float]) -> list[float]:
    """The reference after a step without a crossing: the indicators at its end, a neutral
    one kept neutral while it stays within ``ZERO_BAND``."""
    return [0.0 if a == 0.0 and -ZERO_BAND <= v <= ZERO_BAND else v
            for a, v in zip(reference, z)]


def locate_crossing(probe: Callable[[float], tuple[list[float], Any]], t0: float,
                    z0: Sequence[float], t1: float, z1: Sequence[float],
                    crossed: Callable[[Sequence[float]], list[int]],
                    tolerance: Callable[[float], float]) -> tuple[float, Any, list[float]]:
    """The earliest crossing in (t0, t1] by the Illinois variant of regula falsi: the one
    event search of the master, for model-exchange FMUs' indicators and native zero
    crossings alike.

    ``probe(tau)`` -> (crossing values at tau, what the caller needs there: its state);
    ``crossed(z)`` -> the indices whose crossing lies between t0 and a point with values z
    (z1 has at least one); ``tolerance(b)`` the bracket width (s) at which the search stops.
    Returns (b, probe's payload at b or None if b is t1, the values at b): b is just after
    the crossing, within the tolerance of it, on the crossed side."""
    a, b = t0, t1
    za, zb = z0, z1
    payload = None
    kept = 0                  # +1: a was kept last time, -1: b was kept
    i = _earliest(za, zb, crossed(zb))
    fa, fb = za[i], zb[i]
    for _ in range(MAX_LOCATE_ITERATIONS):
        if b - a <= tolerance(b):
            break
        tau = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not a < tau < b:
            tau = 0.5 * (a + b)
        z_tau, at_tau = probe(tau)
        if crossed(z_tau):              # crossed before tau: tau is the new b
            b, zb, payload = tau, z_tau, at_tau
            first = _earliest(za, zb, crossed(zb))
            if first != i:
                i, fa = first, za[first]
            elif kept == 1:             # a kept twice in a row: Illinois halving
                fa *= 0.5
            fb, kept = zb[i], 1
        else:                           # not yet crossed: tau is the new a
            a, za = tau, z_tau
            fa = za[i]
            if kept == -1:
                fb *= 0.5
            kept = -1
    return b, payload, list(zb)


def _earliest(za: Sequence[float], zb: Sequence[float], changed: list[int]) -> int:
    """Of the crossings ``changed`` between a and b, the earliest by linear interpolation."""
    return min(changed, key=lambda k: za[k] / (za[k] - zb[k]) if za[k] != zb[k] else 0.0)


class EventIntegrator:
    """Advances a ``ContinuousModel`` step by step, handling its events.

    ``x`` is the current state, ``z`` the indicators there, ``next_time`` the next time
    event; ``event_times`` lists the times at which events were handled.
    """

    def __init__(self, model: ContinuousModel, substeps: int = 1,
                 event_tolerance: float = 1e-12, block: str | None = None):
        self.model = model
        self.block = block
        self.substeps = substeps
        self.tolerance = event_tolerance
        self.x: list[float] = []
        self.z: list[float] = []
        self.next_time: float | None = None
        self.time = 0.0
        self.event_times: list[float] = []
        #: a time event at the very end of a step is left to the next point (the model
        #: handles it there with the inputs of that point: ``due``), not handled with the
        #: inputs held from the step's start
        self.defer_end_events = False

    def due(self, t: float) -> bool:
        """A time event (left pending) is due at t (s)."""
        nt = self.next_time
        return nt is not None and abs(nt - t) <= 1e-12 * max(1.0, abs(t))

    def start(self, t0: float, x0: list[float], next_time: float | None) -> None:
        """Begin at t0 after initialization (its event iteration already done)."""
        self.time, self.x, self.next_time = t0, list(x0), next_time
        self.z = after_event(self.model.indicators(t0, self.x))

    def advance(self, t: float, h: float) -> list[float]:
        """Integrate from t to t + h (inputs held); return the state at t + h."""
        model = self.model
        self.time = t
        if self.defer_end_events and self.due(t):     # left from the step before
            self._event(t)
        z_now = model.indicators(t, self.x)
        if _changed(self.z, z_now):          # the inputs just set moved an indicator
            self._event(t)
        else:
            self.z = moved_on(self.z, z_now)
        dt = h / self.substeps
        t_end = t + h
        events = 0
        j = 1
        while True:
            grid = t_end if j == self.substeps else t + j * dt
            target, timed = self._target(grid)
            if timed and grid == t_end and target == grid and self.defer_end_events:
                timed = False                 # handled at the next point, with its inputs
            if target > self.time:
                if self._rk4_to(target):
                    events += 1
                    if events > MAX_EVENTS_PER_STEP:
                        raise SimulationError(f"more than {MAX_EVENTS_PER_STEP} events in one "
                                              f"communication step (chattering?)",
                                              block=self.block, time=t)
                    continue
                if model.step_completed():
                    self._event(self.time)
            if timed:
                self._event(self.time)
                events += 1
                if events > MAX_EVENTS_PER_STEP:
                    raise SimulationError(f"more than {MAX_EVENTS_PER_STEP} time events in one "
                                          f"communication step", block=self.block, time=t)
                continue
            if target == grid:
                if j == self.substeps:
                    return self.x
                j += 1

    def _target(self, grid: float) -> tuple[float, bool]:
        """Where the next RK4 step ends: the grid point, or a time event before it."""
        nt = self.next_time
        if nt is None:
            return grid, False
        slack = 1e-12 * max(1.0, abs(grid))
        if nt > grid + slack:
            return grid, False
        return (nt if nt < grid - slack else grid), True

    def _rk4_to(self, target: float) -> bool:
        """One RK4 step to ``target``; True if it stopped early at a state event."""
        model = self.model
        t0, x0, z0 = self.time, self.x, self.z
        x1 = rk4_step(model.state_derivatives, t0, x0, target - t0)
        z1 = model.indicators(target, x1)
        if not _changed(z0, z1):
            self.time, self.x, self.z = target, x1, moved_on(z0, z1)
            return False
        tau, x_tau = self._locate(t0, x0, z0, target, z1)
        self.time, self.x = tau, x_tau
        self._event(tau)
        return True

    def _locate(self, t0: float, x0: list[float], z0: list[float], t1: float,
                z1: list[float]) -> tuple[float, list[float]]:
        """The earliest indicator crossing in (t0, t1]: the time just after it, and x there."""
        model = self.model

        def probe(tau: float) -> tuple[list[float], list[float]]:
            x_tau = rk4_step(model.state_derivatives, t0, x0, tau - t0)
            return model.indicators(tau, x_tau), x_tau

        b, xb, _ = locate_crossing(probe, t0, z0, t1, z1, lambda z: _changed(z0, z),
                                   lambda b: self.tolerance * max(1.0, abs(b)))
        if xb is None:
            xb = rk4_step(model.state_derivatives, t0, x0, b - t0)
        return b, xb

    def jumped(self, t: float, x: list[float], next_time: float | None) -> None:
        """The model handled an event at t outside the integrator (a discrete input set at
        a communication point): continue from its states x after it."""
        self.time, self.x, self.next_time = t, list(x), next_time
        self.z = after_event(self.model.indicators(t, self.x))
        self.event_times.append(t)

    def _event(self, t: float) -> None:
        """Handle an event at (t, self.x) and continue from the states after it."""
        model = self.model
        model.indicators(t, self.x)           # put the FMU at (t, x) before event mode
        self.x, self.next_time = model.handle_event(t, self.x)
        self.z = after_event(model.indicators(t, self.x))
        self.time = t
        self.event_times.append(t)
