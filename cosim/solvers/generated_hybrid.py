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
that answers the block contract with those functions and everything else from the block;
the continuous system's right-hand side, the hot part (four evaluations per RK4 step,
more while an event is located), is one generated function of the whole system
(``cosim.solvers.generated_system``).

``choose_engine`` picks this engine for a hybrid diagram when every block traces
(``cosim.codegen.hybrid_tracing``) and no algebraic loop is to be solved.
"""
from __future__ import annotations

from dataclasses import replace

from cosim.codegen.hybrid_python import BlockFunctions, block_functions
from cosim.codegen.hybrid_tracing import trace_equations
from cosim.core.block import Reset
from cosim.core.diagram import Diagram, Wiring
from cosim.solvers.generated_system import rk4_integrator, system_function
from cosim.solvers.raw import Progress, RawRun


class GeneratedBlock:
    """A block whose equations are generated functions; the rest is the block's own."""

    def __init__(self, block, traced, functions: BlockFunctions):
        self.block = block
        self.traced = traced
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
    blocks = []
    for block in wiring.blocks:
        traced = trace_equations(block, parameters_as_symbols=False)
        blocks.append(GeneratedBlock(block, traced, block_functions(traced)))
    return replace(wiring, blocks=blocks)


def generate_system(master) -> None:
    """The master's continuous right-hand side replaced by one generated function of the
    whole continuous system (``cosim.solvers.generated_system``); if it raises, the
    blocks' functions are called one by one instead, so the failure names its block."""
    system, wiring = master.system, master.generated_wiring
    if not system.integrated:
        return
    function = system_function(wiring, master.roles, [b.traced for b in wiring.blocks],
                               system.integrated, master.values, master.d)
    one_by_one = system.derivatives

    def derivatives(t: float, state: list[float]) -> list[float]:
        try:
            return function(t, state)
        except Exception:               # ZeroDivisionError, a domain error, ...: say where
            system.t_now = None
            return one_by_one(t, state)
    system.derivatives = derivatives
    if getattr(master, "adaptive", None) is not None:
        return                          # step control: its own steps, on this function
    integrate = rk4_integrator(derivatives, system.integrated[-1][2])
    substeps = master.substeps
    master.integrate_from = lambda t, state, h: integrate(t, state, h, substeps)


def simulate_generated_hybrid(diagram: Diagram, wiring: Wiring,
                              recorded: list[tuple[int, int, slice]] | None = None,
                              progress: Progress | None = None) -> RawRun:
    """Run a hybrid diagram on the generated engine (module docstring); like the
    interpreted hybrid master, never raises for a failure midway."""
    from cosim.solvers.hybrid import simulate_hybrid
    generated = generated_wiring(wiring)

    def prepare(master) -> None:
        master.generated_wiring = generated
        generate_system(master)
    return simulate_hybrid(diagram, generated, recorded, progress, prepare=prepare)
