"""Desired end-effector paths in the plane, with exact first and second derivatives.

shapes (parameter ``shape``):
    circle     x_d = centre + radius (cos a, sin a),  a = omega t + phase
    line       x_d = start + s(tau) (end - start),  tau = clip((t - t0) / duration, 0, 1),
               s = 10 tau^3 - 15 tau^4 + 6 tau^5 (quintic: rest to rest, speed and
               acceleration zero at both ends, so the path's derivatives are continuous)
    sinusoids  per axis i: offset_i + sum_j a_ij sin(w_ij t + phase_ij)

Outputs ``xd`` (m), ``xd_dot`` (m/s), ``xd_ddot`` (m/s^2); parameters not used by the chosen
shape are ignored.
"""
from __future__ import annotations

from cosim.core.block import Block, Param

from blocks.paper.trajectories import sum_of_sinusoids

_POSITIVE = dict(minimum=0.0, exclusive_minimum=True)


class CartesianTrajectory(Block):
    """The end effector's desired position x_d(t) in the plane and its derivatives."""

    type_name = "cartesian_trajectory"
    doc = ("Desired end-effector path: circle, line (quintic time law) or sinusoids per axis. "
           "Outputs `xd` (m), `xd_dot` (m/s), `xd_ddot` (m/s2).")
    params = (
        Param("shape", "str", default="circle", choices=("circle", "line", "sinusoids"),
              structural=True, doc="circle, line or sinusoids"),
        Param("centre", "vector", default=[1.0, 0.6], unit="m", doc="circle: centre (x, y)"),
        Param("radius", "float", default=0.3, unit="m", doc="circle: radius", **_POSITIVE),
        Param("omega", "float", default=1.0, unit="rad/s",
              doc="circle: angular speed along the circle (negative: clockwise)"),
        Param("phase", "float", default=0.0, unit="rad", doc="circle: angle at t = 0"),
        Param("start", "vector", default=[1.0, 0.5], unit="m", doc="line: first point"),
        Param("end", "vector", default=[1.4, 0.0], unit="m", doc="line: last point"),
        Param("duration", "float", default=2.0, unit="s", doc="line: travel time", **_POSITIVE),
        Param("t0", "float", default=0.0, unit="s", doc="line: time the motion starts"),
        Param("amplitudes", "matrix", default=[[0.2], [0.2]], unit="m",
              doc="sinusoids: a_ij, one row per axis"),
        Param("frequencies", "matrix", default=[[1.0], [2.0]], unit="rad/s",
              doc="sinusoids: w_ij, same shape"),
        Param("phases", "matrix", default=None, unit="rad",
              doc="sinusoids: phase_ij, same shape (default 0)"),
        Param("offset", "vector", default=[1.0, 0.6], unit="m", doc="sinusoids: (x, y) offset"),
    )

    def configure(self) -> None:
        p = self.p
        for name in ("centre", "start", "end", "offset"):
            self.vector(name, 2)
        if len(p.amplitudes) != 2:
            raise self.fail("amplitudes", f"must have 2 rows (x and y), got {len(p.amplitudes)}")
        if p.phases is None:
            p.phases = [[0.0] * len(row) for row in p.amplitudes]
        shape = [len(row) for row in p.amplitudes]
        for name in ("frequencies", "phases"):
            if [len(row) for row in getattr(p, name)] != shape:
                raise self.fail(name, "must have the same shape as amplitudes")
        self.add_output("xd", 2, "m")
        self.add_output("xd_dot", 2, "m/s")
        self.add_output("xd_ddot", 2, "m/s2")

    def outputs(self, m, t, x, u):
        if self.p.shape == "circle":
            return self.circle(m, t)
        if self.p.shape == "line":
            return self.line(m, t)
        return self.sinusoids(m, t)

    def circle(self, m, t) -> list:
        p = self.p
        angle = p.omega * t + p.phase
        c, s = m.cos(angle), m.sin(angle)
        rw = p.radius * p.omega
        rww = rw * p.omega
        return [[p.centre[0] + p.radius * c, p.centre[1] + p.radius * s],
                [-rw * s, rw * c],
                [-rww * c, -rww * s]]

    def line(self, m, t) -> list:
        p = self.p
        tau = m.clip((t - p.t0) / p.duration, 0.0, 1.0)
        tau2 = tau * tau
        s = tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
        s_dot = tau2 * (30.0 + tau * (-60.0 + 30.0 * tau)) / p.duration
        s_ddot = tau * (60.0 + tau * (-180.0 + 120.0 * tau)) / (p.duration * p.duration)
        delta = [p.end[i] - p.start[i] for i in range(2)]
        return [[p.start[i] + s * delta[i] for i in range(2)],
                [s_dot * delta[i] for i in range(2)],
                [s_ddot * delta[i] for i in range(2)]]

    def sinusoids(self, m, t) -> list:
        p = self.p
        return sum_of_sinusoids(m, t, p.amplitudes, p.frequencies, p.phases, p.offset)
