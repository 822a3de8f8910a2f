"""Linear time-invariant blocks: transfer functions and state space.

Both hold their state space matrices (``linear_model()``); a transfer function is realised
in controllable canonical form, as python-control and scipy realise it. The master
advances them exactly by their zero-order-hold discretisation; the analysis turns
``linear_model()`` into a python-control system.
"""
from __future__ import annotations

import numpy as np

from cosim.core.block import Block, Param


def _sparse_rows(matrix: np.ndarray) -> list[list[tuple[int, float]]]:
    """Rows of a matrix as (column, value) pairs of the nonzero entries."""
    return [[(j, float(v)) for j, v in enumerate(row) if v != 0.0] for row in np.atleast_2d(matrix)]


def controllable_canonical_form(numerator, denominator) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of a proper SISO transfer function (coefficients highest power first).

    The companion form: A's first row is -a1..an of the monic denominator, ones below the
    diagonal, B = e1, C = b - b0 a, D = b0 (b the numerator padded to the denominator's
    length and divided by its leading coefficient).
    """
    num = np.atleast_1d(np.asarray(numerator, dtype=float))
    den = np.atleast_1d(np.asarray(denominator, dtype=float))
    num = np.concatenate([np.zeros(len(den) - len(num)), num]) / den[0]
    den = den / den[0]
    n = len(den) - 1
    A = np.zeros((n, n))
    if n:
        A[0, :] = -den[1:]
        A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    if n:
        B[0, 0] = 1.0
    C = (num[1:] - num[0] * den[1:]).reshape(1, n)
    D = np.array([[num[0]]])
    return A, B, C, D


def _block_diagonal(matrices: list[np.ndarray]) -> np.ndarray:
    """The matrices along the diagonal of one matrix (zeros elsewhere)."""
    rows = sum(M.shape[0] for M in matrices)
    columns = sum(M.shape[1] for M in matrices)
    result = np.zeros((rows, columns))
    r = c = 0
    for M in matrices:
        result[r:r + M.shape[0], c:c + M.shape[1]] = M
        r, c = r + M.shape[0], c + M.shape[1]
    return result


class _LinearBlock(Block):
    """Shared equations of the LTI blocks: dx = A x + B u, y = C x + D u."""

    def _set_matrices(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> None:
        A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
        self.matrices = (A, B, C, D)
        n_in, n_out = B.shape[1], C.shape[0]
        self._rows_a, self._rows_b = _sparse_rows(A), _sparse_rows(B)
        self._rows_c, self._rows_d = _sparse_rows(C), _sparse_rows(D)
        self.add_input("u", n_in)
        self.add_output("y", n_out, depends_on=["u"] if np.any(D != 0) else [])
        self.initial_state = [0.0] * A.shape[0]

    def outputs(self, m, t, x, u):
        v = u[0]
        return [[sum((c * x[j] for j, c in row_c), 0.0) + sum((d * v[j] for j, d in row_d), 0.0)
                 for row_c, row_d in zip(self._rows_c, self._rows_d)]]

    def derivatives(self, m, t, x, u):
        v = u[0]
        return [sum((a * x[j] for j, a in row_a), 0.0) + sum((b * v[j] for j, b in row_b), 0.0)
                for row_a, row_b in zip(self._rows_a, self._rows_b)]

    def linear_model(self):
        return tuple(M.tolist() for M in self.matrices)


class TransferFunction(_LinearBlock):
    """The same SISO transfer function on each of ``size`` channels.

    Given as ``numerator``/``denominator`` (coefficients, highest power first), or as a
    first-order low-pass ``gain * cutoff / (s + cutoff)`` with ``cutoff`` in rad/s.
    """

    type_name = "transfer_function"
    doc = ("SISO transfer function per channel: `numerator`/`denominator`, or first-order "
           "low-pass `gain`·`cutoff`/(s+`cutoff`). Input `u`, output `y` (size `size`).")
    equations = ("G(s) = numerator(s) / denominator(s) (coefficients highest power first), "
                 "realised in controllable canonical form as python-control does; or "
                 "gain cutoff / (s + cutoff)")
    example = {"numerator": [1.0, 3.0], "denominator": [1.0, 2.0, 5.0]}
    params = (
        Param("numerator", "vector", default=None, structural=True,
              doc="numerator coefficients, highest power of s first"),
        Param("denominator", "vector", default=None, structural=True,
              doc="denominator coefficients, highest power of s first"),
        Param("cutoff", "float", default=None, minimum=0.0, exclusive_minimum=True,
              unit="rad/s", structural=True, doc="low-pass cut-off frequency"),
        Param("gain", "float", default=1.0, structural=True, doc="DC gain of the low-pass"),
        Param("size", "int", default=1, minimum=1, structural=True, doc="number of channels"),
    )

    def configure(self) -> None:
        p = self.p
        if p.cutoff is not None:
            if p.numerator is not None or p.denominator is not None:
                raise self.fail("cutoff", "cannot be given together with numerator/denominator")
            numerator, denominator = [p.gain * p.cutoff], [1.0, p.cutoff]
        elif p.numerator is None or p.denominator is None:
            raise self.fail("numerator", "and denominator are needed (or cutoff)")
        else:
            numerator, denominator = p.numerator, p.denominator
        if denominator[0] == 0.0:
            raise self.fail("denominator", "must have a nonzero leading coefficient")
        if len(numerator) > len(denominator):
            raise self.fail("numerator", "must not have a higher degree than the denominator "
                                         "(the transfer function must be proper)")
        #: the one SISO channel (numerator, denominator), repeated ``size`` times
        self.channel = (list(numerator), list(denominator))
        self._set_matrices(*(_block_diagonal([M] * p.size)
                             for M in controllable_canonical_form(numerator, denominator)))


class StateSpace(_LinearBlock):
    """dx/dt = A x + B u, y = C x + D u."""

    type_name = "state_space"
    doc = "Linear state space (A, B, C, D, x0). Input `u`, output `y`."
    equations = "x' = A x + B u, y = C x + D u, x(0) = x0"
    example = {"A": [[0.0, 1.0], [-4.0, -0.4]], "B": [[0.0], [1.0]], "C": [[1.0, 0.0]]}
    params = (
        Param("A", "matrix", structural=True, doc="state matrix (n x n)"),
        Param("B", "matrix", structural=True, doc="input matrix (n x inputs)"),
        Param("C", "matrix", structural=True, doc="output matrix (outputs x n)"),
        Param("D", "matrix", default=None, structural=True,
              doc="feedthrough matrix (default 0)"),
        Param("x0", "vector", default=None, doc="initial state (default 0)"),
    )

    def configure(self) -> None:
        p = self.p
        A, B, C = (np.array(M, dtype=float) for M in (p.A, p.B, p.C))
        n = A.shape[0]
        if A.shape != (n, n):
            raise self.fail("A", f"must be square, got {A.shape[0]}x{A.shape[1]}")
        if B.shape[0] != n:
            raise self.fail("B", f"must have {n} rows, got {B.shape[0]}")
        if C.shape[1] != n:
            raise self.fail("C", f"must have {n} columns, got {C.shape[1]}")
        D = np.zeros((C.shape[0], B.shape[1])) if p.D is None else np.array(p.D, dtype=float)
        if D.shape != (C.shape[0], B.shape[1]):
            raise self.fail("D", f"must be {C.shape[0]}x{B.shape[1]}, got {D.shape[0]}x{D.shape[1]}")
        self._set_matrices(A, B, C, D)
        if p.x0 is not None:
            self.initial_state = list(self.vector("x0", n))
