"""The paper's signals of time: the desired joint trajectory (a sum of sinusoids) and the
disturbance torque."""
from __future__ import annotations

from cosim.core.block import Block, Param


class SinusoidTrajectory(Block):
    """Sum of sinusoids per element, with exact first and second derivatives.

    element i: offset_i + sum_j a_ij sin(w_ij t + phase_ij)
    """

    type_name = "sinusoid_trajectory"
    doc = ("Desired trajectory, a sum of sinusoids per element. Outputs `qd`, `qd_dot`, "
           "`qd_ddot`.")
    params = (
        Param("amplitudes", "matrix", doc="a_ij, one row per element", unit="rad"),
        Param("frequencies", "matrix", doc="w_ij, same shape", unit="rad/s"),
        Param("phases", "matrix", default=None, doc="phase_ij, same shape (default 0)",
              unit="rad"),
        Param("offset", "vector", default=[0.0], doc="constant offset per element", unit="rad"),
    )

    def configure(self) -> None:
        p = self.p
        n = len(p.amplitudes)
        if p.phases is None:
            p.phases = [[0.0] * len(row) for row in p.amplitudes]
        for name in ("frequencies", "phases"):
            rows = getattr(p, name)
            if [len(r) for r in rows] != [len(r) for r in p.amplitudes]:
                raise self.fail(name, "must have the same shape as amplitudes")
        self.vector("offset", n)
        self.add_output("qd", n, "rad")
        self.add_output("qd_dot", n, "rad/s")
        self.add_output("qd_ddot", n, "rad/s2")

    def outputs(self, m, t, x, u):
        p = self.p
        return sum_of_sinusoids(m, t, p.amplitudes, p.frequencies, p.phases, p.offset)


def sum_of_sinusoids(m, t, amplitudes, frequencies, phases, offsets) -> list:
    """Per element i: offset_i + sum_j a_ij sin(w_ij t + phase_ij), and its first and
    second time derivatives, as [values, rates, accelerations]."""
    position, velocity, acceleration = [], [], []
    for row_a, row_w, row_phase, offset in zip(amplitudes, frequencies, phases, offsets):
        value, rate, curvature = offset, 0.0, 0.0
        for a, w, phase in zip(row_a, row_w, row_phase):
            angle = w * t + phase
            s = m.sin(angle)
            value = value + a * s
            rate = rate + a * w * m.cos(angle)
            curvature = curvature - a * w * w * s
        position.append(value)
        velocity.append(rate)
        acceleration.append(curvature)
    return [position, velocity, acceleration]


class Disturbance(Block):
    """A disturbance torque of a common form, the same on every element.

    forms: ``decaying`` a/(1 + t/T) (the paper's 2/(1+t): a=2, T=1), ``constant`` a,
    ``sine`` a sin(w t), ``step`` a for t >= t0, else 0.
    """

    type_name = "disturbance"
    doc = "Disturbance d(t), forms decaying a/(1+t/T), constant, sine, step. Output `d`."
    params = (
        Param("form", "str", default="decaying", choices=("decaying", "constant", "sine", "step"),
              structural=True),
        Param("amplitude", "vector", default=[2.0], doc="a per element", unit="N.m"),
        Param("time_constant", "float", default=1.0, minimum=0.0, exclusive_minimum=True,
              doc="T of the decaying form", unit="s"),
        Param("frequency", "float", default=1.0, doc="w of the sine form", unit="rad/s"),
        Param("start", "float", default=0.0, doc="t0 of the step form", unit="s"),
        Param("size", "int", default=2, minimum=1, structural=True),
    )

    def configure(self) -> None:
        self.vector("amplitude", self.p.size)
        self.add_output("d", self.p.size, "N.m")

    def outputs(self, m, t, x, u):
        p = self.p
        if p.form == "decaying":
            shape = 1.0 / (1.0 + t / p.time_constant)
        elif p.form == "sine":
            shape = m.sin(p.frequency * t)
        elif p.form == "step":
            shape = m.where(t - p.start + 1e-12, 1.0, 0.0)
        else:
            shape = 1.0
        return [[a * shape for a in p.amplitude]]
