"""libcosim's initialization for blocks read before a point's inputs are set.

A co-simulation FMU with ``output_dependencies: none`` has its outputs read at a
communication point before that point's inputs are set (libcosim's fixed-step ordering).
At the start time that would read them with the FMU's own start inputs, where libcosim
first passes the initial values along the connections: one round per simulator, each
setting every simulator's inputs from the values wired to them and reading its outputs
(``fixed_step_algorithm::initialize``). ``propagate_initial_inputs`` does the same here,
after the blocks are started and before the engine's loop, on every engine: the FMU keeps
the inputs set, so its outputs at the first point and its first step see the propagated
values. Measured on figure2's SSP export (5 CS FMUs, Jacobi, 1 ms, 20 s) against
libcosim 0.0.6 (libcosimpy): 1.6e-12 over every signal, 8e-15 rad in q (3.4e-3 rad
without this pass; docs/ssp.md).
"""
from __future__ import annotations

from cosim.core.diagram import Wiring
from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.plan import build_plan, initial_buffers


def propagate_initial_inputs(wiring: Wiring, t0: float, h: float, substeps: int) -> bool:
    """One pass per block at the start time t0 (s), when a block asks for it
    (``Block.propagates_initial_inputs``): each block's inputs gathered from the outputs
    wired to them (set into the blocks that asked), its outputs evaluated. True if done."""
    blocks = wiring.blocks
    asking = [b.propagates_initial_inputs() for b in blocks]
    if not any(asking):
        return False
    plan = build_plan(wiring, h, substeps)
    x, values, _ = initial_buffers(blocks)
    for _ in range(len(blocks)):
        for i in range(len(blocks)):
            u = [values[b][p][e] for b, p, e in plan.sources[i]]
            if asking[i]:
                blocks[i].initial_inputs(t0, u)
            values[i] = plan.outputs[i](FLOAT_MATH, t0, x[i], u)
    return True
