"""The integrator (category continuous): y = x, x' = u, with optional limits and resets.

Without limits or reset it is a plain linear block (``linear_model``; every engine). With
``lower``/``upper`` each element has a mode in the discrete state (0 free, 1 at the upper
limit, -1 at the lower one): reaching a limit (a zero crossing of x - limit) puts x on it
and the mode there; at a limit the derivative is stopped, x' = min(u, 0) at the upper one
(max(u, 0) at the lower), and a crossing of u leaves it. ``reset: rising | falling |
either`` adds an input ``reset`` whose crossing of zero sets x to x0 (or to the input
``x0`` with ``external_x0: true``). Simulink's Integrator, on the hybrid master; its
``on_event`` is written with ``m.where`` on the mode (no Python branch on x, u or d), so
it traces: the generated engine and FMU export run it too.
"""
from __future__ import annotations

from cosim.core.block import Block, Param, Reset


class Integrator(Block):
    """y = integral of u from x0, optionally limited and reset."""

    type_name = "integrator"
    doc = ("Integrator y = x0 + int u dt, with optional limits `lower`/`upper` (derivative "
           "stopped at a limit) and `reset` (input `reset`). Input `u`, output `y`.")
    equations = ("x' = u, y = x, x(0) = x0; with limits: x stays in [lower, upper], x' = "
                 "min(u, 0) at upper, max(u, 0) at lower; a reset sets x = x0 (or the input "
                 "x0 with external_x0)")
    events = ("With limits: zero crossings x - upper, x - lower and u per element (mode in the "
              "discrete state); with reset: a crossing of the input reset in its direction.")
    example = {"x0": 0.0, "lower": -1.0, "upper": 1.0}
    params = (Param("x0", "vector", default=[0.0], doc="initial state (unit of y)"),
              Param("lower", "vector", default=None, doc="lower limit (none: no limit)"),
              Param("upper", "vector", default=None, doc="upper limit (none: no limit)"),
              Param("reset", "str", default="none",
                    choices=("none", "rising", "falling", "either"), structural=True,
                    doc="adds an input reset: x = x0 when it crosses 0 this way"),
              Param("external_x0", "bool", default=False,
                    doc="adds an input x0, the value a reset sets"),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: the length of x0)"))

    def __new__(cls, name: str = "", **values):
        """With limits or a reset the integrator is hybrid (``LimitedIntegrator``)."""
        if cls is Integrator and (values.get("lower") is not None
                                  or values.get("upper") is not None
                                  or values.get("reset", "none") != "none"
                                  or values.get("external_x0")):
            cls = LimitedIntegrator
        return super().__new__(cls)

    def configure(self) -> None:
        p = self.p
        n = p.size or len(p.x0)
        self.vector("x0", n)
        self.n = n
        self.add_input("u", n)
        self.add_output("y", n, depends_on=[])
        self.initial_state = list(p.x0)

    def outputs(self, m, t, x, u, *d):
        return [list(x)]

    def derivatives(self, m, t, x, u, *d):
        return list(u[0])

    def linear_model(self):
        n = self.n
        identity = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        zeros = [[0.0] * n for _ in range(n)]
        return zeros, identity, identity, zeros


BIG = 1.0e300


class LimitedIntegrator(Integrator):
    """The integrator with limits and/or a reset (built by ``Integrator`` for them)."""

    def configure(self) -> None:
        super().configure()
        p, n = self.p, self.n
        self.low = self.vector("lower", n) if p.lower is not None else [-BIG] * n
        self.high = self.vector("upper", n) if p.upper is not None else [BIG] * n
        if any(lo > hi for lo, hi in zip(self.low, self.high)):
            raise self.fail("lower", "must not be above upper")
        if any(not lo <= x0 <= hi for x0, lo, hi in zip(p.x0, self.low, self.high)):
            raise self.fail("x0", "must lie within [lower, upper]")
        if p.reset != "none":
            self.add_input("reset", n)
        if p.external_x0:
            if p.reset == "none":
                raise self.fail("external_x0", "needs a reset (the input x0 is what it sets)")
            self.add_input("x0", n)
        self.initial_discrete_state = [1.0 if x0 >= hi else (-1.0 if x0 <= lo else 0.0)
                                       for x0, lo, hi in zip(p.x0, self.low, self.high)]
        if p.lower is not None or p.upper is not None:
            for i in range(n):
                self.add_zero_crossing(f"upper_{i}", "rising")
                self.add_zero_crossing(f"lower_{i}", "falling")
                self.add_zero_crossing(f"leave_{i}", "either")
        if p.reset != "none":
            for i in range(n):
                self.add_zero_crossing(f"reset_{i}", p.reset)

    def linear_model(self):
        return None

    def derivatives(self, m, t, x, u, d):
        return [m.where(mode, m.min(v, 0.0), m.where(-mode, m.max(v, 0.0), v))
                for v, mode in zip(u[0], d)]

    def zero_crossings(self, m, t, x, u, d):
        values = []
        if self.p.lower is not None or self.p.upper is not None:
            for xi, v, lo, hi in zip(x, u[0], self.low, self.high):
                values += [xi - hi, xi - lo, v]
        if self.p.reset != "none":
            values += list(u[1])
        return values

    def on_event(self, m, t, x, u, d, event):
        # written with m.* so that it traces: a mode test is an m.where on d, the branch
        # that changes nothing gives back x and d as they are (the same numbers as None)
        kind, index = event.split("_")
        i = int(index)
        state, mode = list(x), list(d)
        low, high = self.low[i], self.high[i]
        free = 1.0 - m.abs(d[i])                        # 1 when the mode is 0, else 0
        if kind == "reset":
            start = u[2][i] if self.p.external_x0 else self.p.x0[i]
            state[i] = m.min(m.max(start, low), high)
            mode[i] = m.where(high - state[i], m.where(state[i] - low, 0.0, -1.0), 1.0)
        elif kind == "upper":
            state[i], mode[i] = m.where(free, high, x[i]), m.where(free, 1.0, d[i])
        elif kind == "lower":
            state[i], mode[i] = m.where(free, low, x[i]), m.where(free, -1.0, d[i])
        else:                                           # leave: u points back inside
            mode[i] = m.where(-(u[0][i] * d[i]), 0.0, d[i])
        return Reset(x=state, d=mode)
