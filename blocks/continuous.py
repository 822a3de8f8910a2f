"""Continuous linear blocks beside transfer_function and state_space: first_order,
second_order, derivative (filtered), zero_pole_gain, pid.

Each is a state space realisation (``blocks.linear._LinearBlock``) with states that mean
something (the output of a lag, the PID's integral and filter states), repeated on
``size`` independent channels, with ``linear_model()``: the master advances it exactly
where its input is held, ``cosim analyze`` reads it, an exported FMU steps it by its ZOH
matrices (their parameters are therefore fixed at export: structural).
"""
from __future__ import annotations

import cmath

import numpy as np

from cosim.core.block import Param

from blocks.linear import _block_diagonal, _LinearBlock, controllable_canonical_form

_SIZE = Param("size", "int", default=1, minimum=1, structural=True,
              doc="number of independent channels")


def _positive(name: str, default: float, unit: str, doc: str) -> Param:
    return Param(name, "float", default=default, minimum=0.0, exclusive_minimum=True,
                 unit=unit, structural=True, doc=doc)


class _Channels(_LinearBlock):
    """A SISO realisation (A, B, C, D) and its initial state, on ``size`` channels."""

    def _set_channels(self, A, B, C, D, x0) -> None:
        size = self.p.size
        self.channel_matrices = tuple(np.atleast_2d(np.asarray(M, dtype=float))
                                      for M in (A, B, C, D))
        self._set_matrices(*(_block_diagonal([M] * size) for M in self.channel_matrices))
        self.initial_state = [float(v) for v in x0] * size


class FirstOrder(_Channels):
    """y' = (k u - y) / tau: k / (tau s + 1)."""

    type_name = "first_order"
    doc = "First-order lag k / (tau s + 1), state y. Input `u`, output `y`."
    equations = "tau y' = k u - y, y(0) = y0; G(s) = k / (tau s + 1)"
    example = {"k": 2.0, "tau": 0.5}
    params = (Param("k", "float", default=1.0, structural=True, doc="static gain y/u"),
              _positive("tau", 1.0, "s", "time constant"),
              Param("y0", "float", default=0.0, doc="initial output"), _SIZE)

    def configure(self) -> None:
        p = self.p
        self._set_channels([[-1.0 / p.tau]], [[p.k / p.tau]], [[1.0]], [[0.0]], [p.y0])


class SecondOrder(_Channels):
    """y'' + 2 zeta wn y' + wn^2 y = k wn^2 u, state (y, y')."""

    type_name = "second_order"
    doc = ("Second-order system k wn^2 / (s^2 + 2 zeta wn s + wn^2), state (y, y'). "
           "Input `u`, output `y`.")
    equations = ("y'' + 2 zeta wn y' + wn^2 y = k wn^2 u, y(0) = y0, y'(0) = y_dot0; "
                 "G(s) = k wn^2 / (s^2 + 2 zeta wn s + wn^2)")
    example = {"k": 1.0, "wn": 5.0, "zeta": 0.2}
    params = (Param("k", "float", default=1.0, structural=True, doc="static gain y/u"),
              _positive("wn", 1.0, "rad/s", "natural frequency"),
              Param("zeta", "float", default=0.7, minimum=0.0, structural=True,
                    doc="damping ratio"),
              Param("y0", "float", default=0.0, doc="initial output"),
              Param("y_dot0", "float", default=0.0, doc="initial rate (unit of y per s)"),
              _SIZE)

    def configure(self) -> None:
        p = self.p
        self._set_channels([[0.0, 1.0], [-p.wn * p.wn, -2.0 * p.zeta * p.wn]],
                           [[0.0], [p.k * p.wn * p.wn]], [[1.0, 0.0]], [[0.0]],
                           [p.y0, p.y_dot0])


class Derivative(_Channels):
    """y = s / (tau s + 1) u, a derivative filtered by a lag of time constant tau."""

    type_name = "derivative"
    doc = "Filtered derivative s / (tau s + 1). Input `u`, output `y` (unit of u per s)."
    equations = ("tau x' = u - x, y = (u - x) / tau, x(0) = u0: G(s) = s / (tau s + 1), "
                 "the derivative of u below 1/tau rad/s")
    example = {"tau": 0.01}
    params = (_positive("tau", 0.01, "s", "filter time constant"),
              Param("u0", "float", default=0.0,
                    doc="the input before t = 0 (y(0) = (u(0) - u0) / tau)"), _SIZE)

    def configure(self) -> None:
        r = 1.0 / self.p.tau
        self._set_channels([[-r]], [[r]], [[-r]], [[r]], [self.p.u0])


