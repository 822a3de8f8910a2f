"""Algebraic loops solved by Newton iteration (``simulation.algebraic_loops: solve``).

A loop group (``cosim.core.diagram.WiredLoop``) is a set of output ports that depend on
each other through fed-through inputs. Its unknowns y are those ports' elements (every
signal on the loop is torn, so no order among the blocks is needed); g(y) evaluates each
block of the loop once with the inputs that come from the loop taken from y and the others
from the outputs already evaluated; the loop is solved when r(y) = y - g(y) = 0.

Newton iteration on r with a Jacobian I - dg/dy, dg/dy from the traced equations where
every block of the loop traces (``cosim.codegen.derivative``), else by forward
differences (FMUs, blocks written with Python branches); a halving line search keeps each
step from increasing |r|. The iteration starts from the previous solution (warm start) and
stops when the full Newton step, or the error left after it as estimated from the rate of
convergence (theta / (1 - theta) times the step, theta the ratio of the last two steps), is
within ``RTOL`` |y| + ``ATOL`` in every element. A loop that does not
converge in ``MAX_ITERATIONS`` iterations, or whose Jacobian is singular, is a
``LoopNotSolvedError`` naming the loop's blocks and the time.

``LoopSolver`` is one evaluation step: ``evaluation_steps`` puts ``(i, solver, LOOP)`` where
the loop's blocks are in the schedule, and every loop over evaluation steps calls
``solver(m, t, x, values, inputs)`` for it: the loop's blocks' outputs and inputs are then
those of the solution.
"""
from __future__ import annotations

import math
from typing import Callable

from cosim.codegen.derivative import compile_expressions, derivative
from cosim.codegen.symbolic import Symbol, trace_block
from cosim.core.diagram import WiredLoop, Wiring
from cosim.core.errors import LoopNotSolvedError, SimulationError, TracingError

#: the marker in the third place of an evaluation step that is a loop group
LOOP = "loop group"
#: Newton's stopping test: the full step within RTOL |y| + ATOL of y, element by element
RTOL, ATOL = 1e-12, 1e-14
MAX_ITERATIONS = 50
#: halvings of a Newton step tried before the step is taken as it is
LINE_SEARCH_HALVINGS = 10

SQRT_EPS = math.sqrt(2.0 ** -52)        # forward-difference step, relative

Jacobian = Callable[..., list]


