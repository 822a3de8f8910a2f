"""Kinematics of the two-link planar arm, and the blocks built on it.

Joint angles as in ``blocks.arm`` (q1 from the x axis, q2 of link 2 relative to link 1,
gravity along -y so it enters through cos q1 and cos(q1 + q2)); link lengths l1, l2 in m:

    x = l1 cos q1 + l2 cos(q1 + q2)          y = l1 sin q1 + l2 sin(q1 + q2)
    J = d(x, y)/dq,  det J = l1 l2 sin q2    (singular stretched out, q2 = 0, or folded, q2 = pi)

The functions take the math namespace ``m`` first, like every block equation, so they run
on floats in the master and can be traced with symbols for C export.

inverse_kinematics   x_d, x_d', x_d'' (m, m/s, m/s^2) -> q_d, q_d', q_d'' (rad, rad/s, rad/s^2)
                     q_d' = J^-1 x_d',  q_d'' = J^-1 (x_d'' - J' q_d')
forward_kinematics   q -> end-effector position x (m)

Elbow: ``down`` takes q2 in (0, pi), ``up`` takes q2 in (-pi, 0) (names as seen for a point
to the right of the base: with q2 > 0 the elbow lies below the line from base to hand).
q1 comes out in (-pi, pi]: a path along which link 1 would pass through q1 = pi (pointing
along -x) jumps by 2 pi there; keep such paths out, or add the turn to the trajectory.
"""
from __future__ import annotations

from typing import Sequence

from cosim.core.block import Block, Param
from cosim.core.errors import SimulationError

Matrix2 = list[list]
_POSITIVE = dict(minimum=0.0, exclusive_minimum=True)


class UnreachablePointError(SimulationError):
    """A desired end-effector point lies outside the arm's annulus |l1 - l2| <= r <= l1 + l2."""


class SingularPathError(SimulationError):
    """A desired point lies too near a singular configuration: |det J| below the bound."""


# -- functions of the arm's geometry --------------------------------------------------------
def forward_position(m, l1, l2, q: Sequence) -> list:
    """End-effector position (x, y) in m at joint angles q (rad)."""
    q12 = q[0] + q[1]
    return [l1 * m.cos(q[0]) + l2 * m.cos(q12), l1 * m.sin(q[0]) + l2 * m.sin(q12)]


def jacobian(m, l1, l2, q: Sequence) -> Matrix2:
    """J = d(x, y)/d(q1, q2) in m/rad, as rows."""
    q12 = q[0] + q[1]
    s1, c1, s12, c12 = m.sin(q[0]), m.cos(q[0]), m.sin(q12), m.cos(q12)
    return [[-l1 * s1 - l2 * s12, -l2 * s12],
            [l1 * c1 + l2 * c12, l2 * c12]]


def jacobian_dot(m, l1, l2, q: Sequence, qdot: Sequence) -> Matrix2:
    """dJ/dt along joint rates qdot (rad/s), in m/(rad s), as rows."""
    q12 = q[0] + q[1]
    w12 = qdot[0] + qdot[1]
    s1, c1, s12, c12 = m.sin(q[0]), m.cos(q[0]), m.sin(q12), m.cos(q12)
    return [[-l1 * c1 * qdot[0] - l2 * c12 * w12, -l2 * c12 * w12],
            [-l1 * s1 * qdot[0] - l2 * s12 * w12, -l2 * s12 * w12]]


def determinant(a: Matrix2):
    """Determinant of a 2 x 2 matrix."""
    return a[0][0] * a[1][1] - a[0][1] * a[1][0]


def solve2(a: Matrix2, b: Sequence) -> list:
    """x with a x = b for a 2 x 2 matrix a (Cramer's rule; a must be regular)."""
    det = determinant(a)
    return [(a[1][1] * b[0] - a[0][1] * b[1]) / det,
            (a[0][0] * b[1] - a[1][0] * b[0]) / det]


def elbow_cosine(l1, l2, point: Sequence):
    """cos q2 of the arm whose hand is at ``point``; |cos q2| > 1 means out of reach."""
    x, y = point
    return (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)


def elbow_sine(m, c2):
    """|sin q2| from cos q2 (a math domain error if |c2| > 1)."""
    return m.sqrt(1.0 - c2 * c2)


def joint_angles(m, l1, l2, point: Sequence, c2, s2) -> list:
    """Joint angles (rad) with the hand at ``point`` (m), given cos q2 and sin q2."""
    x, y = point
    a = l1 + l2 * c2                          # hand in link 1's frame: (a, b)
    b = l2 * s2
    return [m.atan2(a * y - b * x, a * x + b * y), m.atan2(s2, c2)]


def inverse_position(m, l1, l2, point: Sequence, elbow_sign: float) -> list:
    """Joint angles (rad) with the hand at ``point`` (m); elbow_sign +1: q2 > 0, -1: q2 < 0.

    The point must be reachable (|elbow_cosine| <= 1); nothing is checked here.
    """
    c2 = elbow_cosine(l1, l2, point)
    return joint_angles(m, l1, l2, point, c2, elbow_sign * elbow_sine(m, c2))


