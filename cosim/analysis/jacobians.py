"""One block's Jacobians (A, B, C, D) at an operating point, and how they were had.

In order of preference:

* ``exact``: the block's ``linear_model()`` (a linear time-invariant block);
* ``Pade``: a transport delay (a block with ``transport_delay(u)``, the delay tau in s):
  e^(-tau s) per element as the Pade approximant of the block's ``pade_order``
  (``control.pade``), states of the model only (the block's history is no state of it);
  its exact frequency response is ``cosim.analysis.delays``';
* ``traced``: the derivatives of its traced equations (``cosim.codegen.symbolic``, by the
  chain rule of ``cosim.codegen.derivative``) evaluated at the point: exact to rounding,
  for every native block whose equations trace (a ``gain`` or ``sum`` gives its own
  coefficients);
* ``directional derivatives``: a model-exchange FMU that provides them
  (``providesDirectionalDerivative`` in FMI 2, ``providesDirectionalDerivatives`` in FMI 3);
* ``finite differences``: central differences on ``outputs`` / ``derivatives``
  (``cosim.analysis.linearize.central_jacobian``), for everything else.

A co-simulation FMU (a block that steps itself without joining the continuous system) has
no equations to differentiate: a ``LinearizationError``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from cosim.core.block import Block
from cosim.core.errors import CosimError, LinearizationError
from cosim.core.mathops import FLOAT_MATH

HOW = ("exact", "Pade", "traced", "directional derivatives", "finite differences")


@dataclass
class BlockJacobian:
    """dx = A dx + B du, dy = C dx + D du of one block; ``how`` one of ``HOW``."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    how: str


def _flat(u: Sequence[Sequence[float]]) -> list[float]:
    return [float(v) for port in u for v in port]


def _split(vector: Sequence[float], sizes: Sequence[int]) -> list[list[float]]:
    parts, start = [], 0
    for size in sizes:
        parts.append([float(v) for v in vector[start:start + size]])
        start += size
    return parts


def _shape(block: Block) -> tuple[int, int, int]:
    return (block.state_size, sum(p.size for p in block.input_ports),
            sum(p.size for p in block.output_ports))


def exact_jacobian(block: Block) -> BlockJacobian | None:
    """The block's ``linear_model()``, or None if it has none."""
    model = block.linear_model()
    if model is None:
        return None
    n_x, n_u, n_y = _shape(block)
    A, B, C, D = (np.asarray(M, dtype=float) for M in model)
    return BlockJacobian(A.reshape(n_x, n_x), B.reshape(n_x, n_u), C.reshape(n_y, n_x),
                         D.reshape(n_y, n_u), "exact")


def pade_jacobian(block: Block, u: Sequence[Sequence[float]]) -> BlockJacobian:
    """A transport delay's e^(-tau s) per element of ``u``, tau at the inputs ``u``, as the
    Pade approximant of order ``block.p.pade_order`` (other inputs: no effect)."""
    import control
    from scipy.linalg import block_diag

    tau, order = block.transport_delay(u), int(block.p.pade_order)
    num, den = control.pade(tau, order)
    one = control.tf2ss(control.tf(num, den))
    n = block.input_ports[0].size
    A = block_diag(*[one.A] * n)
    B = block_diag(*[one.B] * n)
    C = block_diag(*[one.C] * n)
    D = block_diag(*[one.D] * n)
    others = sum(p.size for p in block.input_ports[1:])
    B = np.hstack([B, np.zeros((B.shape[0], others))])
    D = np.hstack([D, np.zeros((D.shape[0], others))])
    return BlockJacobian(A, B, C, D, f"Pade ({order}, {order}) of exp(-{tau:.6g} s)")


def traced_jacobian(block: Block, t: float, x: Sequence[float],
                    u: Sequence[Sequence[float]]) -> BlockJacobian | None:
    """The derivatives of the block's traced equations at (t, x, u), or None if it does
    not trace (or an operation has no derivative rule)."""
    from cosim.codegen.derivative import compile_expressions, jacobian_entries
    from cosim.codegen.symbolic import Symbol, trace_block

    if block.self_stepping:
        return None
    try:
        traced = trace_block(block, parameters_as_symbols=False)
    except (CosimError, NotImplementedError, ArithmeticError, ValueError, TypeError):
        return None
    n_x, n_u, n_y = _shape(block)
    wrt = [Symbol("state", (j,)) for j in range(n_x)]
    wrt += [Symbol("input", (q, a)) for q, port in enumerate(block.input_ports)
            for a in range(port.size)]
    rows = list(traced.derivatives) + [e for port in traced.outputs for e in port]
    try:
        entries = jacobian_entries(rows, wrt)
    except NotImplementedError:
        return None
    arguments = [Symbol("time")] + wrt
    values = compile_expressions([e for _, _, e in entries], arguments)(
        float(t), *map(float, x), *_flat(u))
    J = np.zeros((n_x + n_y, n_x + n_u))
    for (i, j, _), value in zip(entries, values):
        J[i, j] = value
    return BlockJacobian(J[:n_x, :n_x], J[:n_x, n_x:], J[n_x:, :n_x], J[n_x:, n_x:], "traced")


def difference_jacobian(block: Block, t: float, x: Sequence[float],
                        u: Sequence[Sequence[float]]) -> BlockJacobian:
    """Central differences on the block's ``derivatives`` and ``outputs`` at (t, x, u)."""
    from cosim.analysis.linearize import central_jacobian

    n_x, n_u, n_y = _shape(block)
    sizes = [p.size for p in block.input_ports]

    def evaluate(z: np.ndarray) -> np.ndarray:
        xs, us = [float(v) for v in z[:n_x]], _split(z[n_x:], sizes)
        y = [v for port in block.outputs(FLOAT_MATH, t, xs, us) for v in port]
        dx = list(block.derivatives(FLOAT_MATH, t, xs, us)) if n_x else []
        return np.array(dx + y, dtype=float)

    J = central_jacobian(evaluate, np.array(list(map(float, x)) + _flat(u), dtype=float))
    J = J.reshape(n_x + n_y, n_x + n_u)
    return BlockJacobian(J[:n_x, :n_x], J[:n_x, n_x:], J[n_x:, :n_x], J[n_x:, n_x:],
                         "finite differences")


def block_jacobian(block: Block, t: float, x: Sequence[float],
                   u: Sequence[Sequence[float]]) -> BlockJacobian:
    """The block's Jacobians at (t, x, u), the best way it allows (see module doc)."""
    if block.self_stepping and not block.joins_continuous_system:
        raise LinearizationError(f"block '{block.name}' ({block.type_name}) steps itself (a "
                                 f"co-simulation FMU): it has no equations to linearise; use "
                                 f"its model-exchange version")
    if callable(getattr(block, "transport_delay", None)):
        return pade_jacobian(block, u)
    found = exact_jacobian(block)
    if found is None and block.self_stepping:
        from cosim.analysis.fmu_jacobian import directional_jacobian
        matrices = directional_jacobian(block, t, x, u)
        if matrices is None:
            return difference_jacobian(block, t, x, u)
        return BlockJacobian(*matrices, how="directional derivatives")
    if found is None:
        found = traced_jacobian(block, t, x, u)
    return found if found is not None else difference_jacobian(block, t, x, u)
