"""The Jacobi coupling on the hybrid master: hybrid blocks with their inputs held.

On ``coupling: jacobi`` each block is integrated over a segment of the hybrid master
(``cosim.solvers.hybrid``: it ends at the next grid point, sample instant, time event or
located crossing) with its inputs held at their values at the segment's start, as the
held-input master (``cosim.solvers.interpreted``) holds them over a communication step:
between two points no output is evaluated, every block's derivatives read the others'
outputs of the segment's start. At the segment's end all outputs are evaluated (the
exchange) and the points' rules are the hybrid master's.

Where events are located (docs/master.md): a zero crossing is searched inside the
segment on its block's own state with its inputs held, so a crossing of the block's own
state (a ball's height) is located to ``event_tolerance`` inside the step; a crossing
that reads another block's output sees that output change only at the exchange, so it
fires at the end of the segment (the step end), as any held-input coupling sees it. The
exchange also happens at every instant and event, so a segment is never longer than a
communication step. Without events the numbers are those of the held-input master.
"""
from __future__ import annotations

from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.hybrid import HybridMaster


class JacobiHybridMaster(HybridMaster):
    """The hybrid master with every block's inputs held over each segment."""

    def __init__(self, diagram, wiring):
        super().__init__(diagram, wiring)
        self.held_values: list = self.values[:]
        self.held_inputs: list = self.inputs[:]
        self.system.derivatives = self._held_derivatives
        self.holds_inputs = True

    def hold_inputs(self) -> None:
        self.held_values, self.held_inputs = self.values[:], self.inputs[:]

    def _held_derivatives(self, t: float, state: list[float]) -> list[float]:
        """dX/dt with every block's inputs as the buffers hold them (the segment's start)."""
        values, m = self.values, FLOAT_MATH
        self.time = t
        derivatives: list[float] = []
        for i, a, b, derivative, src in self.system.integrated:
            self.current = i
            derivatives += derivative(m, t, state[a:b], [values[s][p][e] for s, p, e in src])
        return derivatives

    def evaluate_state(self, t: float, state: list[float]) -> None:
        """The states at t; while the search probes, the inputs stay those of the segment's
        start (a crossing on the block's own state), else every output is evaluated at t
        (the exchange at the segment's end)."""
        for i, a, b, _, _ in self.system.integrated:
            self.x[i] = state[a:b]
        self.time = t
        if self.probing:
            self.values[:], self.inputs[:] = self.held_values, self.held_inputs
            return
        self.now = set()
        self.evaluate_at(t)
