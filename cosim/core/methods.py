"""Integration methods, each defined once; every engine's stepper is made from the definition.

An explicit Runge-Kutta method is written here as data: the coefficients it computes
once per step from the step size, its stages (the time at which each stage evaluates the
derivatives, and the stage state element by element) and the final update. The stage and
update formulas are plain Python over numbers, so the same definition

- runs on floats (``ExplicitMethod.step``: the interpreted master, Model Exchange FMUs),
- is traced into expressions (``cosim.codegen.method_tracing``) and written out as Python (the
  generated loop) and as C (the compiled loop and exported FMUs),

with the same operations in the same order everywhere, so every engine gets the same
numbers to the last bit. The exact zero-order-hold discretisation of a linear block is
defined here too (``zero_order_hold``); its C counterpart recomputes it for another step.

To add a method: define it below and add it to ``METHODS``; nothing else changes.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

#: an element-wise stage or update formula: (x_i, (k1_i, k2_i, ...), coefficients) -> value
ElementFormula = Callable[[Any, Sequence[Any], Mapping[str, Any]], Any]
#: a right-hand side f(t, x) -> dx/dt, lists of floats
RightHandSide = Callable[[float, list], list]


@dataclass(frozen=True)
class Stage:
    """One stage: where it evaluates the derivatives.

    ``time`` names the coefficient added to the step's start time (None: the start time
    itself); ``state`` gives the stage's state element from x_i and the derivatives of the
    stages before it (k[0] is the first stage's).
    """

    time: str | None
    state: ElementFormula


@dataclass(frozen=True)
class ExplicitMethod:
    """An explicit Runge-Kutta method; ``coefficients(dt)`` are computed once per step."""

    name: str
    order: int
    coefficients: Callable[[Any], dict[str, Any]]
    stages: tuple[Stage, ...]
    update: ElementFormula
    doc: str = ""

    def step(self, f: RightHandSide, t: float, x: list, dt: float) -> list:
        """One step of size ``dt`` (s) from (t, x) on floats."""
        c = self.coefficients(dt)
        ks: list[list] = []
        for stage in self.stages:
            time = t if stage.time is None else t + c[stage.time]
            ks.append(f(time, [stage.state(xi, ki, c) for xi, ki in _columns(x, ks)]))
        return [self.update(xi, ki, c) for xi, ki in _columns(x, ks)]


def _columns(x: list, ks: list[list]) -> list[tuple[Any, tuple]]:
    """(x_i, (k1_i, k2_i, ...)) for each element i."""
    if not ks:
        return [(xi, ()) for xi in x]
    return list(zip(x, zip(*ks)))


RK4 = ExplicitMethod(
    name="rk4",
    order=4,
    doc="classic fourth-order Runge-Kutta",
    coefficients=lambda dt: {"dt": dt, "half": 0.5 * dt, "sixth": dt / 6.0},
    stages=(
        Stage(None, lambda x, k, c: x),
        Stage("half", lambda x, k, c: x + c["half"] * k[0]),
        Stage("half", lambda x, k, c: x + c["half"] * k[1]),
        Stage("dt", lambda x, k, c: x + c["dt"] * k[2]),
    ),
    update=lambda x, k, c: x + c["sixth"] * (k[0] + 2.0 * (k[1] + k[2]) + k[3]),
)

#: the methods by name (``rk4`` integrates native blocks with continuous state)
METHODS: dict[str, ExplicitMethod] = {RK4.name: RK4}


def zero_order_hold(A, B, h: float):
    """Exact discretisation (Ad, Bd) of dx/dt = A x + B u with u held over h (s).

    The exponential of [[A, B], [0, 0]] h holds Ad = e^(A h) in its upper-left block and
    Bd = int_0^h e^(A s) ds B to its right.
    """
    import numpy as np
    from scipy.linalg import expm

    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = A.shape[0], B.shape[1]
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n] = A
    augmented[:n, n:] = B
    exponential = expm(h * augmented)
    return exponential[:n, :n], exponential[:n, n:]
