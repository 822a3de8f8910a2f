"""Discrete-time blocks (category discrete): unit_delay, zero_order_hold,
discrete_transfer_function, discrete_state_space, discrete_integrator, discrete_pid.

Each is a difference equation on the discrete state ``d`` of the hybrid contract, updated
at its instants t_k = sample_offset + k sample_time (``sample_time`` required): at t_k the
outputs are y_k = g(d_k, u_k), then d_k+1 = f(d_k, u_k) (Simulink's order); the master
holds the outputs between instants. Exact: nothing integrates them. They run on the hybrid
master (docs/master.md), on the interpreted and generated engines (their equations
trace), and export to FMUs.
"""
from __future__ import annotations

import numpy as np

from cosim.core.block import Block, Param

from blocks.linear import _block_diagonal, controllable_canonical_form

METHODS = ("forward_euler", "backward_euler", "trapezoidal")


def _timing() -> tuple[Param, Param]:
    return (Param("sample_time", "float", minimum=0.0, exclusive_minimum=True, unit="s",
                  structural=True, doc="the period T of the instants"),
            Param("sample_offset", "float", default=0.0, minimum=0.0, unit="s",
                  structural=True, doc="the first instant"))


class _Discrete(Block):
    """Sets the instants from the parameters."""

    def _clock(self) -> None:
        if self.p.sample_offset >= self.p.sample_time:
            raise self.fail("sample_offset", "must be less than sample_time")
        self.sample_time, self.sample_offset = self.p.sample_time, self.p.sample_offset


class UnitDelay(_Discrete):
    """y_k = u_k-1 (y_0 = initial)."""

    type_name = "unit_delay"
    doc = "Unit delay z^-1: y_k = u_k-1, y_0 = initial. Input `u`, output `y`."
    equations = "y_k = d_k, d_k+1 = u_k, d_0 = initial"
    example = {"sample_time": 0.1, "initial": 0.0}
    params = (Param("initial", "vector", default=[0.0], doc="y before the first input"),
              *_timing(),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: the length of initial)"))

    def configure(self) -> None:
        n = self.p.size or len(self.p.initial)
        self.add_input("u", n)
        self.add_output("y", n, depends_on=[])
        self.initial_discrete_state = list(self.vector("initial", n))
        self._clock()

    def outputs(self, m, t, x, u, d):
        return [list(d)]

    def update(self, m, t, x, u, d):
        return list(u[0])


