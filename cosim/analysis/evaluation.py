"""Every block's outputs at (t, states), algebraic loops solved: the operating point's
signals for ``linear_model`` and the residual dx/dt of ``trim``.

Without a loop the blocks are evaluated in the wiring's order. With algebraic loops
(``simulation.algebraic_loops: solve``) each loop is solved as the master solves it, by
``cosim.solvers.algebraic.LoopSolver`` (Newton iteration on the loop's signals, from the
last solution), so the operating point of a diagram with a loop is the point the master's
runs pass through. A loop that does not solve there is a ``LinearizationError`` naming it.
"""
from __future__ import annotations

from cosim.core.diagram import Wiring
from cosim.core.errors import LinearizationError, SimulationError
from cosim.core.mathops import FLOAT_MATH


class Evaluator:
    """The diagram's outputs and inputs at (t, states); ``evaluate`` is called many times
    (trim's residual), so the evaluation steps are built once."""

    def __init__(self, wiring: Wiring):
        from cosim.solvers.plan import build_plan, evaluation_steps
        self.wiring = wiring
        self.steps = evaluation_steps(wiring, build_plan(wiring, None))

    def evaluate(self, t: float, states: list[list[float]]) -> tuple[list, list]:
        """(outputs, inputs) of every block at t (s) and ``states``: lists per block, per
        port, of floats."""
        from cosim.solvers.plan import evaluate_step
        blocks = self.wiring.blocks
        values = [[[0.0] * p.size for p in b.output_ports] for b in blocks]
        inputs = [[[0.0] * p.size for p in b.input_ports] for b in blocks]
        try:
            for i, out, src in self.steps:
                evaluate_step(i, out, src, FLOAT_MATH, t, states, values, inputs)
        except SimulationError as error:            # LoopNotSolvedError and the like
            raise LinearizationError(f"at the operating point (t = {t:g} s): "
                                     f"{error.message}") from None
        # every input as wired (a block whose outputs read none was evaluated before them)
        inputs = [[values[s.block][s.port][s.elements] for s in self.wiring.sources[i]]
                  for i in range(len(blocks))]
        return ([[list(map(float, port)) for port in block] for block in values],
                [[list(map(float, port)) for port in block] for block in inputs])
