"""Hybrid blocks written for the tests of the hybrid master (issue 22), on the block
contract of ``cosim.core.hybrid``; not the block library's (``blocks/`` has its own)."""
from __future__ import annotations

import math

import cosim
from cosim.core.block import TIME_EVENT, Block, Param, Reset


class BouncingBall(Block):
    """The issue's ball: from h0 at rest, restitution e, a falling crossing of h; with
    ``stop_at`` > 0 it asks the run to stop at that impact."""

    type_name = "test_bouncing_ball"
    params = (Param("g", "float", default=9.81), Param("e", "float", default=0.8),
              Param("h0", "float", default=10.0), Param("stop_at", "int", default=0),
              Param("direction", "str", default="falling",
                    choices=("rising", "falling", "either")))

    def configure(self):
        self.add_output("h", 1, "m", depends_on=[])
        self.add_output("v", 1, "m/s", depends_on=[])
        self.initial_state = [self.p.h0, 0.0]
        self.add_zero_crossing("impact", direction=self.p.direction)
        self.impacts = 0

    def outputs(self, m, t, x, u):
        return [[x[0]], [x[1]]]

    def derivatives(self, m, t, x, u):
        return [x[1], -self.p.g]

    def zero_crossings(self, m, t, x, u):
        return [x[0]]

    def on_event(self, m, t, x, u, event):
        self.impacts += 1
        stop = self.p.stop_at > 0 and self.impacts >= self.p.stop_at
        return Reset(x=[0.0, -self.p.e * x[1]], stop=stop,
                     reason=f"the ball's impact {self.impacts}" if stop else "")


def impact_times(g: float = 9.81, e: float = 0.8, h0: float = 10.0, n: int = 10) -> list:
    """The ball's first n impact times (s), analytically."""
    v = math.sqrt(2.0 * g * h0)
    times = [math.sqrt(2.0 * h0 / g)]
    for _ in range(n - 1):
        v *= e
        times.append(times[-1] + 2.0 * v / g)
    return times


def zeno_time(g: float = 9.81, e: float = 0.8, h0: float = 10.0) -> float:
    """Where the impacts accumulate (s)."""
    v = math.sqrt(2.0 * g * h0)
    return math.sqrt(2.0 * h0 / g) + 2.0 * v * e / (g * (1.0 - e))


class Room(Block):
    """T' = (Ta - T) / tau + k q: a room at T (degC) heated by q (0 or 1)."""

    type_name = "test_room"
    params = (Param("ta", "float", default=10.0), Param("tau", "float", default=2.0),
              Param("k", "float", default=10.0), Param("t0", "float", default=15.0))

    def configure(self):
        self.add_input("q", 1)
        self.add_output("temperature", 1, "degC", depends_on=[])
        self.initial_state = [self.p.t0]

    def outputs(self, m, t, x, u):
        return [[x[0]]]

    def derivatives(self, m, t, x, u):
        return [(self.p.ta - x[0]) / self.p.tau + self.p.k * u[0][0]]


class Relay(Block):
    """A relay with hysteresis: on (1) below ``low`` when off, off (0) above ``high`` when
    on; its mode is the discrete state, changed by its two crossings."""

    type_name = "test_relay"
    params = (Param("low", "float", default=19.0), Param("high", "float", default=21.0),
              Param("on", "bool", default=True))

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [1.0 if self.p.on else 0.0]
        self.add_zero_crossing("below_low", direction="falling")
        self.add_zero_crossing("above_high", direction="rising")

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def zero_crossings(self, m, t, x, u, d):
        return [u[0][0] - self.p.low, u[0][0] - self.p.high]

    def on_event(self, m, t, x, u, d, event):
        if event == "below_low" and d[0] == 0.0:
            return Reset(d=[1.0])
        if event == "above_high" and d[0] == 1.0:
            return Reset(d=[0.0])
        return None


