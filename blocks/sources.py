"""Source blocks: signals of time only (no inputs)."""
from __future__ import annotations

from blocks.elementwise import SIZE_FROM_VECTORS, elements
from cosim.core.block import Block, Param


class Constant(Block):
    """A constant vector ``value``."""

    type_name = "constant"
    doc = "Constant vector. Output `y` (size of `value`)."
    equations = "y = value"
    example = {"value": [1.0, -2.0]}
    params = (Param("value", "vector", doc="the constant output"),)

    def configure(self) -> None:
        self.add_output("y", len(self.p.value))

    def outputs(self, m, t, x, u):
        return [list(self.p.value)]


class Ramp(Block):
    """y = initial + slope * max(t - start_time, 0), element-wise."""

    type_name = "ramp"
    doc = "Ramp from `start_time`: y = initial + slope max(t - start_time, 0). Output `y`."
    equations = "y(t) = initial + slope * max(t - start_time, 0)"
    events = ("The kink at start_time is not an event (the master steps over it; "
              "put start_time on the step grid for an exact integral)")
    example = {"slope": 2.0, "start_time": 1.0, "initial": 0.5}
    params = (Param("slope", "vector", default=[1.0], unit="1/s", doc="rate (unit of y per s)"),
              Param("start_time", "float", default=0.0, unit="s", doc="when the ramp starts"),
              Param("initial", "vector", default=[0.0], doc="value before start_time"),
              SIZE_FROM_VECTORS)

    def configure(self) -> None:
        self.add_output("y", elements(self, "slope", "initial"))

    def outputs(self, m, t, x, u):
        p = self.p
        elapsed = m.max(t - p.start_time, 0.0)
        return [[y0 + k * elapsed for y0, k in zip(p.initial, p.slope)]]


class Sine(Block):
    """y = amplitude sin(frequency t + phase) + bias, element-wise (frequency in rad/s)."""

    type_name = "sine"
    doc = "Sine wave y = amplitude sin(frequency t + phase) + bias (rad/s). Output `y`."
    equations = "y(t) = amplitude * sin(frequency * t + phase) + bias"
    example = {"amplitude": 2.0, "frequency": 6.283185307179586, "phase": 0.0, "bias": 1.0}
    params = (Param("amplitude", "vector", default=[1.0], doc="peak value (unit of y)"),
              Param("frequency", "vector", default=[1.0], unit="rad/s",
                    doc="angular frequency"),
              Param("phase", "vector", default=[0.0], unit="rad", doc="phase at t = 0"),
              Param("bias", "vector", default=[0.0], doc="offset (unit of y)"),
              SIZE_FROM_VECTORS)

    def configure(self) -> None:
        self.add_output("y", elements(self, "amplitude", "frequency", "phase", "bias"))

    def outputs(self, m, t, x, u):
        p = self.p
        return [[a * m.sin(w * t + ph) + b
                 for a, w, ph, b in zip(p.amplitude, p.frequency, p.phase, p.bias)]]


class Chirp(Block):
    """A linear frequency sweep from f0 (at t = 0) to f1 (at t = t1), in Hz."""

    type_name = "chirp"
    doc = ("Linear chirp: frequency f0 Hz at t = 0 to f1 Hz at t1, y = amplitude "
           "sin(2 pi (f0 t + (f1 - f0) t^2 / (2 t1))). Output `y`.")
    equations = ("f(t) = f0 + (f1 - f0) t / t1 (Hz; the sweep goes on at the same rate after "
                 "t1, as Simulink's Chirp Signal); y(t) = amplitude * sin(2 pi (f0 t + "
                 "(f1 - f0) t^2 / (2 t1)))")
    example = {"amplitude": 1.0, "f0": 0.1, "f1": 10.0, "t1": 10.0}
    params = (Param("amplitude", "float", default=1.0, doc="peak value (unit of y)"),
              Param("f0", "float", default=0.1, minimum=0.0, unit="Hz",
                    doc="frequency at t = 0"),
              Param("f1", "float", default=1.0, minimum=0.0, unit="Hz",
                    doc="frequency at t = t1"),
              Param("t1", "float", default=100.0, minimum=0.0, exclusive_minimum=True,
                    unit="s", doc="time at which the frequency is f1"),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="number of elements (each the same signal)"))

    def configure(self) -> None:
        self.add_output("y", self.p.size)

    def outputs(self, m, t, x, u):
        p = self.p
        phase = 2.0 * m.pi * (p.f0 * t + (p.f1 - p.f0) * t * t / (2.0 * p.t1))
        return [[p.amplitude * m.sin(phase)] * p.size]


class Clock(Block):
    """y = t, the simulation time."""

    type_name = "clock"
    doc = "The simulation time: y = t (s). Output `y`."
    equations = "y(t) = t"
    example = {}
    params = ()

    def configure(self) -> None:
        self.add_output("y", 1, "s")

    def outputs(self, m, t, x, u):
        return [[t + 0.0]]
