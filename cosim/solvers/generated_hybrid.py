"""Hybrid diagrams on the generated engine: the hybrid master with generated equations.

The master of ``cosim.solvers.hybrid`` (segments cut at grid points, sample instants and
time events; zero crossings located by the one Illinois search to ``event_tolerance``;
at a point the events, Resets and event iteration, the outputs, the updates; stop,
chattering and Zeno errors; two rows per event and the events list) runs here unchanged,
so its semantics are the interpreted engine's by construction. What changes is who
computes the equations: every block's ``outputs``, ``derivatives``, ``zero_crossings``,
``update`` and ``on_event`` are Python functions generated from its traced expressions
(``cosim.codegen.hybrid_python``), parameters folded in as numbers; ``next_time_event``
(times, not signals) is the block's own. Each block is wrapped in a ``GeneratedBlock``
that answers the block contract with those functions and everything else from the block.

``choose_engine`` picks this engine for a hybrid diagram when every block traces
(``cosim.codegen.hybrid_tracing``) and no algebraic loop is to be solved.
"""
from __future__ import annotations

from dataclasses import replace

from cosim.codegen.hybrid_python import BlockFunctions, block_functions
from cosim.codegen.hybrid_tracing import trace_equations
from cosim.core.block import Reset
from cosim.core.diagram import Diagram, Wiring
from cosim.solvers.raw import Progress, RawRun


class GeneratedBlock:
    """A block whose equations are generated functions; the rest is the block's own."""

    def __init__(self, block, functions: BlockFunctions):
        self.block = block
        self.functions = functions
        self.outputs = functions.outputs
        self.derivatives = functions.derivatives
        if functions.update is not None:
            self.update = functions.update
        self._crossings = functions.zero_crossings
        self._events = functions.events
        self._reasons = functions.reasons

    def __getattr__(self, name: str):
        return getattr(self.block, name)     # ports, sizes, clocks, next_time_event, ...

    def call_outputs(self, m, t, x, u, d=()) -> list:
        return self.outputs(m, t, x, u, d)

    def call_derivatives(self, m, t, x, u, d=()) -> list:
        return self.derivatives(m, t, x, u, d)

    def call_zero_crossings(self, m, t, x, u, d=()) -> list:
        return self._crossings(m, t, x, u, d)

    def call_on_event(self, m, t, x, u, d, event: str) -> Reset | None:
        function = self._events.get(event)
        if function is None:
            return None
        new_x, new_d, stop = function(t, x, u, d)
        return Reset(x=new_x, d=new_d, stop=stop != 0.0, reason=self._reasons.get(event, ""))

    def __repr__(self) -> str:
        return f"<generated {self.block!r}>"


def generated_wiring(wiring: Wiring) -> Wiring:
    """The wiring with every block a ``GeneratedBlock``; TracingError if one cannot be."""
    blocks = [GeneratedBlock(b, block_functions(trace_equations(b, parameters_as_symbols=False)))
              for b in wiring.blocks]
    return replace(wiring, blocks=blocks)


def simulate_generated_hybrid(diagram: Diagram, wiring: Wiring,
                              recorded: list[tuple[int, int, slice]] | None = None,
                              progress: Progress | None = None) -> RawRun:
    """Run a hybrid diagram on the generated engine (module docstring); like the
    interpreted hybrid master, never raises for a failure midway."""
    from cosim.solvers.hybrid import simulate_hybrid
    return simulate_hybrid(diagram, generated_wiring(wiring), recorded, progress)
