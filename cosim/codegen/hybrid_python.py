"""A traced block's equations, hybrid part included, as generated Python functions.

``block_functions(traced)`` writes each equation of a ``TracedBlock`` (or
``TracedHybridBlock``) as one Python function from its expressions (``python_emitter``:
one assignment per distinct node, the math namespace bound as locals), with the block
contract's arguments, so a master that calls the block's methods can call these instead:

    outputs(m, t, x, u, d=())         -> one list per output port
    derivatives(m, t, x, u, d=())     -> one value per state
    zero_crossings(m, t, x, u, d=())  -> one value per declared crossing
    update(m, t, x, u, d)             -> the next discrete state
    events[name](t, x, u, d)          -> (new x or None, new d or None, stop: a float)

``m`` is accepted and ignored (the functions are the block's equations already evaluated
over floats); parameters are numbers folded in (``trace_equations(block, False)``).
Only traced expressions enter the source: no text from a diagram.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from cosim.codegen.hybrid_tracing import TracedHybridBlock, TracedReset
from cosim.codegen.python_emitter import RUNTIME, Writer, emit
from cosim.codegen.symbolic import Expr, Symbol, TracedBlock


@dataclass
class BlockFunctions:
    """A block's equations as generated functions (module docstring)."""

    outputs: Callable
    derivatives: Callable
    zero_crossings: Callable | None = None
    update: Callable | None = None
    events: dict[str, Callable | None] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    source: str = ""


def _names(traced: TracedBlock) -> dict:
    """Each of the block's symbols as the text reading it from the contract's arguments."""
    block = traced.block
    names: dict = {Symbol("time", ()): "t"}
    names.update({Symbol("state", (i,)): f"x[{i}]" for i in range(block.state_size)})
    names.update({Symbol("input", (p, i)): f"u[{p}][{i}]"
                  for p, port in enumerate(block.input_ports) for i in range(port.size)})
    names.update({Symbol("discrete", (k,)): f"d[{k}]" for k in range(block.discrete_size)})
    return names


def _function(name: str, arguments: str, traced: TracedBlock, roots: list[Expr],
              result: Callable[[list[str]], str]) -> str:
    """Source of one function computing ``roots``; ``result`` makes the returned text from
    their operands."""
    writer = Writer()
    values = emit(writer, roots, _names(traced))
    writer.line(f"return {result(values)}")
    header = ", ".join([arguments] + [f"{f}={f}" for f in RUNTIME])
    return f"def {name}({header}):\n" + "\n".join(writer.lines) + "\n"


def _listed(values: list[str]) -> str:
    return f"[{', '.join(values)}]"


def _ports(sizes: list[int]) -> Callable[[list[str]], str]:
    def result(values: list[str]) -> str:
        parts, start = [], 0
        for size in sizes:
            parts.append(_listed(values[start:start + size]))
            start += size
        return _listed(parts)
    return result


def _event_source(name: str, traced: TracedBlock, reset: TracedReset) -> str:
    nx = 0 if reset.x is None else len(reset.x)
    nd = 0 if reset.d is None else len(reset.d)
    roots = list(reset.x or []) + list(reset.d or []) + [reset.stop]

    def result(values: list[str]) -> str:
        new_x = "None" if reset.x is None else _listed(values[:nx])
        new_d = "None" if reset.d is None else _listed(values[nx:nx + nd])
        return f"({new_x}, {new_d}, {values[-1]})"
    return _function(name, "t, x, u, d", traced, roots, result)


def block_functions(traced: TracedBlock) -> BlockFunctions:
    """The generated functions of one traced block (module docstring)."""
    sizes = [len(port) for port in traced.outputs]
    sources = {"outputs": _function("outputs", "m, t, x, u, d=()", traced,
                                    [e for port in traced.outputs for e in port],
                                    _ports(sizes)),
               "derivatives": _function("derivatives", "m, t, x, u, d=()", traced,
                                        list(traced.derivatives), _listed)}
    events: dict[str, str | None] = {}
    if isinstance(traced, TracedHybridBlock):
        if traced.block.zero_crossing_list:
            sources["zero_crossings"] = _function("zero_crossings", "m, t, x, u, d=()",
                                                  traced, list(traced.zero_crossings),
                                                  _listed)
        if traced.update is not None:
            sources["update"] = _function("update", "m, t, x, u, d", traced,
                                          list(traced.update), _listed)
        for k, (event, reset) in enumerate(traced.events.items()):
            if reset is not None:
                events[event] = f"event_{k}"
                sources[f"event_{k}"] = _event_source(f"event_{k}", traced, reset)
            else:
                events[event] = None
    source = "\n".join(sources.values())
    namespace = dict(RUNTIME)
    exec(compile(source, f"<cosim block {traced.block.name}>", "exec"), namespace)
    reasons = {}
    if isinstance(traced, TracedHybridBlock):
        reasons = {e: r.reason for e, r in traced.events.items() if r is not None}
    return BlockFunctions(
        outputs=namespace["outputs"], derivatives=namespace["derivatives"],
        zero_crossings=namespace.get("zero_crossings"), update=namespace.get("update"),
        events={e: None if f is None else namespace[f] for e, f in events.items()},
        reasons=reasons, source=source)
