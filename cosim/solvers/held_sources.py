"""Inputs of blocks that step themselves whose sources are piecewise constant: a sampled
block's outputs (held between its instants), a hybrid block's whose outputs read only its
discrete state (a discrete controller, a relay's mode: changed only at its instants and
events) and a co-simulation FMU's discrete outputs
(held between communication points). On the continuous coupling such an input is given
at its value at the communication point, not the mean of its extrapolation over the step,
which would smear the source's jump over the step (a 0.47 % bias on a step, issue 25).

``mark_held_inputs(diagram, wiring)`` tells each block that takes it
(``Block.hold_inputs``, the FMU blocks) which of its input elements those are; run once
before the blocks start.
"""
from __future__ import annotations

from cosim.core.diagram import Diagram, Wiring


def piecewise_constant_outputs(diagram: Diagram, wiring: Wiring, b: int) -> set[int] | None:
    """Block b's output elements (flat positions) that are piecewise constant in time;
    None: all of them (a sampled block)."""
    block = wiring.blocks[b]
    if diagram.options_of(wiring.names[b]).sampled or getattr(block, "sampling", None):
        return None
    if block.has_update and not block.state_size:
        return None                  # a discrete block: evaluated at its instants only
    if block.has_discrete_state and not block.state_size and not block.self_stepping \
            and _reads_only_d(block):
        return None                  # a mode (a relay's): changes at its events only
    if block.self_stepping and not block.joins_continuous_system:
        return set(block.held_outputs())
    return set()


def _reads_only_d(block) -> bool:
    """Whether a block's outputs, traced, read nothing but its discrete state and
    parameters (no time, state or input: a relay's mode); False if they do not trace."""
    from cosim.codegen.symbolic import SYMBOLIC_MATH, as_expr, symbol, symbols_in
    t = symbol("time")
    u = [[symbol("input", port, i) for i in range(p.size)]
         for port, p in enumerate(block.input_ports)]
    d = [symbol("discrete", k) for k in range(block.discrete_size)]
    attributes = dict(vars(block))
    try:
        outputs = [as_expr(v) for port in block.call_outputs(SYMBOLIC_MATH, t, [], u, d)
                   for v in port]
    except Exception:              # a Python branch on a signal, ...: not known, not held
        return False
    finally:
        vars(block).clear()
        vars(block).update(attributes)
    return all(s.kind in ("discrete", "param") for s in symbols_in(outputs))


def mark_held_inputs(diagram: Diagram, wiring: Wiring) -> None:
    """For each block with ``hold_inputs``: its input elements fed by piecewise-constant
    outputs (flat positions, in port order)."""
    for i, block in enumerate(wiring.blocks):
        hold = getattr(block, "hold_inputs", None)
        if hold is None:
            continue
        positions, start = [], 0
        for port, source in zip(block.input_ports, wiring.sources[i]):
            held = piecewise_constant_outputs(diagram, wiring, source.block)
            offset = sum(p.size for p in wiring.blocks[source.block].output_ports[:source.port])
            size = wiring.blocks[source.block].output_ports[source.port].size
            for j, e in enumerate(range(*source.elements.indices(size))):
                if held is None or offset + e in held:
                    positions.append(start + j)
            start += port.size
        hold(positions)