def _roots(block: _LinearBlock, name: str) -> list[complex]:
    """A list of real numbers or complex ones written as strings ("-1+2j"); complex ones
    must come in conjugate pairs (the transfer function has real coefficients)."""
    values = getattr(block.p, name)
    if values is None:
        return []
    if not isinstance(values, list):
        raise block.fail(name, f"must be a list of numbers (complex ones as \"-1+2j\"), "
                               f"got {values!r}")
    roots = []
    for value in values:
        try:
            if isinstance(value, bool):
                raise ValueError
            roots.append(complex(value.replace(" ", "")) if isinstance(value, str)
                         else complex(float(value)))
        except (TypeError, ValueError):
            raise block.fail(name, f"{value!r} is not a number (complex ones as \"-1+2j\")") \
                from None
    if any(not cmath.isfinite(r) for r in roots):
        raise block.fail(name, "must be finite")
    polynomial = np.poly(roots) if roots else np.array([1.0])
    if np.max(np.abs(polynomial.imag)) > 1e-9 * max(1.0, np.max(np.abs(polynomial.real))):
        raise block.fail(name, "complex values must come in conjugate pairs")
    return roots


class ZeroPoleGain(_Channels):
    """G(s) = gain prod(s - z_i) / prod(s - p_j)."""

    type_name = "zero_pole_gain"
    doc = "Transfer function gain prod(s - z) / prod(s - p). Input `u`, output `y`."
    equations = ("G(s) = gain (s - z1)(s - z2)... / ((s - p1)(s - p2)...), realised in "
                 "controllable canonical form (as transfer_function); complex zeros and "
                 "poles as strings \"-1+2j\", in conjugate pairs")
    example = {"zeros": [-1.0], "poles": ["-2+3j", "-2-3j"], "gain": 13.0}
    params = (Param("zeros", "any", default=None, structural=True,
                    doc="zeros z_i (none: no zero)"),
              Param("poles", "any", structural=True, doc="poles p_j"),
              Param("gain", "float", default=1.0, structural=True,
                    doc="the factor in front (not the static gain)"), _SIZE)

    def configure(self) -> None:
        zeros, poles = _roots(self, "zeros"), _roots(self, "poles")
        if len(zeros) > len(poles):
            raise self.fail("zeros", "must not be more than the poles (the transfer "
                                     "function must be proper)")
        numerator = self.p.gain * np.real(np.poly(zeros)) if zeros else [self.p.gain]
        denominator = np.real(np.poly(poles)) if poles else [1.0]
        self.numerator = [float(v) for v in numerator]
        self.denominator = [float(v) for v in denominator]
        A, B, C, D = controllable_canonical_form(numerator, denominator)
        self._set_channels(A, B, C, D, [0.0] * len(poles))