class LoopSolver:
    """One algebraic loop, solved at each evaluation: an evaluation step of its own."""

    def __init__(self, wiring: Wiring, loop: WiredLoop, outputs: list, sources: list,
                 keep: set[int] | None = None):
        """``outputs`` and ``sources`` as in ``Plan``; ``keep``, if given, the blocks to
        solve for (the others' outputs taken as they are, e.g. extrapolated FMU outputs
        within a step of the continuous master)."""
        self.wiring, self.loop = wiring, loop
        self.all_outputs, self.all_sources = outputs, sources
        self.names = tuple(wiring.names[i] for i in loop.blocks)
        self.description = loop.description
        members = [i for i in loop.blocks if keep is None or i in keep]
        self.ports = [(b, p) for b, p in loop.ports if b in set(members)]
        self.offset: dict[tuple[int, int], int] = {}
        size = 0
        for b, p in self.ports:
            self.offset[(b, p)] = size
            size += wiring.blocks[b].output_ports[p].size
        self.size = size
        self.members = [(i, outputs[i], self._gather(i, sources[i]),
                         [(p, self.offset[(i, p)]) for b, p in self.ports if b == i])
                        for i in members]
        self.y = [0.0] * size                  # the last solution: the next warm start
        traced = self._traced_jacobian()
        #: how dg/dy is computed: "traced" (every block of the loop traces) or "differences"
        self.jacobian_kind = "differences" if traced is None else "traced"
        self.jacobian: Jacobian = traced or self._differences
        self.iterations = 0                    # Newton iterations of the last solve

    def restricted(self, keep: set[int]) -> "LoopSolver | None":
        """The same loop solved for the blocks in ``keep`` only (None if none of them is)."""
        if not any(i in keep for i in self.loop.blocks):
            return None
        return LoopSolver(self.wiring, self.loop, self.all_outputs, self.all_sources, keep)

    def _gather(self, i: int, sources) -> list[tuple]:
        """Per input port of block i: ("y", indices into y) or ("out", block, port, elements)."""
        gather = []
        for b, p, elements in sources:
            if (b, p) in self.offset:
                start = self.offset[(b, p)]
                size = self.wiring.blocks[b].output_ports[p].size
                gather.append(("y", [start + e for e in range(*elements.indices(size))]))
            else:
                gather.append(("out", b, p, elements))
        return gather

    # -- one evaluation -----------------------------------------------------------------
    def __call__(self, m, t: float, x: list, values: list, inputs: list) -> None:
        """Solve the loop at t and leave its blocks' outputs and inputs in ``values`` and
        ``inputs``; LoopNotSolvedError if Newton iteration fails."""
        y = self.solve(m, t, x, values)
        for i, out, gather, _ in self.members:
            inputs[i] = self._inputs(gather, y, values)
            values[i] = self._call(out, m, t, x[i], inputs[i], i)
        self.y = y

    def solve(self, m, t: float, x: list, values: list) -> list[float]:
        """The loop's unknowns at t: Newton iteration from the last solution."""
        if not self.size:
            return []
        y = list(self.y)
        gy = self.g(m, t, x, values, y)
        r = [a - b for a, b in zip(y, gy)]
        previous = 0.0                         # the last step's size, in tolerances
        for iteration in range(1, MAX_ITERATIONS + 1):
            self.iterations = iteration
            slopes = self.jacobian(m, t, x, values, y, gy)
            matrix = [[(1.0 if j == k else 0.0) - v for k, v in enumerate(row)]
                      for j, row in enumerate(slopes)]
            step = solve_linear(matrix, [-v for v in r])
            if step is None:
                raise self._failure(t, f"its Jacobian is singular at {_vector(y)} (the loop "
                                       f"has no unique solution there)")
            size = max(abs(d) / (RTOL * abs(v) + ATOL) for d, v in zip(step, y))
            rate = size / previous if iteration > 1 else 1.0
            if size <= 1.0 or (rate < 1.0 and rate / (1.0 - rate) * size <= 1.0):
                return [v + d for v, d in zip(y, step)]
            previous = size
            y, gy, r = self._line_search(m, t, x, values, y, r, step)
        if _norm(r) <= 1e-8 * max(1.0, _norm(y)):
            raise self._failure(t, f"Newton iteration did not settle in {MAX_ITERATIONS} "
                                   f"iterations although |residual| is {_norm(r):.3g} at "
                                   f"{_vector(y)}: the loop's Jacobian is nearly singular "
                                   f"there (two solutions meet, or the solution ends)")
        raise self._failure(t, f"Newton iteration did not converge in {MAX_ITERATIONS} "
                               f"iterations (|residual| {_norm(r):.3g} at "
                               f"{_vector(y)}; the loop may have no solution there)")

    def _line_search(self, m, t, x, values, y, r, step):
        """y + lambda step with the first lambda = 1, 1/2, ... that decreases |r| (the
        last one tried if none does); returns y, g(y) and r(y) there."""
        norm = _norm(r)
        scale = 1.0
        for halving in range(LINE_SEARCH_HALVINGS + 1):
            trial = [v + scale * d for v, d in zip(y, step)]
            try:
                g_trial = self.g(m, t, x, values, trial)
            except (ArithmeticError, ValueError, SimulationError):
                if halving == LINE_SEARCH_HALVINGS:
                    raise
                scale /= 2
                continue
            r_trial = [a - b for a, b in zip(trial, g_trial)]
            if _norm(r_trial) < norm or halving == LINE_SEARCH_HALVINGS:
                return trial, g_trial, r_trial
            scale /= 2
        raise AssertionError("unreachable")

    def g(self, m, t: float, x: list, values: list, y: list[float]) -> list[float]:
        """The loop's outputs when the signals on the loop are y."""
        result = [0.0] * self.size
        for i, out, gather, ports in self.members:
            outputs = self._call(out, m, t, x[i], self._inputs(gather, y, values), i)
            for p, start in ports:
                port = outputs[p]
                result[start:start + len(port)] = port
                if any(v != v for v in port):
                    raise self._not_a_number(i, p, port, t)
        return result

    def _not_a_number(self, i: int, p: int, port: list, t: float) -> SimulationError:
        """Block i's output port p gave NaN at t (s): name the block, the output (an FMU:
        its variable) and the time, rather than let Newton iteration call the loop's
        Jacobian singular."""
        block = self.wiring.blocks[i]
        e = next(k for k, v in enumerate(port) if v != v)
        what = f"output {block.output_ports[p].name}" + (f"[{e}]" if len(port) > 1 else "")
        maps = getattr(block, "output_maps", None)       # an FMU block: its variables
        if maps is not None and p < len(maps):
            what += f" (FMU variable '{maps[p].elements()[e][1]}')"
        return SimulationError(f"{what} is NaN while solving the algebraic "
                               f"{self.description}", block=self.wiring.names[i], time=t)

    def _differences(self, m, t, x, values, y, gy) -> list[list[float]]:
        """dg/dy by forward differences, one column per unknown."""
        rows = [[0.0] * self.size for _ in range(self.size)]
        for k in range(self.size):
            delta = SQRT_EPS * max(1.0, abs(y[k]))
            shifted = list(y)
            shifted[k] += delta
            for j, (a, b) in enumerate(zip(self.g(m, t, x, values, shifted), gy)):
                rows[j][k] = (a - b) / delta
        return rows

    def _traced_jacobian(self) -> Jacobian | None:
        """dg/dy from the derivatives of the traced equations, or None where a block of
        the loop does not trace (an FMU, Python branches on a signal)."""
        try:
            parts = [self._traced_part(i, gather, ports)
                     for i, _, gather, ports in self.members]
        except (TracingError, NotImplementedError):
            return None
        size = self.size

        def jacobian(m, t, x, values, y, gy) -> list[list[float]]:
            rows = [[0.0] * size for _ in range(size)]
            for i, gather, evaluate, entries in parts:
                u = self._inputs(gather, y, values)
                for (row, column), value in zip(entries, evaluate(t, *x[i], *(
                        v for port in u for v in port))):
                    rows[row][column] += value
            return rows
        return jacobian

    def _traced_part(self, i: int, gather, ports):
        """Block i's share of dg/dy: a function of (t, x, u) and the (row, column) of each
        value it returns."""
        block = self.wiring.blocks[i]
        traced = trace_block(block, parameters_as_symbols=False)
        arguments = [Symbol("time")] + [Symbol("state", (j,)) for j in range(block.state_size)]
        arguments += [Symbol("input", (q, a)) for q, port in enumerate(block.input_ports)
                      for a in range(port.size)]
        entries, roots = [], []
        for q, item in enumerate(gather):
            if item[0] != "y":
                continue
            for a, column in enumerate(item[1]):
                wrt, memo = Symbol("input", (q, a)), {}
                for p, start in ports:
                    for e, expr in enumerate(traced.outputs[p]):
                        slope = derivative(expr, wrt, memo)
                        if not (slope.op == "const" and slope.value == 0.0):
                            entries.append((start + e, column))
                            roots.append(slope)
        return i, gather, compile_expressions(roots, arguments), entries

    @staticmethod
    def _inputs(gather, y, values) -> list[list[float]]:
        return [[y[k] for k in item[1]] if item[0] == "y"
                else values[item[1]][item[2]][item[3]] for item in gather]

    def _call(self, out, m, t, x, u, i):
        try:
            return out(m, t, x, u)
        except (ArithmeticError, ValueError) as error:
            raise SimulationError(f"{type(error).__name__}: {error} (solving the algebraic "
                                  f"{self.description})", block=self.wiring.names[i],
                                  time=t) from None

    def _failure(self, t: float, why: str) -> LoopNotSolvedError:
        return LoopNotSolvedError(f"algebraic {self.description} not solved: {why}",
                                  blocks=self.names, time=t)


