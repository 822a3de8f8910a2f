"""The discrete PID (category discrete): Simulink's parallel Discrete PID Controller.

At each instant t_k (period T), on the error e_k = u_k:

    P_k = kp e_k
    I_k, s_I,k+1 = integrate(integral_method, s_I,k, ki e_k)          (blocks.discrete)
    D_k = kd (e_k - e_k-1) / T                                         (no n given)
    D_k = n (kd e_k - F_k), F_k from the filter integrator on D_k       (with n):
        forward_euler   D_k = n (kd e_k - s_F,k)
        backward_euler  D_k = n (kd e_k - s_F,k) / (1 + n T)
        trapezoidal     D_k = n (kd e_k - s_F,k) / (1 + n T / 2)
        s_F,k+1 = s_F,k + T D_k
    v_k = P_k + I_k + D_k,   y_k = clip(v_k, output_limits)

Anti-windup acts on the integrator's update: clamping adds nothing to s_I while v_k is
beyond a limit and ki e_k pushes it further; back_calculation integrates
ki e_k + kb (y_k - v_k) instead of ki e_k. The outputs at an instant are computed before
the update (Simulink's order).
"""
from __future__ import annotations

from cosim.core.block import Param

from blocks.discrete import METHODS, _Discrete, _timing, integrate


class DiscretePid(_Discrete):
    """Parallel discrete PID with derivative filter, output limits and anti-windup."""

    type_name = "discrete_pid"
    doc = ("Discrete PID (Simulink's parallel form): P + I + D on the error `u` at each "
           "instant, derivative filter n, output limits, anti-windup. Output `y`.")
    equations = ("P_k = kp e_k; I_k by integral_method (forward_euler I_k = s_k, "
                 "backward_euler s_k + ki T e_k, trapezoidal s_k + ki T/2 e_k, s_k+1 = s_k "
                 "+ T (ki e_k + anti-windup term)); D_k = kd (e_k - e_k-1)/T without n, or "
                 "D_k = n (kd e_k - s_F,k) / (1, 1 + n T, 1 + n T/2 by filter_method) with "
                 "s_F,k+1 = s_F,k + T D_k; y_k = clip(P_k + I_k + D_k, output_limits)")
    example = {"kp": 1.0, "ki": 2.0, "kd": 0.1, "n": 20.0, "sample_time": 0.01}
    params = (Param("kp", "float", default=1.0, doc="proportional gain"),
              Param("ki", "float", default=0.0, unit="1/s", doc="integral gain"),
              Param("kd", "float", default=0.0, unit="s", doc="derivative gain"),
              Param("n", "float", default=None, minimum=0.0, exclusive_minimum=True,
                    unit="rad/s", doc="derivative filter coefficient (none: a backward "
                                      "difference)"),
              Param("output_limits", "vector", default=None,
                    doc="[low, high] of the output (none: no limit)"),
              Param("anti_windup", "str", default="none",
                    choices=("none", "clamping", "back_calculation"), structural=True,
                    doc="how the integrator stops winding up at a limit"),
              Param("kb", "float", default=1.0, unit="1/s",
                    doc="back-calculation gain"),
              Param("integral_method", "str", default="forward_euler", choices=METHODS,
                    structural=True, doc="the integrator's rule"),
              Param("filter_method", "str", default="forward_euler", choices=METHODS,
                    structural=True, doc="the derivative filter's rule"),
              Param("x0", "float", default=0.0, doc="the integrator's initial state"),
              *_timing())

    def configure(self) -> None:
        p = self.p
        if p.output_limits is not None and (len(p.output_limits) != 2
                                            or p.output_limits[0] > p.output_limits[1]):
            raise self.fail("output_limits", "must be [low, high] with low <= high")
        if p.anti_windup != "none" and p.output_limits is None:
            raise self.fail("anti_windup", "needs output_limits")
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])
        self.initial_discrete_state = [p.x0, 0.0]         # s_I, then s_F or e_k-1
        self._clock()

    def _terms(self, m, e, d):
        """(v_k, y_k, D_k) at the instant."""
        p, T = self.p, self.p.sample_time
        integral, _ = integrate(p.integral_method, d[0], p.ki * e, T)
        if p.n is None:
            derivative = p.kd * (e - d[1]) / T
        else:
            scale = {"forward_euler": 1.0, "backward_euler": 1.0 + p.n * T,
                     "trapezoidal": 1.0 + 0.5 * p.n * T}[p.filter_method]
            derivative = p.n * (p.kd * e - d[1]) / scale
        v = p.kp * e + integral + derivative
        y = v if p.output_limits is None else m.clip(v, *p.output_limits)
        return v, y, derivative

    def outputs(self, m, t, x, u, d):
        return [[self._terms(m, u[0][0], d)[1]]]

    def update(self, m, t, x, u, d):
        p, T, e = self.p, self.p.sample_time, u[0][0]
        v, y, derivative = self._terms(m, e, d)
        rate = p.ki * e
        if p.anti_windup == "back_calculation":
            rate = rate + p.kb * (y - v)
        elif p.anti_windup == "clamping":
            rate = m.where((v - y) * rate, 0.0, rate)       # beyond a limit, pushing on
        next_integral = d[0] + T * rate                     # s_k+1 = s_k + T w_k, every rule
        filtered = d[1] + T * derivative if p.n is not None else e
        return [next_integral, filtered]