class Pid(_Channels):
    """Parallel PID with a filtered derivative: kp + ki / s + kd n s / (s + n)."""

    def __new__(cls, name: str = "", **values):
        """With output_limits the PID is nonlinear (``LimitedPid``)."""
        if cls is Pid and values.get("output_limits") is not None:
            cls = LimitedPid
        return super().__new__(cls)

    type_name = "pid"
    doc = ("PID controller kp + ki/s + kd n s/(s + n) on the error `u`. Output `y`. "
           "States: the integral term and the derivative filter.")
    equations = ("v = kp u + I + kd n (u - f), I' = ki u (I(0) = x0), f' = n (u - f) "
                 "(f(0) = 0): C(s) = kp + ki / s + kd n s / (s + n), y = v; with "
                 "output_limits y = clip(v, low, high) and I' = ki u (anti_windup none), 0 "
                 "while saturated with ki u pushing further (clamping), ki u + kb (y - v) "
                 "(back_calculation, Simulink's)")
    events = ("With output_limits: zero crossings v - high, v - low (and u, clamping); the "
              "block is then nonlinear (no linear_model).")
    example = {"kp": 2.0, "ki": 1.0, "kd": 0.1, "n": 100.0}
    params = (Param("kp", "float", default=1.0, structural=True, doc="proportional gain"),
              Param("ki", "float", default=0.0, structural=True, unit="1/s",
                    doc="integral gain"),
              Param("kd", "float", default=0.0, structural=True, unit="s",
                    doc="derivative gain"),
              _positive("n", 100.0, "rad/s", "derivative filter bandwidth"),
              Param("x0", "float", default=0.0,
                    doc="initial value of the integral term I (unit of y)"),
              Param("output_limits", "vector", default=None, structural=True,
                    doc="[low, high] of y (none: no limit; then the block is linear)"),
              Param("anti_windup", "str", default="none",
                    choices=("none", "clamping", "back_calculation"), structural=True,
                    doc="with limits: clamping stops I at a limit, back_calculation feeds "
                        "kb (y - v) back"),
              Param("kb", "float", default=1.0, unit="1/s", structural=True,
                    doc="back-calculation gain"),
              Param("setpoint_weighting", "bool", default=False, structural=True,
                    doc="inputs r (set point) and ym (measurement; not y, the output's "
                        "name) instead of the error u: P on b r - ym, D on c r - ym, I on "
                        "r - ym"),
              Param("b", "float", default=1.0, structural=True,
                    doc="set-point weight of the proportional term"),
              Param("c", "float", default=1.0, structural=True,
                    doc="set-point weight of the derivative term"), _SIZE)

    def configure(self) -> None:
        p = self.p
        if p.anti_windup != "none":
            raise self.fail("anti_windup", "needs output_limits")
        if p.setpoint_weighting:
            if p.size != 1:
                raise self.fail("setpoint_weighting", "is for size 1")
            # inputs (r, y): I' = ki (r - y), f' = n (c r - y - f),
            # out = kp (b r - y) + I + kd n (c r - y - f)
            A, B = [[0.0, 0.0], [0.0, -p.n]], [[p.ki, -p.ki], [p.n * p.c, -p.n]]
            C = [[1.0, -p.kd * p.n]]
            D = [[p.kp * p.b + p.kd * p.n * p.c, -(p.kp + p.kd * p.n)]]
            self._set_channels(A, B, C, D, [p.x0, 0.0])
            self.input_ports = []
            self.add_input("r", 1)
            self.add_input("ym", 1)
            self.feedthrough["y"] = tuple(n for n, d in zip(("r", "ym"), D[0]) if d != 0.0)
            return
        self._set_channels([[0.0, 0.0], [0.0, -p.n]], [[p.ki], [p.n]],
                           [[1.0, -p.kd * p.n]], [[p.kp + p.kd * p.n]], [p.x0, 0.0])

    def outputs(self, m, t, x, u):
        return super().outputs(m, t, x, [[v for port in u for v in port]])

    def derivatives(self, m, t, x, u):
        return super().derivatives(m, t, x, [[v for port in u for v in port]])


class LimitedPid(Pid):
    """The PID with output limits and anti-windup (built by ``Pid`` for them):

    v = kp e + I + kd n (e - f), y = clip(v, low, high), f' = n (e - f),
    I' = ki e (none), 0 while y != v and ki e (v - y) > 0 (clamping),
    ki e + kb (y - v) (back_calculation, Simulink's).

    The limits are zero crossings of v - high and v - low, and with clamping the error's
    sign too (where the clamp lets go)."""

    def configure(self) -> None:
        p = self.p
        if len(p.output_limits) != 2 or p.output_limits[0] > p.output_limits[1]:
            raise self.fail("output_limits", "must be [low, high] with low <= high")
        self.add_input("u", p.size)
        self.add_output("y", p.size, depends_on=["u"])
        self.initial_state = [p.x0, 0.0] * p.size
        for i in range(p.size):
            self.add_zero_crossing(f"high_{i}")
            self.add_zero_crossing(f"low_{i}")
            if p.anti_windup == "clamping":
                self.add_zero_crossing(f"error_{i}")

    def linear_model(self):
        return None

    def _v(self, x, e, i):
        p = self.p
        return p.kp * e + x[2 * i] + p.kd * p.n * (e - x[2 * i + 1])

    def outputs(self, m, t, x, u):
        low, high = self.p.output_limits
        return [[m.clip(self._v(x, e, i), low, high) for i, e in enumerate(u[0])]]

    def derivatives(self, m, t, x, u):
        p = self.p
        low, high = p.output_limits
        rates = []
        for i, e in enumerate(u[0]):
            v = self._v(x, e, i)
            y = m.clip(v, low, high)
            rate = p.ki * e
            if p.anti_windup == "clamping":
                rate = m.where((v - y) * rate, 0.0, rate)
            elif p.anti_windup == "back_calculation":
                rate = rate + p.kb * (y - v)
            rates += [rate, p.n * (e - x[2 * i + 1])]
        return rates

    def zero_crossings(self, m, t, x, u):
        low, high = self.p.output_limits
        values = []
        for i, e in enumerate(u[0]):
            v = self._v(x, e, i)
            values += [v - high, v - low] + ([e] if self.p.anti_windup == "clamping" else [])
        return values
