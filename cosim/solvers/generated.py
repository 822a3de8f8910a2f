"""The master's time loop as generated Python: the fast path for traceable diagrams.

The interpreted master (``cosim.solvers.interpreted.simulate``) calls each block's methods at each
step. When every block's equations can be traced (``cosim.codegen.symbolic``), this module writes
the same loop as one straight-line Python function instead: outputs in evaluation order,
RK4 stages (with the inputs held, loop-invariant terms hoisted out of the stages), exact
zero-order-hold updates of linear blocks, recording and divergence checks, all over local
variables. It performs the same floating-point operations in the same order as the
interpreted master, so both give the same numbers (a test checks it); it only removes the
per-call overhead. The generated source is built from traced expressions only: no text
from a diagram file enters it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import time as clock

import numpy as np

from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DivergenceError, SimulationError
from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.interpreted import locate_failure
from cosim.core.methods import zero_order_hold
from cosim.solvers.raw import Progress
from cosim.solvers.raw import RawRun
from cosim.solvers.raw import divergence_message
from cosim.codegen.symbolic import Expr, Symbol, TracedBlock, nodes_in_order, trace_block
from cosim.core.errors import TracingError

#: names the generated code calls, bound as locals of the generated function
RUNTIME = {"_sin": math.sin, "_cos": math.cos, "_tan": math.tan, "_exp": math.exp,
           "_log": math.log, "_sqrt": math.sqrt, "_atan2": math.atan2, "_asin": math.asin,
           "_acos": math.acos, "_atan": math.atan, "_abs": abs, "_min": FLOAT_MATH.min,
           "_max": FLOAT_MATH.max, "_sat": FLOAT_MATH.sat, "_sgn": FLOAT_MATH.sgn,
           "_where": FLOAT_MATH.where, "_clip": FLOAT_MATH.clip}
_INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/", "pow": "**"}


class _Writer:
    """Source lines with indentation, and fresh temporary names."""

    def __init__(self):
        self.lines: list[str] = []
        self.indent = 1
        self.count = 0

    def line(self, text: str) -> None:
        self.lines.append("    " * self.indent + text)

    def temp(self, prefix: str = "v") -> str:
        self.count += 1
        return f"{prefix}{self.count}"


def _literal(value: float) -> str:
    if value != value or value in (math.inf, -math.inf):
        return f"float('{value}')"
    return repr(float(value))


def _operand(e: Expr, names: dict) -> str:
    if e.op == "const":
        return _literal(e.value)
    if e.op == "sym":
        if e.value not in names:
            raise TracingError(f"the equations use {e.value}, which is not available there "
                               f"(an output reads an input it does not declare as fed through)")
        return names[e.value]
    return names[e.key]


def emit(writer: _Writer, roots: list[Expr], names: dict) -> list[str]:
    """Write assignments computing ``roots``; return the operand text of each root.

    ``names`` maps Symbols (and already computed node keys) to variable names; computed
    nodes are added to it, so a later call reuses them.
    """
    for node in nodes_in_order(roots):
        if node.key in names:
            continue
        args = [_operand(a, names) for a in node.args]
        if node.op in _INFIX:
            text = f"{args[0]} {_INFIX[node.op]} {args[1]}"
        elif node.op == "neg":
            text = f"-{args[0]}"
        else:
            text = f"_{node.op}({', '.join(args)})"
        name = writer.temp()
        writer.line(f"{name} = {text}")
        names[node.key] = name
    return [_operand(r, names) for r in roots]


def _depends_on(roots: list[Expr], kinds: set[str]) -> set:
    """Keys of the nodes under ``roots`` that depend on a symbol of one of ``kinds``."""
    dependent: set = set()
    for node in nodes_in_order(roots):
        if any((a.op == "sym" and a.value.kind in kinds) or a.key in dependent
               for a in node.args):
            dependent.add(node.key)
    return dependent


@dataclass
class GeneratedLoop:
    """The compiled loop and what its rows hold."""

    function: Callable
    columns: list[tuple[int, int, int]]     # (block, port, element) of each recorded value
    source: str


def generate_loop(wiring: Wiring, recorded: list[tuple[int, int, slice]], substeps: int,
                  h: float) -> GeneratedLoop:
    """Generate the time loop for ``wiring``; raises TracingError if a block cannot be."""
    traced = [trace_block(b, parameters_as_symbols=False) for b in wiring.blocks]
    writer = _Writer()
    state = {i: [f"x{i}_{j}" for j in range(b.state_size)] for i, b in enumerate(wiring.blocks)}
    all_states = [n for i in sorted(state) for n in state[i]]
    writer.line("rows = []")
    writer.line("append = rows.append")
    writer.line("k = 0")
    writer.line("try:")
    writer.indent += 1
    writer.line("for k in range(n_steps + 1):")
    writer.indent += 1
    writer.line("t = t_start + k * h")
    outputs = _emit_outputs(writer, wiring, traced, state)
    columns = [(b, p, e) for b, p, elements in recorded
               for e in range(*elements.indices(wiring.blocks[b].output_ports[p].size))]
    row = ", ".join(outputs[c] for c in columns)
    writer.line(f"append(({row}{',' if len(columns) == 1 else ''}))")
    writer.line("if k == n_steps:")
    writer.line("    break")
    new_states = {}
    for i in dict.fromkeys(j for j in wiring.schedule if wiring.blocks[j].state_size):
        held = _input_names(wiring, i, outputs)
        if wiring.blocks[i].linear_model() is not None:
            new_states[i] = _emit_zoh(writer, wiring.blocks[i], state[i], held, h)
        else:
            new_states[i] = _emit_rk4(writer, traced[i], state[i], held, substeps)
    for i, names in new_states.items():
        if names:
            writer.line(f"{', '.join(state[i])}, = {', '.join(names)},")
            checks = " and ".join(f"-bound < {n} < bound" for n in state[i])
            writer.line(f"if not ({checks}):")
            writer.line(f"    return rows, k, 'diverged', {i}, ({', '.join(state[i])},)")
    writer.line("if progress is not None and k % stride == 0:")
    writer.line("    progress(k / n_steps)")
    writer.indent -= 2
    writer.line("except (ArithmeticError, ValueError) as error:")
    writer.line(f"    return rows, k, error, None, ({''.join(n + ', ' for n in all_states)})")
    writer.line("return rows, k, None, None, ()")
    unpack = f"    {', '.join(all_states)}, = x0\n" if all_states else ""
    header = ("def loop(n_steps, t_start, h, x0, progress, stride, bound, "
              + ", ".join(f"{name}={name}" for name in RUNTIME) + "):\n")
    source = header + unpack + "\n".join(writer.lines) + "\n"
    namespace = dict(RUNTIME)
    exec(compile(source, "<cosim generated loop>", "exec"), namespace)  # our own code only
    return GeneratedLoop(namespace["loop"], columns, source)


def _emit_outputs(writer: _Writer, wiring: Wiring, traced: list[TracedBlock],
                  state: dict) -> dict[tuple[int, int, int], str]:
    """Outputs of every block at t, in evaluation order: (block, port, i) -> operand."""
    outputs: dict[tuple[int, int, int], str] = {}
    for i in wiring.schedule:
        names: dict = {Symbol("time"): "t"}
        names.update({Symbol("state", (j,)): n for j, n in enumerate(state[i])})
        names.update(_input_names(wiring, i, outputs))
        roots = [e for port in traced[i].outputs for e in port]
        results = emit(writer, roots, names)
        position = 0
        for p, port in enumerate(traced[i].outputs):
            for e in range(len(port)):
                outputs[(i, p, e)] = results[position]
                position += 1
    return outputs


def _input_names(wiring: Wiring, i: int, outputs: dict) -> dict[Symbol, str]:
    """Inputs of block i whose source output is already computed: Symbol -> operand.

    (An input missing here is one the block's outputs do not feed through; if the
    equations use it anyway, emitting them raises a TracingError.)"""
    names = {}
    block = wiring.blocks[i]
    for port, source in enumerate(wiring.sources[i]):
        elements = range(*source.elements.indices(
            wiring.blocks[source.block].output_ports[source.port].size))
        for j, e in zip(range(block.input_ports[port].size), elements):
            key = (source.block, source.port, e)
            if key in outputs:
                names[Symbol("input", (port, j))] = outputs[key]
    return names


def _emit_rk4(writer: _Writer, traced: TracedBlock, state: list[str], held: dict,
              substeps: int) -> list[str]:
    """Classic RK4 over one communication step, as ``cosim.solvers.interpreted.rk4_stepper`` does it."""
    n = len(state)
    roots = traced.derivatives
    invariant_names = dict(held)
    varying = _depends_on(roots, {"state", "time"})
    invariant = [node for node in nodes_in_order(roots) if node.key not in varying]
    emit(writer, invariant, invariant_names)
    s = [writer.temp("s") for _ in range(n)]
    writer.line(f"{', '.join(s)}, = {', '.join(state)},")
    dt = writer.temp("dt")
    writer.line(f"{dt} = h / {substeps}")
    writer.line(f"half = 0.5 * {dt}")
    writer.line(f"sixth = {dt} / 6.0")
    loop = substeps > 1
    if loop:
        writer.line(f"for j in range({substeps}):")
        writer.indent += 1
        writer.line(f"tj = t + j * {dt}")
    else:
        writer.line(f"tj = t + 0 * {dt}")

    def stage(time_name: str, states: list[str]) -> list[str]:
        names = dict(invariant_names)
        names[Symbol("time")] = time_name
        names.update({Symbol("state", (j,)): v for j, v in enumerate(states)})
        results = emit(writer, roots, names)
        ks = [writer.temp("k") for _ in range(n)]
        writer.line(f"{', '.join(ks)}, = {', '.join(results)},")
        return ks

    k1 = stage("tj", s)
    a = [writer.temp("a") for _ in range(n)]
    writer.line(f"{', '.join(a)}, = " + ", ".join(f"{x} + half * {k}" for x, k in zip(s, k1)) + ",")
    writer.line("tm = tj + half")
    k2 = stage("tm", a)
    b = [writer.temp("a") for _ in range(n)]
    writer.line(f"{', '.join(b)}, = " + ", ".join(f"{x} + half * {k}" for x, k in zip(s, k2)) + ",")
    k3 = stage("tm", b)
    c = [writer.temp("a") for _ in range(n)]
    writer.line(f"{', '.join(c)}, = " + ", ".join(f"{x} + {dt} * {k}" for x, k in zip(s, k3)) + ",")
    writer.line(f"te = tj + {dt}")
    k4 = stage("te", c)
    writer.line(f"{', '.join(s)}, = " + ", ".join(
        f"{x} + sixth * ({p} + 2.0 * ({q} + {r}) + {w})"
        for x, p, q, r, w in zip(s, k1, k2, k3, k4)) + ",")
    if loop:
        writer.indent -= 1
    return s


def _emit_zoh(writer: _Writer, block, state: list[str], held: dict, h: float) -> list[str]:
    """x+ = Ad x + Bd u with the zero-order-hold matrices, as ``zoh_stepper`` does it."""
    A, B, _, _ = block.linear_model()
    Ad, Bd = zero_order_hold(A, B, h)
    inputs = [held[Symbol("input", (p, j))] for p, port in enumerate(block.input_ports)
              for j in range(port.size)]
    new = [writer.temp("z") for _ in state]
    for name, ra, rb in zip(new, Ad, Bd):
        terms_a = [f"{_literal(v)} * {state[j]}" for j, v in enumerate(ra) if v != 0.0]
        terms_b = [f"{_literal(v)} * {inputs[j]}" for j, v in enumerate(rb) if v != 0.0]
        sum_a = " + ".join(["0.0"] + terms_a)
        sum_b = " + ".join(["0.0"] + terms_b)
        writer.line(f"{name} = ({sum_a}) + ({sum_b})")
    return new


def simulate_generated(diagram: Diagram, wiring: Wiring, recorded: list[tuple[int, int, slice]],
                       progress: Progress | None = None) -> RawRun:
    """Run the diagram with a generated loop; raises TracingError if it cannot be made."""
    settings = diagram.settings
    generated = generate_loop(wiring, recorded, settings.substeps, settings.step)
    x0 = tuple(v for b in wiring.blocks for v in b.initial_state)
    stride = max(1, settings.steps // 100)
    started = clock.perf_counter()
    rows, k, problem, block, states = generated.function(
        settings.steps, settings.t_start, settings.step, x0, progress, stride,
        settings.divergence_bound)
    wall = clock.perf_counter() - started
    t = settings.t_start + k * settings.step
    run = RawRun(time=list(settings.t_start + settings.step * np.arange(len(rows))),
                 records=[], wall_time_s=wall)
    run.signals = _split(rows, recorded, wiring)
    if problem == "diverged":
        run.status = "diverged"
        run.error = DivergenceError(divergence_message(states, settings.divergence_bound),
                                    block=wiring.names[block], time=t + settings.step)
    elif problem is not None:
        run.status = "failed"
        run.error = locate_failure(wiring, _unflatten(states, wiring), t, settings.step,
                                   settings.substeps) or SimulationError(
            f"{type(problem).__name__}: {problem}", time=t)
    run.message = str(run.error) if run.error else ""
    if progress is not None:
        progress(1.0)
    return run


def _unflatten(states: tuple, wiring: Wiring) -> list[list[float]]:
    result, start = [], 0
    for block in wiring.blocks:
        result.append(list(states[start:start + block.state_size]))
        start += block.state_size
    return result


def _split(rows: list[tuple], recorded, wiring: Wiring) -> list[np.ndarray]:
    """The recorded rows as one array per recorded signal."""
    sizes = [len(range(*e.indices(wiring.blocks[b].output_ports[p].size)))
             for b, p, e in recorded]
    table = np.array(rows, dtype=float).reshape(len(rows), sum(sizes))
    arrays, start = [], 0
    for size in sizes:
        arrays.append(table[:, start:start + size])
        start += size
    return arrays