class FirstOrder(Block):
    """y' = (K u - y) / tau, y(0) = y0."""

    type_name = "test_first_order"
    params = (Param("gain", "float", default=2.0), Param("tau", "float", default=0.5),
              Param("y0", "float", default=0.0))

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.initial_state = [self.p.y0]

    def outputs(self, m, t, x, u):
        return [[x[0]]]

    def derivatives(self, m, t, x, u):
        return [(self.p.gain * u[0][0] - x[0]) / self.p.tau]


class DiscretePI(Block):
    """u_k = kp e_k + I_k, I_k+1 = I_k + ki T e_k, e_k = r - y_k at t_k = k T: a true
    discrete block (its output reads the error at the instant: fed through)."""

    type_name = "test_discrete_pi"
    params = (Param("kp", "float", default=0.8), Param("ki", "float", default=3.0),
              Param("r", "float", default=1.0), Param("period", "float", default=0.01),
              Param("offset", "float", default=0.0))

    def configure(self):
        self.add_input("y", 1)
        self.add_output("u", 1, depends_on=["y"])
        self.initial_discrete_state = [0.0]
        self.sample_time, self.sample_offset = self.p.period, self.p.offset

    def outputs(self, m, t, x, u, d):
        return [[self.p.kp * (self.p.r - u[0][0]) + d[0]]]

    def update(self, m, t, x, u, d):
        return [d[0] + self.p.ki * self.p.period * (self.p.r - u[0][0])]


class Step(Block):
    """A step from ``initial`` to ``final`` at ``at`` (s): a time event; the level is the
    discrete state, set by on_event (the library's step block is written the same way)."""

    type_name = "test_step"
    params = (Param("at", "float", default=0.2503), Param("initial", "float", default=0.0),
              Param("final", "float", default=1.0))

    def configure(self):
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [self.p.initial]

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def next_time_event(self, t):
        return self.p.at if t < self.p.at else None

    def on_event(self, m, t, x, u, d, event):
        return Reset(d=[self.p.final]) if event == TIME_EVENT else None


class Integrator(Block):
    """y = x, x' = u."""

    type_name = "test_integrator"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.initial_state = [0.0]

    def outputs(self, m, t, x, u):
        return [[x[0]]]

    def derivatives(self, m, t, x, u):
        return [u[0][0]]


class Sampler(Block):
    """y_k = u(t_k) held: a unit sample-and-hold at ``period`` (s), to see what a sampler
    reads at an instant where a time event happens too."""

    type_name = "test_sampler"
    params = (Param("period", "float", default=0.01),)

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])
        self.initial_discrete_state = [0.0]
        self.sample_time = self.p.period

    def outputs(self, m, t, x, u, d):
        return [[u[0][0]]]

    def update(self, m, t, x, u, d):
        return [u[0][0]]


class Toggle(Block):
    """A crossing of (t - at) whose event puts its value at -1, whose next event puts it at
    +1, and so on: it fires again at once, forever (an event iteration that never settles)."""

    type_name = "test_toggle"
    params = (Param("at", "float", default=0.0503),)

    def configure(self):
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [0.0]             # 0 before, then 1, 2, 1, 2, ...
        self.add_zero_crossing("flip", direction="either")

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def zero_crossings(self, m, t, x, u, d):
        return [t - self.p.at if d[0] == 0.0 else (-1.0 if d[0] == 1.0 else 1.0)]

    def on_event(self, m, t, x, u, d, event):
        return Reset(d=[2.0 if d[0] == 1.0 else 1.0])


def diagram(*blocks, connections=(), t_end: float = 1.0, step: float = 1e-3,
            **settings) -> cosim.Diagram:
    """A diagram of ``blocks`` with ``connections`` (source, target) and settings."""
    result = cosim.Diagram()
    result.add(*blocks)
    for source, target in connections:
        result.connect(source, target)
    result.settings.t_end, result.settings.step = t_end, step
    result.settings.error_estimate = "none"
    for key, value in settings.items():
        setattr(result.settings, key, value)
    return result
