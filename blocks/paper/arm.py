"""The two-link planar arm of the paper, eq. (6.1).

    D(q) q'' + H(q, q') q' + G(q) = tau + d

with uniform links of equal length l (m), masses m1, m2 (kg), gravity g (m/s^2), gravity
entering through cos q1 and cos(q1 + q2). State x = (q1, q2, q1', q2').
"""
from __future__ import annotations

from cosim.core.block import Block, Param


class TwoLinkArm(Block):
    type_name = "two_link_arm"
    doc = ("Two-link planar arm (6.1). Inputs `tau` (applied torque), `d` (disturbance), "
           "N.m; outputs `q` (rad), `qdot` (rad/s).")
    params = (
        Param("m1", "float", default=1.0, minimum=0.0, exclusive_minimum=True, unit="kg",
              doc="true mass of link 1"),
        Param("m2", "float", default=1.0, minimum=0.0, exclusive_minimum=True, unit="kg",
              doc="true mass of link 2"),
        Param("length", "float", default=1.0, minimum=0.0, exclusive_minimum=True, unit="m"),
        Param("g", "float", default=9.81, minimum=0.0, unit="m/s2"),
        Param("q0", "vector", default=[0.0, 0.0], unit="rad", doc="initial joint angles"),
        Param("qdot0", "vector", default=[0.0, 0.0], unit="rad/s", doc="initial joint rates"),
    )

    def configure(self) -> None:
        self.add_input("tau", 2, "N.m")
        self.add_input("d", 2, "N.m")
        self.add_output("q", 2, "rad")
        self.add_output("qdot", 2, "rad/s")
        self.initial_state = self.vector("q0", 2) + self.vector("qdot0", 2)

    def outputs(self, m, t, x, u):
        return [[x[0], x[1]], [x[2], x[3]]]

    def derivatives(self, m, t, x, u):
        p = self.p
        q1, q2, w1, w2 = x
        tau, d = u
        ml2 = p.m2 * p.length * p.length
        c2 = m.cos(q2)
        s2 = m.sin(q2)
        c1 = m.cos(q1)
        c12 = m.cos(q1 + q2)
        d11 = p.m1 * p.length * p.length / 3.0 + ml2 * (4.0 / 3.0 + c2)
        d12 = ml2 * (1.0 / 3.0 + 0.5 * c2)
        d22 = ml2 / 3.0
        # H(q, q') q'
        h1 = -ml2 * s2 * w2 * w1 - 0.5 * ml2 * s2 * w2 * w2
        h2 = 0.5 * ml2 * s2 * w1 * w1
        gl = p.g * p.length
        g1 = 0.5 * p.m1 * gl * c1 + p.m2 * gl * (0.5 * c12 + c1)
        g2 = 0.5 * p.m2 * gl * c12
        r1 = tau[0] + d[0] - h1 - g1
        r2 = tau[1] + d[1] - h2 - g2
        determinant = d11 * d22 - d12 * d12
        a1 = (d22 * r1 - d12 * r2) / determinant
        a2 = (d11 * r2 - d12 * r1) / determinant
        return [w1, w2, a1, a2]
