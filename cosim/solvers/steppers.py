"""How the master advances one block over a communication step, in Python.

Native blocks with continuous state are integrated by an explicit method of
``cosim.core.methods`` (RK4 by default) with ``substeps`` equal steps and the inputs held;
linear blocks exactly, by their zero-order-hold discretisation; blocks that step themselves
(FMUs) by their own ``advance``. The generated and compiled engines write the same steps
as code from the same definitions.
"""
from __future__ import annotations

from typing import Callable

from cosim.core.block import Block
from cosim.core.mathops import FLOAT_MATH
from cosim.core.methods import RK4, ExplicitMethod, zero_order_hold

#: (t, x, u) -> x after one communication step
Stepper = Callable[[float, list, list], list]


def method_stepper(derivatives, h: float, substeps: int,
                   method: ExplicitMethod = RK4) -> Stepper:
    """Advance x over [t, t + h] by ``substeps`` steps of ``method`` with inputs u held."""
    m = FLOAT_MATH
    dt = h / substeps

    def step(t: float, x: list, u: list) -> list:
        def f(time: float, state: list) -> list:
            return derivatives(m, time, state, u)
        for j in range(substeps):
            x = method.step(f, t + j * dt, x, dt)
        return x

    return step


def zoh_stepper(A, B, h: float) -> Stepper:
    """Advance a linear block exactly: x+ = Ad x + Bd u."""
    Ad, Bd = zero_order_hold(A, B, h)
    rows = [([(j, float(v)) for j, v in enumerate(ra) if v != 0.0],
             [(j, float(v)) for j, v in enumerate(rb) if v != 0.0]) for ra, rb in zip(Ad, Bd)]

    def step(t: float, x: list, u: list) -> list:
        v = u[0] if len(u) == 1 else [e for port in u for e in port]
        return [sum([a * x[j] for j, a in ra], 0.0) + sum([b * v[j] for j, b in rb], 0.0)
                for ra, rb in rows]

    return step


def make_stepper(block: Block, h: float, substeps: int) -> Stepper:
    """How the master advances ``block`` over one communication step of h (s)."""
    if block.self_stepping:
        def step(t: float, x: list, u: list) -> list:
            block.advance(t, h, u)
            return x
        return step
    model = block.linear_model()
    if model is not None:
        A, B, _, _ = model
        return zoh_stepper(A, B, h)
    return method_stepper(block.derivatives, h, substeps)
