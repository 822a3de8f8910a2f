"""FMI 3 time-based clocks: when the importer activates an FMU's input clocks.

An input clock with ``intervalVariability`` constant (``intervalDecimal`` in the XML),
fixed, calculated or tunable (the interval from ``fmi3GetIntervalDecimal`` after
initialization; tunable: asked again after each of its ticks) ticks at
``t0 + shift + k * interval`` (``shiftDecimal`` from the XML, default 0). At a tick the
block enters event mode, activates the clock (``fmi3SetClock``), runs the event iteration,
and reads the output clocks (``fmi3GetClock``; their ticks are kept in ``ticks``).
Clocks whose ticks the FMU decides at run time in another way (changing, countdown) and
triggered input clocks are refused: cosim has nothing that would trigger them.
"""
from __future__ import annotations

from typing import Callable

from fmpy.model_description import ModelVariable

from cosim.core.errors import SimulationError

TIME_BASED = ("constant", "fixed", "calculated", "tunable")
NOT_YET_KNOWN = 0


def input_clocks(variables: list[ModelVariable]) -> list[ModelVariable]:
    """The input clocks among ``variables``."""
    return [v for v in variables if v.type == "Clock" and v.causality == "input"]


def check_clocks(fmu, interface: str, event_mode: bool) -> None:
    """Raise ``FmuError`` for input clocks cosim cannot activate."""
    clocks = input_clocks(fmu.description.modelVariables)
    for clock in clocks:
        if clock.intervalVariability not in TIME_BASED:
            raise fmu.error(f"input clock '{clock.name}' has intervalVariability "
                            f"'{clock.intervalVariability}'; cosim activates only time-based "
                            f"clocks ({', '.join(TIME_BASED)})")
    if clocks and interface == "cs" and not event_mode:
        raise fmu.error(f"has input clocks ({', '.join(c.name for c in clocks)}) but no "
                        f"event mode (hasEventMode is false), so they cannot be activated")


class ClockSchedule:
    """The ticks of an FMU's time-based input clocks, and its output clocks' ticks."""

    def __init__(self, variables: list[ModelVariable], calls: dict[str, Callable] | None,
                 block: str):
        self.inputs = input_clocks(variables)
        self.outputs = [v for v in variables if v.type == "Clock" and v.causality == "output"]
        self.calls = calls
        self.block = block
        self.ticks: dict[str, list[float]] = {v.name: [] for v in self.inputs + self.outputs}
        self._origin: dict[int, float] = {}       # vr -> time of tick number 0
        self._interval: dict[int, float] = {}
        self._count: dict[int, int] = {}

    @property
    def empty(self) -> bool:
        return not self.inputs and not self.outputs

    def start(self, t0: float) -> None:
        """After exitInitializationMode: the intervals; the first ticks at t0 + shift."""
        for clock in self.inputs:
            vr = clock.valueReference
            self._origin[vr] = t0 + float(clock.shiftDecimal or 0.0)
            self._count[vr] = 0
            self._interval[vr] = self._ask_interval(clock, t0)

    def _ask_interval(self, clock: ModelVariable, t: float) -> float:
        if clock.intervalVariability == "constant" and clock.intervalDecimal is not None:
            return float(clock.intervalDecimal)
        (interval, qualifier), = self.calls["intervals"]([clock.valueReference])
        if qualifier == NOT_YET_KNOWN or not interval > 0.0:
            raise SimulationError(f"input clock '{clock.name}': fmi3GetIntervalDecimal gave no "
                                  f"positive interval after initialization (got {interval!r})",
                                  block=self.block, time=t)
        return float(interval)

    def _next(self, vr: int) -> float:
        return self._origin[vr] + self._count[vr] * self._interval[vr]

    def next_tick(self) -> float | None:
        """The earliest next tick of an input clock, or None."""
        return min((self._next(vr) for vr in self._count), default=None)

    def due(self, t: float) -> list[ModelVariable]:
        """The input clocks that tick at t."""
        slack = 1e-12 * max(1.0, abs(t))
        return [c for c in self.inputs if abs(self._next(c.valueReference) - t) <= slack]

    def activate(self, due: list[ModelVariable]) -> None:
        """In event mode: fmi3SetClock on the clocks ticking now."""
        if due:
            self.calls["activate"]([c.valueReference for c in due])

    def after_iteration(self, t: float, due: list[ModelVariable]) -> None:
        """After the event iteration: the output clocks that ticked, the next input ticks."""
        for clock in due:
            vr = clock.valueReference
            self.ticks[clock.name].append(t)
            self._count[vr] += 1
            if clock.intervalVariability == "tunable":    # may have been retuned
                self._origin[vr], self._count[vr] = t, 1
                self._interval[vr] = self._ask_interval(clock, t)
        if self.outputs:
            active = self.calls["active"]([c.valueReference for c in self.outputs])
            for clock, on in zip(self.outputs, active):
                if on:
                    self.ticks[clock.name].append(t)


def no_clocks(block: str) -> ClockSchedule:
    """An empty schedule (FMI 2, or an FMU without clocks)."""
    return ClockSchedule([], None, block)