def loop_solvers(wiring: Wiring, outputs: list, sources: list) -> dict[int, LoopSolver]:
    """One solver per loop group, by the group's position in the schedule."""
    return {loop.position: LoopSolver(wiring, loop, outputs, sources) for loop in wiring.loops}


def solve_linear(matrix: list[list[float]], rhs: list[float]) -> list[float] | None:
    """x with matrix x = rhs, by Gaussian elimination with partial pivoting (the loops are
    small: plain floats are faster than numpy's per-call overhead); None if singular."""
    n = len(rhs)
    if n == 1:
        x = rhs[0] / matrix[0][0] if matrix[0][0] else math.nan
        return [x] if math.isfinite(x) else None
    if n == 2:                                          # two signals on the loop: Cramer
        (a, b), (c, d) = matrix
        det = a * d - b * c
        if not abs(det) > 1e-14 * max(abs(a * d), abs(b * c)):
            return None
        x = [(rhs[0] * d - b * rhs[1]) / det, (a * rhs[1] - c * rhs[0]) / det]
        return x if all(math.isfinite(v) for v in x) else None
    a = [row[:] + [b] for row, b in zip(matrix, rhs)]
    scale = max((abs(v) for row in matrix for v in row), default=0.0)
    for col in range(n):
        pivot = max(range(col, n), key=lambda j: abs(a[j][col]))
        if not abs(a[pivot][col]) > 1e-14 * scale:      # also catches NaN
            return None
        a[col], a[pivot] = a[pivot], a[col]
        for j in range(col + 1, n):
            factor = a[j][col] / a[col][col]
            if factor:
                a[j] = [v - factor * w for v, w in zip(a[j], a[col])]
    x = [0.0] * n
    for j in reversed(range(n)):
        x[j] = (a[j][n] - sum(a[j][k] * x[k] for k in range(j + 1, n))) / a[j][j]
    return x if all(math.isfinite(v) for v in x) else None


def _norm(r: list[float]) -> float:
    """max |r_i|"""
    return max(abs(v) for v in r)


def _vector(y) -> str:
    """y for a message: y = 1.5 or y = [1.5, 2]."""
    values = [f"{v:.6g}" for v in y]
    return "y = " + (values[0] if len(values) == 1 else "[" + ", ".join(values) + "]")
