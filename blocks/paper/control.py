"""The controller blocks of the paper's Figure 2 (Sections 2-5).

reference       qbar, qr', qr'', S from (2.4)-(2.8)
adaptive_law    the regressor Y(q, q', qr', qr'') and the model torque Y P-hat
vsc             the switching term: none, -d0 sgn(S), or -d0 sat(S/phi)
estimator       P-hat' = -Gamma^-1 Y^T S - sigma Gamma^-1 P-hat, sigma switching or off
"""
from __future__ import annotations

from cosim.core.block import Block, Param

_POSITIVE = dict(minimum=0.0, exclusive_minimum=True)


class ReferenceGenerator(Block):
    """Reference variables of (2.4)-(2.8), Lambda = diag(lambda)."""

    type_name = "reference"
    doc = ("Reference variables (2.4)-(2.8). Inputs `q`, `qdot`, `qd`, `qd_dot`, `qd_ddot`; "
           "outputs `qbar` = q - qd, `qr_dot`, `qr_ddot`, `s` = q' - qr'.")
    params = (Param("lam", "vector", default=[20.0, 15.0], unit="1/s", **_POSITIVE,
                    doc="diagonal of Lambda"),
              Param("size", "int", default=2, minimum=1, structural=True))

    def configure(self) -> None:
        n = self.p.size
        self.vector("lam", n)
        for name in ("q", "qdot", "qd", "qd_dot", "qd_ddot"):
            self.add_input(name, n)
        self.add_output("qbar", n, "rad", depends_on=["q", "qd"])
        self.add_output("qr_dot", n, "rad/s", depends_on=["q", "qd", "qd_dot"])
        self.add_output("qr_ddot", n, "rad/s2", depends_on=["qdot", "qd_dot", "qd_ddot"])
        self.add_output("s", n, "rad/s", depends_on=["q", "qdot", "qd", "qd_dot"])

    def outputs(self, m, t, x, u):
        q, qdot, qd, qd_dot, qd_ddot = u
        lam = self.p.lam
        qbar = [a - b for a, b in zip(q, qd)]
        qr_dot = [v - k * e for v, k, e in zip(qd_dot, lam, qbar)]
        qr_ddot = [a - k * (w - v) for a, k, w, v in zip(qd_ddot, lam, qdot, qd_dot)]
        s = [w - r for w, r in zip(qdot, qr_dot)]
        return [qbar, qr_dot, qr_ddot, s]


class AdaptiveLaw(Block):
    """Regressor Y with D qr'' + H qr' + G = Y P, P = (m1, m2), and the torque Y P-hat."""

    type_name = "adaptive_law"
    doc = ("Regressor Y(q, q', qr', qr'') of the arm and model torque Y P-hat. Inputs `q`, "
           "`qdot`, `qr_dot`, `qr_ddot`, `p_hat`; outputs `tau` = Y P-hat, `regressor` "
           "(Y row by row: Y11, Y12, Y21, Y22).")
    params = (Param("length", "float", default=1.0, unit="m", **_POSITIVE,
                    doc="link length the controller assumes"),
              Param("g", "float", default=9.81, minimum=0.0, unit="m/s2"))

    def configure(self) -> None:
        for name in ("q", "qdot", "qr_dot", "qr_ddot", "p_hat"):
            self.add_input(name, 2)
        self.add_output("tau", 2, "N.m", depends_on=["q", "qdot", "qr_dot", "qr_ddot", "p_hat"])
        self.add_output("regressor", 4, depends_on=["q", "qdot", "qr_dot", "qr_ddot"])

    def regressor(self, m, q, qdot, qr_dot, qr_ddot) -> list:
        p = self.p
        l2 = p.length * p.length
        gl = p.g * p.length
        c1, c2, s2 = m.cos(q[0]), m.cos(q[1]), m.sin(q[1])
        c12 = m.cos(q[0] + q[1])
        y11 = l2 * qr_ddot[0] / 3.0 + 0.5 * gl * c1
        y12 = (l2 * ((4.0 / 3.0 + c2) * qr_ddot[0] + (1.0 / 3.0 + 0.5 * c2) * qr_ddot[1]
                     - s2 * qdot[1] * qr_dot[0] - 0.5 * s2 * qdot[1] * qr_dot[1])
               + gl * (0.5 * c12 + c1))
        y22 = (l2 * ((1.0 / 3.0 + 0.5 * c2) * qr_ddot[0] + qr_ddot[1] / 3.0
                     + 0.5 * s2 * qdot[0] * qr_dot[0])
               + 0.5 * gl * c12)
        return [y11, y12, 0.0, y22]

    def outputs(self, m, t, x, u):
        q, qdot, qr_dot, qr_ddot, p_hat = u
        y = self.regressor(m, q, qdot, qr_dot, qr_ddot)
        tau = [y[0] * p_hat[0] + y[1] * p_hat[1], y[2] * p_hat[0] + y[3] * p_hat[1]]
        return [tau, y]


