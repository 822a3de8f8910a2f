"""rate_limiter and backlash (category nonlinear): blocks that act at communication points.

Their switches depend on the output at the previous time step, not on any function of
state and input, so they are not zero crossings: as Simulink defines them, each acts at
the communication points t_k = k h against its output there, y_k-1, kept in the discrete
state. ``sample_time`` defaults to the diagram's step (the loader fills it in: a class
attribute ``sample_time_default = "step"``); the outputs are fed through and held between
points. They run on the hybrid master, on the interpreted and generated engines (their
equations trace), and export to FMUs.
"""
from __future__ import annotations

from cosim.core.block import Param

from blocks.discrete import _Discrete


def _timing() -> tuple[Param, Param]:
    return (Param("sample_time", "float", default=None, minimum=0.0, exclusive_minimum=True,
                  unit="s", structural=True,
                  doc="the points at which it acts (default: the diagram's step)"),
            Param("sample_offset", "float", default=0.0, minimum=0.0, unit="s",
                  structural=True, doc="the first point"))


class RateLimiter(_Discrete):
    """y_k = y_k-1 + clip(u_k - y_k-1, falling T, rising T); y_0 = u_0."""

    type_name = "rate_limiter"
    doc = ("Rate limiter: the output's rate between communication points limited to "
           "[falling, rising] (units per s; falling negative). Input `u`, output `y`.")
    equations = ("y_k = y_k-1 + clip(u_k - y_k-1, falling T, rising T), T the step; y_0 = "
                 "u_0 (Simulink's definition, against the output at the previous step)")
    events = "Acts at the communication points (a discrete state y_k-1), no zero crossing."
    example = {"rising": 1.0, "falling": -2.0}
    sample_time_default = "step"
    params = (Param("rising", "float", default=1.0, minimum=0.0, unit="1/s",
                    doc="largest rate up (unit of u per s)"),
              Param("falling", "float", default=-1.0, maximum=0.0, unit="1/s",
                    doc="largest rate down (negative)"),
              *_timing(),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="number of elements"))

    def configure(self) -> None:
        if self.p.sample_time is None:
            self.p.sample_time = 1e-3                   # outside a diagram: 1 ms
        self.add_input("u", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u"])
        self.initial_discrete_state = [0.0] * self.p.size + [0.0]   # y_k-1 ..., started
        self._clock()

    def outputs(self, m, t, x, u, d):
        p, T, started = self.p, self.p.sample_time, d[-1]
        return [[m.where(started, last + m.clip(v - last, p.falling * T, p.rising * T), v)
                 for v, last in zip(u[0], d)]]

    def update(self, m, t, x, u, d):
        return list(self.outputs(m, t, x, u, d)[0]) + [1.0]


class Backlash(_Discrete):
    """y_k = clip(y_k-1, u_k - width/2, u_k + width/2): play of total width."""

    type_name = "backlash"
    doc = ("Backlash (play) of total `width`: the output follows the input only once the "
           "play is taken up. Input `u`, output `y`.")
    equations = ("y_k = clip(y_k-1, u_k - width/2, u_k + width/2), y_-1 = initial (Simulink's "
                 "definition, at the communication points)")
    events = "Acts at the communication points (a discrete state y_k-1), no zero crossing."
    example = {"width": 0.2, "initial": 0.0}
    sample_time_default = "step"
    params = (Param("width", "float", default=1.0, minimum=0.0, doc="total play (unit of u)"),
              Param("initial", "vector", default=[0.0], doc="the output before the start"),
              *_timing(),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: the length of initial)"))

    def configure(self) -> None:
        if self.p.sample_time is None:
            self.p.sample_time = 1e-3
        n = self.p.size or len(self.p.initial)
        self.add_input("u", n)
        self.add_output("y", n, depends_on=["u"])
        self.initial_discrete_state = list(self.vector("initial", n))
        self._clock()

    def outputs(self, m, t, x, u, d):
        half = 0.5 * self.p.width
        return [[m.clip(last, v - half, v + half) for v, last in zip(u[0], d)]]

    def update(self, m, t, x, u, d):
        return list(self.outputs(m, t, x, u, d)[0])