class ZeroOrderHold(_Discrete):
    """y = u(t_k) held until t_k+1."""

    type_name = "zero_order_hold"
    doc = "Zero-order hold: y = u at the last instant t_k. Input `u`, output `y`."
    equations = "y(t) = u(t_k) for t_k <= t < t_k+1"
    example = {"sample_time": 0.1}
    params = (*_timing(), Param("size", "int", default=1, minimum=1, structural=True,
                                doc="number of elements"))

    def configure(self) -> None:
        self.add_input("u", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u"])
        self.initial_discrete_state = [0.0] * self.p.size
        self._clock()

    def outputs(self, m, t, x, u, d):
        return [[v + 0.0 for v in u[0]]]

    def update(self, m, t, x, u, d):
        return list(u[0])


class _DiscreteLinear(_Discrete):
    """x_k+1 = A x_k + B u_k, y_k = C x_k + D u_k on the discrete state."""

    def _set(self, A, B, C, D, x0) -> None:
        self.matrices = tuple(np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
        A, B, C, D = self.matrices
        self.add_input("u", B.shape[1])
        self.add_output("y", C.shape[0], depends_on=["u"] if np.any(D != 0) else [])
        self.initial_discrete_state = [float(v) for v in x0] or [0.0]
        self.order = A.shape[0]
        self._clock()

    @staticmethod
    def _row(row, vector):
        total = 0.0
        for a, v in zip(row, vector):
            if a != 0.0:
                total = total + float(a) * v
        return total

    def outputs(self, m, t, x, u, d):
        A, B, C, D = self.matrices
        state = d[:self.order]
        return [[self._row(c, state) + self._row(dd, u[0]) for c, dd in zip(C, D)]]

    def update(self, m, t, x, u, d):
        A, B, C, D = self.matrices
        if not self.order:
            return list(d)
        state = d[:self.order]
        return [self._row(a, state) + self._row(b, u[0]) for a, b in zip(A, B)]


class DiscreteTransferFunction(_DiscreteLinear):
    """H(z) = numerator(z) / denominator(z), descending powers of z (python-control's
    TransferFunction(num, den, dt))."""

    type_name = "discrete_transfer_function"
    doc = ("Discrete transfer function num(z)/den(z), coefficients in descending powers of z "
           "(python-control's TransferFunction(num, den, dt)). Input `u`, output `y`.")
    equations = ("den(z) Y(z) = num(z) U(z); realised in controllable canonical form: "
                 "x_k+1 = A x_k + B u_k, y_k = C x_k + D u_k, x_0 = 0")
    example = {"numerator": [0.5], "denominator": [1.0, -0.5], "sample_time": 0.1}
    params = (Param("numerator", "vector", structural=True,
                    doc="numerator coefficients, highest power of z first"),
              Param("denominator", "vector", structural=True,
                    doc="denominator coefficients, highest power of z first"),
              *_timing(),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="number of independent channels"))

    def configure(self) -> None:
        p = self.p
        if p.denominator[0] == 0.0:
            raise self.fail("denominator", "must have a nonzero leading coefficient")
        if len(p.numerator) > len(p.denominator):
            raise self.fail("numerator", "must not have a higher degree than the denominator "
                                         "(the transfer function must be causal)")
        channel = controllable_canonical_form(p.numerator, p.denominator)
        self._set(*(_block_diagonal([M] * p.size) for M in channel),
                  [0.0] * (p.size * (len(p.denominator) - 1)))


class DiscreteStateSpace(_DiscreteLinear):
    """x_k+1 = A x_k + B u_k, y_k = C x_k + D u_k."""

    type_name = "discrete_state_space"
    doc = "Discrete state space x_k+1 = A x_k + B u_k, y_k = C x_k + D u_k. Input `u`."
    equations = "x_k+1 = A x_k + B u_k, y_k = C x_k + D u_k, x_0 = x0"
    example = {"A": [[1.0, 0.1], [0.0, 0.9]], "B": [[0.0], [0.1]], "C": [[1.0, 0.0]],
               "sample_time": 0.1}
    params = (Param("A", "matrix", structural=True, doc="state matrix (n x n)"),
              Param("B", "matrix", structural=True, doc="input matrix (n x inputs)"),
              Param("C", "matrix", structural=True, doc="output matrix (outputs x n)"),
              Param("D", "matrix", default=None, structural=True,
                    doc="feedthrough matrix (default 0)"),
              Param("x0", "vector", default=None, doc="initial state (default 0)"),
              *_timing())

    def configure(self) -> None:
        p = self.p
        A, B, C = (np.array(M, dtype=float) for M in (p.A, p.B, p.C))
        n = A.shape[0]
        if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n:
            raise self.fail("A", f"A must be n x n, B n rows, C n columns (n = {n})")
        D = np.zeros((C.shape[0], B.shape[1])) if p.D is None else np.array(p.D, dtype=float)
        if D.shape != (C.shape[0], B.shape[1]):
            raise self.fail("D", f"must be {C.shape[0]}x{B.shape[1]}")
        self._set(A, B, C, D, self.vector("x0", n) if p.x0 is not None else [0.0] * n)


def integrate(method: str, state, rate, T):
    """One discrete integrator: (output_k, next state) for its input rate_k:
    forward Euler y = s, backward Euler y = s + T w, trapezoidal y = s + T/2 w;
    s_k+1 = s_k + T w_k in every case."""
    if method == "forward_euler":
        return state, state + T * rate
    if method == "backward_euler":
        out = state + T * rate
        return out, out
    out = state + 0.5 * T * rate
    return out, out + 0.5 * T * rate


class DiscreteIntegrator(_Discrete):
    """y_k = K T sum u (forward Euler, backward Euler or trapezoidal), optionally limited."""

    type_name = "discrete_integrator"
    doc = ("Discrete integrator gain T/(z - 1) (forward_euler), T z/(z - 1) (backward_euler) "
           "or T/2 (z + 1)/(z - 1) (trapezoidal), with limits. Input `u`, output `y`.")
    equations = ("forward_euler: y_k = s_k; backward_euler: y_k = s_k + K T u_k; trapezoidal: "
                 "y_k = s_k + K T/2 u_k; s_k+1 = s_k + K T u_k, s_0 = x0; with limits y and s "
                 "are clipped to [lower, upper]")
    example = {"method": "trapezoidal", "gain": 1.0, "sample_time": 0.1}
    params = (Param("method", "str", default="forward_euler", choices=METHODS,
                    structural=True, doc="the integration rule"),
              Param("gain", "float", default=1.0, doc="K"),
              Param("x0", "vector", default=[0.0], doc="initial state s_0"),
              Param("lower", "float", default=None, doc="lower limit (none: no limit)"),
              Param("upper", "float", default=None, doc="upper limit (none: no limit)"),
              *_timing(),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: the length of x0)"))

    def configure(self) -> None:
        n = self.p.size or len(self.p.x0)
        self.add_input("u", n)
        self.add_output("y", n, depends_on=[] if self.p.method == "forward_euler" else ["u"])
        self.initial_discrete_state = list(self.vector("x0", n))
        self._clock()

    def _limit(self, m, v):
        p = self.p
        if p.lower is not None:
            v = m.max(v, p.lower)
        if p.upper is not None:
            v = m.min(v, p.upper)
        return v

    def outputs(self, m, t, x, u, d):
        T = self.p.sample_time
        return [[self._limit(m, integrate(self.p.method, s, self.p.gain * v, T)[0])
                 for s, v in zip(d, u[0])]]

    def update(self, m, t, x, u, d):
        T = self.p.sample_time
        return [self._limit(m, integrate(self.p.method, s, self.p.gain * v, T)[1])
                for s, v in zip(d, u[0])]