class SwitchingTerm(Block):
    """The variable-structure term: 0, -d0 sgn(S) (law 1) or -d0 sat(S/phi) (laws 3, 4)."""

    type_name = "vsc"
    doc = ("Variable-structure term. Input `s`; output `tau` = 0, -d0 sgn(S) or "
           "-d0 sat(S/phi) by `mode` (none, sgn, sat).")
    params = (
        Param("mode", "str", default="sat", choices=("none", "sgn", "sat"), structural=True),
        Param("d0", "vector", default=[2.0, 2.0], minimum=0.0, unit="N.m",
              doc="switching gain, the disturbance bound"),
        Param("phi", "vector", default=[0.1, 0.1], unit="rad/s", **_POSITIVE,
              doc="boundary layer thickness (mode sat)"),
        Param("size", "int", default=2, minimum=1, structural=True),
    )

    def configure(self) -> None:
        n = self.p.size
        self.vector("d0", n)
        self.vector("phi", n)
        self.add_input("s", n, "rad/s")
        self.add_output("tau", n, "N.m", depends_on=[] if self.p.mode == "none" else ["s"])

    def outputs(self, m, t, x, u):
        p = self.p
        s = u[0]
        if p.mode == "sat":
            return [[-d * m.sat(v / phi) for d, v, phi in zip(p.d0, s, p.phi)]]
        if p.mode == "sgn":
            return [[-d * m.sgn(v) for d, v in zip(p.d0, s)]]
        return [[0.0] * p.size]


class GradientEstimator(Block):
    """Parameter estimate P-hat' = -Gamma^-1 Y^T S - sigma(P-hat) Gamma^-1 P-hat.

    sigma per parameter (6.10): 0 for |p| <= m0, sigma0 (|p|/m0 - 1) up to 2 m0, sigma0
    beyond (``sigma: switching``); 0 always (``sigma: off``); sigma0 always (``fixed``).
    """

    type_name = "estimator"
    doc = ("Gradient parameter estimator with optional switching sigma. Inputs `regressor` "
           "(4), `s` (2); output `p_hat` (2), state P-hat.")
    params = (
        Param("gamma_inv", "vector", default=[2.3, 2.3], **_POSITIVE,
              doc="diagonal of Gamma^-1, the adaptation gain"),
        Param("p0", "vector", default=[0.8, 1.2], unit="kg", doc="initial estimate P-hat(0)"),
        Param("sigma", "str", default="switching", choices=("off", "switching", "fixed"),
              structural=True),
        Param("sigma0", "float", default=5.0, minimum=0.0, doc="sigma's largest value"),
        Param("m0", "float", default=1.1, **_POSITIVE, unit="kg",
              doc="bound on the true |m_i| where sigma starts"),
    )

    def configure(self) -> None:
        self.vector("gamma_inv", 2)
        self.initial_state = list(self.vector("p0", 2))
        self.add_input("regressor", 4)
        self.add_input("s", 2, "rad/s")
        self.add_output("p_hat", 2, "kg")

    def outputs(self, m, t, x, u):
        return [[x[0], x[1]]]

    def sigma_of(self, m, p_hat: float):
        p = self.p
        if p.sigma == "off":
            return 0.0
        if p.sigma == "fixed":
            return p.sigma0
        return p.sigma0 * m.clip(m.abs(p_hat) / p.m0 - 1.0, 0.0, 1.0)

    def derivatives(self, m, t, x, u):
        y, s = u
        g = self.p.gamma_inv
        yts = [y[0] * s[0] + y[2] * s[1], y[1] * s[0] + y[3] * s[1]]
        return [-g[i] * yts[i] - self.sigma_of(m, x[i]) * g[i] * x[i] for i in range(2)]