def joint_references(m, l1, l2, q: Sequence, xd_dot: Sequence, xd_ddot: Sequence
                     ) -> tuple[list, list]:
    """q_d' = J^-1 x_d' and q_d'' = J^-1 (x_d'' - J' q_d') at q_d = q (rad/s, rad/s^2)."""
    jac = jacobian(m, l1, l2, q)
    qd_dot = solve2(jac, xd_dot)
    jdot = jacobian_dot(m, l1, l2, q, qd_dot)
    rhs = [xd_ddot[i] - jdot[i][0] * qd_dot[0] - jdot[i][1] * qd_dot[1] for i in range(2)]
    return qd_dot, solve2(jac, rhs)


# -- blocks ---------------------------------------------------------------------------------
_LINKS = (
    Param("l1", "float", default=1.0, unit="m", doc="length of link 1", **_POSITIVE),
    Param("l2", "float", default=1.0, unit="m", doc="length of link 2", **_POSITIVE),
)


class InverseKinematics(Block):
    """Joint references of a Cartesian path, with reach and singularity checks."""

    type_name = "inverse_kinematics"
    doc = ("Two-link inverse kinematics. Inputs `xd`, `xd_dot`, `xd_ddot` (m, m/s, m/s2); "
           "outputs `qd`, `qd_dot` = J^-1 xd', `qd_ddot` = J^-1 (xd'' - J' qd'). A point out "
           "of reach or with |det J| < min_det stops the run with the time and the point.")
    params = _LINKS + (
        Param("elbow", "str", default="down", choices=("down", "up"), structural=True,
              doc="down: q2 in (0, pi); up: q2 in (-pi, 0)"),
        Param("min_det", "float", default=0.01, unit="m2", minimum=0.0,
              doc="smallest |det J| = l1 l2 |sin q2| accepted on the path"),
    )

    def configure(self) -> None:
        self.elbow_sign = 1.0 if self.p.elbow == "down" else -1.0
        self.add_input("xd", 2, "m")
        self.add_input("xd_dot", 2, "m/s")
        self.add_input("xd_ddot", 2, "m/s2")
        self.add_output("qd", 2, "rad", depends_on=["xd"])
        self.add_output("qd_dot", 2, "rad/s", depends_on=["xd", "xd_dot"])
        self.add_output("qd_ddot", 2, "rad/s2", depends_on=["xd", "xd_dot", "xd_ddot"])

    def outputs(self, m, t, x, u):
        p = self.p
        xd, xd_dot, xd_ddot = u
        c2 = elbow_cosine(p.l1, p.l2, xd)
        # The reach and singularity checks compare numbers, which a symbolic trace cannot
        # do, so they run only when the inputs are plain floats (the interpreted master, the
        # monolithic solver) and raise with the time and the point. A traced copy (the
        # generated loop, C export) keeps `margin` instead: its square roots fail (ValueError
        # in Python, NaN in C) exactly where the checks would, and the generated loop then
        # redoes that step through this method, which raises the error with the point.
        if isinstance(xd[0], float) and isinstance(xd[1], float):
            self.check_point(m, t, xd, c2)
        s2 = elbow_sine(m, c2)
        margin = m.sqrt(p.l1 * p.l2 * s2 - p.min_det)
        q = joint_angles(m, p.l1, p.l2, xd, c2, self.elbow_sign * s2)
        qd = [m.where(margin, angle, angle) for angle in q]   # = q; keeps margin computed
        qd_dot, qd_ddot = joint_references(m, p.l1, p.l2, q, xd_dot, xd_ddot)
        return [qd, qd_dot, qd_ddot]

    def check_point(self, m, t: float, point: Sequence[float], c2: float) -> None:
        """Raise if ``point`` (m) is out of reach or nearer a singularity than min_det."""
        p = self.p
        where = f"({point[0]:.6g}, {point[1]:.6g}) m"
        if not c2 * c2 <= 1.0:                 # also catches NaN
            distance = m.sqrt(point[0] * point[0] + point[1] * point[1])
            raise UnreachablePointError(
                f"desired point {where} is out of reach: its distance {distance:.6g} m from "
                f"the base is not in [{abs(p.l1 - p.l2):g}, {p.l1 + p.l2:g}] m",
                block=self.name, time=t)
        det = p.l1 * p.l2 * elbow_sine(m, c2)
        if det - p.min_det < 0.0:
            raise SingularPathError(
                f"desired point {where} is too near a singularity: |det J| = {det:.3g} m2 "
                f"< min_det = {p.min_det:g} m2 (cos q2 = {c2:.6g})", block=self.name, time=t)


class ForwardKinematics(Block):
    """End-effector position of the arm at joint angles q."""

    type_name = "forward_kinematics"
    doc = "Two-link forward kinematics. Input `q` (rad); output `x` (m), the hand's position."
    params = _LINKS

    def configure(self) -> None:
        self.add_input("q", 2, "rad")
        self.add_output("x", 2, "m", depends_on=["q"])

    def outputs(self, m, t, x, u):
        return [forward_position(m, self.p.l1, self.p.l2, u[0])]
