"""Hybrid test blocks written so that their equations trace (modes and counters in the
discrete state d, branches with m.where): the generated and compiled engines can run
them. tests/hybrid_blocks.py has the interpreted master's test blocks, some of which keep
Python state in the block (the ball's impact count) or branch in Python (the relay)."""
from __future__ import annotations

from cosim.core.block import Block, Param, Reset


class CountingBall(Block):
    """The bouncing ball of issue 22 (from h0 at rest, restitution e, a falling crossing
    of h) with its impacts counted in d; with ``stop_at`` > 0 the run stops at that
    impact."""

    type_name = "test_counting_ball"
    params = (Param("g", "float", default=9.81), Param("e", "float", default=0.8),
              Param("h0", "float", default=10.0),
              Param("stop_at", "float", default=0.0, structural=True))

    def configure(self):
        self.add_output("h", 1, "m", depends_on=[])
        self.add_output("v", 1, "m/s", depends_on=[])
        self.initial_state = [self.p.h0, 0.0]
        self.initial_discrete_state = [0.0]
        self.add_zero_crossing("impact", direction="falling")

    def outputs(self, m, t, x, u, d):
        return [[x[0]], [x[1]]]

    def derivatives(self, m, t, x, u, d):
        return [x[1], -self.p.g]

    def zero_crossings(self, m, t, x, u, d):
        return [x[0]]

    def on_event(self, m, t, x, u, d, event):
        count = d[0] + 1.0
        stop = 0.0 if self.p.stop_at <= 0 else m.where(count + 0.5 - self.p.stop_at, 1.0, 0.0)
        return Reset(x=[0.0, -self.p.e * x[1]], d=[count], stop=stop,
                     reason="the ball's last impact" if self.p.stop_at > 0 else "")


class HysteresisRelay(Block):
    """A relay with hysteresis (on = 1 below ``low``, off = 0 above ``high``), its mode
    the discrete state, switched by its two crossings (the crossing's direction says which
    way the mode goes: no branch needed)."""

    type_name = "test_hysteresis_relay"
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
        return Reset(d=[1.0 if event == "below_low" else 0.0])


class Saturating(Block):
    """An integrator x' = u held in [-limit, limit]: the mode (d[0]: -1 at the lower limit,
    0 free, +1 at the upper) is set by crossings and branched on with m.where."""

    type_name = "test_saturating_integrator"
    params = (Param("limit", "float", default=0.3),)

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.initial_state = [0.0]
        self.initial_discrete_state = [0.0]
        self.add_zero_crossing("upper", direction="rising")
        self.add_zero_crossing("leave", direction="either")

    def outputs(self, m, t, x, u, d):
        return [[x[0]]]

    def derivatives(self, m, t, x, u, d):
        return [m.where(d[0] - 0.5, 0.0, u[0][0])]

    def zero_crossings(self, m, t, x, u, d):
        # at the limit: the input's sign says when to leave it; free: the distance to it
        return [m.where(d[0] - 0.5, -1.0, x[0] - self.p.limit),
                m.where(d[0] - 0.5, u[0][0], 1.0)]

    def on_event(self, m, t, x, u, d, event):
        if event == "upper":
            return Reset(x=[self.p.limit], d=[1.0])
        return Reset(d=[m.where(d[0] - 0.5, m.where(u[0][0], d[0], 0.0), d[0])])


class Cosine(Block):
    """y = cos(w t): a source whose sign changes, for the saturating integrator."""

    type_name = "test_cosine"
    params = (Param("w", "float", default=2.0),)

    def configure(self):
        self.add_output("y", 1, depends_on=[])

    def outputs(self, m, t, x, u):
        return [[m.cos(self.p.w * t)]]


class TracedToggle(Block):
    """tests/hybrid_blocks.Toggle written with m.where: a crossing of (t - at) whose event
    puts its value at -1, the next at +1, and so on: an event iteration that never settles."""

    type_name = "test_traced_toggle"
    params = (Param("at", "float", default=0.0503),)

    def configure(self):
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [0.0]             # 0 before, then 1, 2, 1, 2, ...
        self.add_zero_crossing("flip", direction="either")

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def zero_crossings(self, m, t, x, u, d):
        return [m.where(0.5 - d[0], t - self.p.at, m.where(1.5 - d[0], -1.0, 1.0))]

    def on_event(self, m, t, x, u, d, event):
        return Reset(d=[m.where(0.5 - m.abs(d[0] - 1.0), 2.0, 1.0)])
