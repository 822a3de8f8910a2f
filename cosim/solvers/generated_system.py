"""The continuous system of a hybrid diagram as one generated Python function.

The hybrid master integrates the continuous system (``roles.continuous``: the blocks with
continuous state and the fed-through blocks between them) by RK4 over each segment; its
right-hand side f(t, X) evaluates every continuous block's outputs at the stage, then the
derivatives. Here the blocks' traced outputs are composed along the wiring (an input read
from a continuous block becomes that block's output expression; one read from a held
block, a discrete or sampled one, reads the master's output buffer, constant over a
segment; d reads the master's discrete states) and the derivatives written as one function
``f(t, X)`` (``python_emitter``: one assignment per distinct node). The same operations
on the same numbers as the blocks' own equations: the same results, fewer calls.
``rk4_integrator`` writes the master's RK4 over a segment out the same way.
"""
from __future__ import annotations

from typing import Callable

from cosim.codegen.method_tracing import (
    STATE,
    STEP,
    coefficient,
    stage_derivative,
    trace_method,
)
from cosim.codegen.python_emitter import RUNTIME, Writer, emit, inline
from cosim.codegen.symbolic import Expr, Symbol, substitute, symbol, symbols_in
from cosim.core.methods import RK4


def _held(b: int, p: int, e: int) -> Expr:
    return symbol("held", b, p, e)


def system_function(wiring, roles, traced: list, integrated: list[tuple],
                    values: list, discrete: list) -> Callable[[float, list], list]:
    """f(t, X) of the continuous system; ``integrated`` is the master's
    ``(i, a, b, ...)`` per integrated block (its slice of X), ``values`` and ``discrete``
    the master's output buffers and discrete states (read when f is called)."""
    continuous = set(roles.continuous)
    offsets = {row[0]: row[1] for row in integrated}
    composed: dict[int, list[list[Expr]]] = {}

    def port_exprs(b: int, p: int) -> list[Expr]:
        if b in continuous:
            return composed_outputs(b)[p]
        size = wiring.blocks[b].output_ports[p].size
        return [_held(b, p, e) for e in range(size)]

    def mapping_of(i: int, roots: list[Expr]) -> dict:
        block, mapping = wiring.blocks[i], {}
        read = sorted({s.index[0] for s in symbols_in(roots) if s.kind == "input"})
        for port in read:                # only the inputs read: no walk round a loop
            source = wiring.sources[i][port]
            exprs = port_exprs(source.block, source.port)[source.elements]
            mapping.update({Symbol("input", (port, e)): v for e, v in enumerate(exprs)})
        mapping.update({Symbol("state", (k,)): symbol("X", offsets[i] + k)
                        for k in range(block.state_size)} if i in offsets else {})
        mapping.update({Symbol("discrete", (k,)): symbol("d", i, k)
                        for k in range(block.discrete_size)})
        return mapping

    def composed_outputs(i: int) -> list[list[Expr]]:
        if i not in composed:
            outputs = traced[i].outputs
            mapping, memo = mapping_of(i, [e for port in outputs for e in port]), {}
            composed[i] = [[substitute(e, mapping, memo) for e in port] for port in outputs]
        return composed[i]

    roots: list[Expr] = []
    for row in integrated:
        i = row[0]
        mapping, memo = mapping_of(i, traced[i].derivatives), {}
        roots += [substitute(e, mapping, memo) for e in traced[i].derivatives]
    names: dict = {Symbol("time", ()): "t"}
    size = sum(wiring.blocks[row[0]].state_size for row in integrated)
    names.update({Symbol("X", (j,)): f"X[{j}]" for j in range(size)})
    for b, block in enumerate(wiring.blocks):
        names.update({Symbol("held", (b, p, e)): f"values[{b}][{p}][{e}]"
                      for p, port in enumerate(block.output_ports) for e in range(port.size)})
        names.update({Symbol("d", (b, k)): f"d[{b}][{k}]" for k in range(block.discrete_size)})
    writer = Writer()
    results = emit(writer, roots, names)
    writer.line(f"return [{', '.join(results)}]")
    header = ", ".join(["t", "X", "values=values", "d=d"] + [f"{f}={f}" for f in RUNTIME])
    source = "def system(" + header + "):\n" + "\n".join(writer.lines) + "\n"
    namespace = dict(RUNTIME, values=values, d=discrete)
    exec(compile(source, "<cosim hybrid system>", "exec"), namespace)
    return namespace["system"]


def rk4_integrator(system: Callable[[float, list], list], size: int
                   ) -> Callable[[float, list, float, int], list]:
    """``integrate(t, X, h, substeps)``: ``substeps`` RK4 steps of h / substeps from (t, X)
    on ``system``, the master's ``integrate_from`` with the method's formulas written out
    element by element (``method_tracing``: the same operations as ``RK4.step``)."""
    method = trace_method(RK4)
    writer = Writer()
    writer.line("dt = h / substeps")
    names: dict = {STEP: "dt"}
    for name, expr in method.coefficients.items():
        writer.line(f"c_{name} = {inline(expr, names)}")
    writer.line("for j in range(substeps):")
    writer.indent += 1
    writer.line("tj = t + j * dt")
    for j, time in enumerate(method.stage_times):
        at = "tj" if time is None else f"tj + c_{time}"
        if method.stage_is_start(j):
            writer.line(f"k{j} = f({at}, X)")
            continue
        elements = []
        for i in range(size):
            local = {STATE: f"X[{i}]", **{coefficient(n): f"c_{n}" for n in method.coefficients},
                     **{stage_derivative(q): f"k{q}[{i}]" for q in range(j)}}
            elements.append(inline(method.stage_states[j], local))
        writer.line(f"k{j} = f({at}, [{', '.join(elements)}])")
    elements = []
    for i in range(size):
        local = {STATE: f"X[{i}]", **{coefficient(n): f"c_{n}" for n in method.coefficients},
                 **{stage_derivative(q): f"k{q}[{i}]" for q in range(len(method.stage_times))}}
        elements.append(inline(method.update, local))
    writer.line(f"X = [{', '.join(elements)}]")
    writer.indent -= 1
    writer.line("return X")
    source = "def integrate(t, X, h, substeps, f=f):\n" + "\n".join(writer.lines) + "\n"
    namespace = {"f": system}
    exec(compile(source, "<cosim hybrid rk4>", "exec"), namespace)
    return namespace["integrate"]
