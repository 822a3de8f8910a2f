"""The master's time loop as generated Python: the fast path for traceable diagrams.

The interpreted master (``cosim.solvers.interpreted``) calls each block's methods at each
step. When every block's equations can be traced (``cosim.codegen.symbolic``), this module
writes the same loop as one straight-line Python function instead: outputs in evaluation order,
RK4 stages (with the inputs held, loop-invariant terms hoisted out of the stages), exact
zero-order-hold updates of linear blocks, recording and divergence checks, all over local
variables. It performs the same floating-point operations in the same order as the
interpreted master, so both give the same numbers (a test checks it); it only removes the
per-call overhead. The generated source is built from traced expressions only: no text
from a diagram file enters it.

On the continuous coupling, blocks whose equations do not trace but that the loop can
call (imported FMUs: ``cosim.solvers.plan.CalledBlock``) are called through the block
contract, their bound methods held in the generated function's defaults (``outputs_<i>``,
``derivatives_<i>``, ``advance_flat_<i>``), and a CS FMU's extrapolation
(``cosim.solvers.extrapolation``: its traced formulas over the points held in local
variables) is written into the loop, with the same calls in the same order and the same
operations as the continuous master's, so the numbers are the interpreted engine's. A model-exchange FMU joined to the
continuous system is integrated on the event integrator's step grid (each step from the
last one's end, ``completedIntegratorStep`` after it), as the master does with one. A CS
FMU that offers ``direct_calls`` (every port Float64/Real, no events) is not called
through ``outputs_flat``/``advance_flat``: the FMI calls they reduce to are written
inline (``d<i>_get(d<i>_c, ...)``, the status checked there, a failure raised by the
block's own ``fail``), SetReal skipped when the inputs equal the last set, as the block
does, so the FMU sees the same calls.
"""
from __future__ import annotations

import time as clock
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from cosim.codegen.contract import trace_blocks
from cosim.codegen.method_tracing import (
    STATE,
    STEP,
    TracedMethod,
    coefficient,
    stage_derivative,
    trace_method,
)
from cosim.codegen.parameter_slots import parameter_rewriter
from cosim.codegen.python_emitter import RUNTIME, Writer, depends_on, emit, inline, literal
from cosim.codegen.symbolic import (
    Symbol,
    TracedBlock,
    as_expr,
    constant,
    nodes_in_order,
    symbol,
    trace_block,
)
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import (
    CosimError,
    DivergenceError,
    EngineCannotRun,
    SimulationError,
    TracingError,
)
from cosim.core.mathops import FLOAT_MATH
from cosim.core.methods import RK4, zero_order_hold
from cosim.solvers.continuous import locate_step_failure
from cosim.solvers.extrapolation import GAUSS, difference, linear, midpoint, quadratic
from cosim.solvers.plan import Roles, block_roles, fmu_event_refused
from cosim.solvers.raw import (
    Progress,
    RawRun,
    divergence_message,
    ended_by,
    recorded_steps,
)

#: the integration method of native blocks, traced once
RK4_CODE = trace_method(RK4)

#: the extrapolation's formulas (``cosim.solvers.extrapolation``), traced once, over the
#: symbols ``ex`` (name,)
EXTRAPOLATION = {
    "difference": as_expr(difference(*(symbol("ex", n) for n in ("a", "b", "ta", "tb")))),
    "linear": as_expr(linear(*(symbol("ex", n) for n in ("y0", "d1", "s0")))),
    "quadratic": as_expr(quadratic(*(symbol("ex", n) for n in ("y0", "d1", "d2", "s0",
                                                                "s1")))),
    "midpoint": as_expr(midpoint(symbol("ex", "a"), symbol("ex", "b"))),
}


def _formula(name: str, **operands: str) -> str:
    """An extrapolation formula written over the named operands."""
    return inline(EXTRAPOLATION[name], {Symbol("ex", (k,)): v for k, v in operands.items()})


@dataclass(frozen=True)
class _History:
    """An ``Extrapolator``'s last ``order + 1`` points and divided differences as local
    variables of the generated loop (``prefix``_t<j>, _v<j>_<e>, _d1_<e>, _d2_<e>); at
    step k it holds min(k + 1, order + 1) points, as the Extrapolator does."""

    prefix: str
    order: int
    size: int

    def t(self, j: int) -> str:
        return f"{self.prefix}_t{j}"

    def v(self, j: int, e: int) -> str:
        return f"{self.prefix}_v{j}_{e}"

    def d(self, n: int, e: int) -> str:
        return f"{self.prefix}_d{n}_{e}"

    def variables(self) -> list[str]:
        """Every variable, for the zeros they start at (read only once set)."""
        names = [self.t(j) for j in range(self.order + 1)]
        names += [self.v(j, e) for j in range(self.order + 1) for e in range(self.size)]
        return names + [self.d(n, e) for n in (1, 2) for e in range(self.size)]


@dataclass
class GeneratedLoop:
    """The compiled loop and what its rows hold."""

    function: Callable
    columns: list[tuple[int, int, int]]     # (block, port, element) of each recorded value
    source: str
    parameters: tuple = ()                  # the values of the source's P0, P1, ... slots


def generate_loop(wiring: Wiring, recorded: list[tuple[int, int, slice]], substeps: int,
                  h: float, record_every: int = 1) -> GeneratedLoop:
    """Generate the held-input (Jacobi) time loop for ``wiring``: co-simulation FMUs are
    called (``outputs_flat`` at t, ``advance_flat`` with the inputs held); raises
    TracingError if another block cannot be traced."""
    slots: list[float] = []
    traced = _traced_or_called(wiring, slots)
    called: dict[str, Any] = {}
    writer = Writer()
    state = {i: [f"x{i}_{j}" for j in range(b.state_size)] for i, b in enumerate(wiring.blocks)}
    all_states = [n for i in sorted(state) for n in state[i]]
    _emit_loop_start(writer)
    outputs = _emit_outputs(writer, wiring, traced, state, called)
    columns = _emit_record(writer, wiring, recorded, outputs, record_every)
    new_states = {}
    for i in dict.fromkeys(j for j in wiring.schedule if wiring.blocks[j].state_size
                           or traced[j] is None):
        if traced[i] is None:                   # a CS FMU: doStep with the inputs held
            names = _input_names(wiring, i, outputs)
            block = wiring.blocks[i]
            held = [names[Symbol("input", (p, j))] for p, port in enumerate(block.input_ports)
                    for j in range(port.size)]
            _emit_advance(writer, block, i, held, called)
            continue
        held = _input_names(wiring, i, outputs)
        if wiring.blocks[i].linear_model() is not None:
            new_states[i] = _emit_zoh(writer, wiring.blocks[i], state[i], held, h)
        else:
            new_states[i] = _emit_method(writer, traced[i], state[i], held, substeps, RK4_CODE)
    for i, names in new_states.items():
        if names:
            writer.line(f"{', '.join(state[i])}, = {', '.join(names)},")
            _emit_divergence_check(writer, i, state[i])
    _emit_loop_end(writer, all_states)
    return _compile(writer, all_states, columns, called, slots)


def _emit_loop_start(writer: Writer, before_loop=None) -> None:
    """The record list, then ``try: for k ...: t = t_start + k h`` (indented into)."""
    writer.line("rows = []")
    writer.line("append = rows.append")
    if before_loop is not None:
        before_loop()
    writer.line("k = 0")
    writer.line("try:")
    writer.indent += 1
    writer.line("for k in range(n_steps + 1):")
    writer.indent += 1
    writer.line("t = t_start + k * h")


def _emit_record(writer: Writer, wiring: Wiring, recorded, outputs: dict,
                 record_every: int = 1) -> list:
    """Append the recorded outputs to the rows (with ``record_every`` > 1 every n-th point
    and the last: the test is written only then); stop after the last point. The columns."""
    columns = [(b, p, e) for b, p, elements in recorded
               for e in range(*elements.indices(wiring.blocks[b].output_ports[p].size))]
    row = ", ".join(outputs[c] for c in columns)
    if record_every > 1:
        writer.line("if k % record_every == 0 or k == n_steps:")
        writer.indent += 1
    writer.line(f"append(({row}{',' if len(columns) == 1 else ''}))")
    if record_every > 1:
        writer.indent -= 1
    writer.line("if k == n_steps:")
    writer.line("    break")
    return columns


def _emit_divergence_check(writer: Writer, i: int, state: list[str]) -> None:
    checks = " and ".join(f"-bound < {n} < bound" for n in state)
    writer.line(f"if not ({checks}):")
    writer.line(f"    return rows, k, 'diverged', {i}, ({', '.join(state)},)")


def _emit_loop_end(writer: Writer, all_states: list[str]) -> None:
    """Progress, the end of the loop, and what whatever a block raised, or Ctrl-C /
    SIGTERM (a KeyboardInterrupt), returns: the rows so far and the states."""
    writer.line("if progress is not None and k % stride == 0:")
    writer.line("    progress(k / n_steps)")
    writer.indent -= 2
    writer.line("except (Exception, KeyboardInterrupt) as error:   # a block raised, Ctrl-C")
    writer.line(f"    return rows, k, error, None, ({''.join(n + ', ' for n in all_states)})")
    writer.line(f"return rows, k, None, None, ({''.join(n + ', ' for n in all_states)})")


def generate_continuous_loop(wiring: Wiring, roles: Roles, recorded: list[tuple[int, int, slice]],
                             substeps: int, h: float, record_every: int = 1) -> GeneratedLoop:
    """The continuous master's loop (``cosim.solvers.continuous``) as one function.

    Per step: outputs at t (a sampled block only at its instants: its variables keep their
    values in between), the record, the sampled blocks' own steps, then ``substeps`` steps
    of the method over the stacked continuous state, every stage evaluating the continuous
    blocks' outputs and derivatives. Blocks that do not trace but step themselves or join
    the continuous system (FMUs) are called (see the module docstring). Raises
    TracingError for another block that cannot be traced."""
    slots: list[float] = []
    traced = _traced_or_called(wiring, slots)
    blocks = wiring.blocks
    called: dict[str, Any] = {"float_math": FLOAT_MATH}
    writer = Writer()
    state = {i: [f"x{i}_{j}" for j in range(b.state_size)] for i, b in enumerate(blocks)}
    all_states = [n for i in sorted(state) for n in state[i]]
    integrated = [n for i in roles.integrated for n in state[i]]
    method = RK4_CODE
    coefficients: dict = {}
    histories = _histories(wiring, roles)

    def before_loop() -> None:
        coefficients.update(_emit_coefficients(writer, method, substeps))
        for history in (h for pair in histories.values() for h in pair):
            writer.line(" = ".join(history.variables()) + " = 0.0")
    _emit_loop_start(writer, before_loop)
    for i, period, offset in roles.sampled:
        writer.line(f"now{i} = k >= {offset} and (k - {offset}) % {period} == 0")
    sampled = {i for i, _, _ in roles.sampled}
    outputs: dict = {}
    for i in wiring.schedule:
        guarded = i in sampled
        if guarded:
            writer.line(f"if k == 0 or now{i}:")
            writer.indent += 1
        _emit_block_outputs(writer, wiring, traced, i, "t", state[i], outputs, called)
        if guarded:
            _hold_outputs(writer, i, outputs)
            writer.indent -= 1
    columns = _emit_record(writer, wiring, recorded, outputs, record_every)
    for i in roles.stepped:
        _emit_stepped_step(writer, wiring, i, histories, outputs, called)
    for i, period, _ in roles.sampled:
        if blocks[i].state_size:
            _emit_sampled_step(writer, wiring, traced, i, state[i], outputs, period, substeps,
                               h)
    continuous = set(roles.continuous)
    held = {key: name for key, name in outputs.items() if key[0] not in continuous}
    new = _emit_system_step(writer, wiring, traced, roles, state, outputs, held, substeps,
                            method, coefficients, called, histories)
    if integrated:
        writer.line(f"{', '.join(integrated)}, = {', '.join(new)},")
    for i in roles.integrated + [i for i in sampled if blocks[i].state_size]:
        _emit_divergence_check(writer, i, state[i])
    _emit_loop_end(writer, all_states)
    return _compile(writer, all_states, columns, called, slots)


def _traced_or_called(wiring: Wiring, slots: list[float] | None = None
                      ) -> list[TracedBlock | None]:
    """Each block traced, or None for one the loop calls instead (one that does not trace
    but steps itself or joins the continuous system); TracingError for any other. With
    ``slots`` (a list, filled here) the tunable parameters are run-time values: each
    largest sub-expression of parameters alone becomes a symbol ``slot`` (k,), its value
    ``slots[k]`` computed by the same folding that made it a constant before
    (``_parameter_slots``); a block whose Python branches on a parameter keeps them
    folded."""
    result: list[TracedBlock | None] = []
    for block, item in zip(wiring.blocks, trace_blocks(wiring)):
        if isinstance(item, str):
            if not (block.self_stepping or block.joins_continuous_system):
                raise TracingError(item)
            item = None
        elif slots is not None and item.parameters:
            try:
                item = _parameter_slots(trace_block(block), slots)
            except TracingError:
                pass                             # value-dependent on a parameter: folded
        result.append(item)
    return result


def _parameter_slots(traced: TracedBlock, slots: list[float]) -> TracedBlock:
    """``traced`` (parameters as symbols) with every largest parameter-only sub-expression
    replaced by ``Symbol("slot", (k,))``, its value appended to ``slots``: the value the
    folded trace had there (``substitute`` folds with the same float operations)."""
    values: dict = {}
    for name, value in traced.parameters.items():
        if isinstance(value, list):
            values.update({Symbol("param", (name, i)): constant(float(v))
                           for i, v in enumerate(value)})
        else:
            values[Symbol("param", (name,))] = constant(float(value))

    def new_slot(e, value: float):
        slots.append(value)
        return symbol("slot", len(slots) - 1)

    rewrite = parameter_rewriter(values, new_slot, lone_parameters=True)
    return TracedBlock(traced.block, [[rewrite(e) for e in port] for port in traced.outputs],
                       [rewrite(e) for e in traced.derivatives], traced.parameters)


def _input_lists(wiring: Wiring, i: int, outputs: dict) -> str:
    """Block i's inputs as the source of a list of one list per port, for a call of its
    methods: each element's operand, ``0.0`` for one whose source is not computed yet (an
    input its outputs do not feed through, so not read by them)."""
    names = _input_names(wiring, i, outputs)
    return "[" + ", ".join(
        "[" + ", ".join(names.get(Symbol("input", (p, j)), "0.0") for j in range(port.size))
        + "]" for p, port in enumerate(wiring.blocks[i].input_ports)) + "]"


def _emit_called_outputs(writer: Writer, wiring: Wiring, i: int, time: str, state: list[str],
                         outputs: dict, called: dict) -> None:
    """Block i's outputs at ``time`` by a call of its bound ``outputs`` (a called block)."""
    block = wiring.blocks[i]
    results = [[writer.temp("y") for _ in range(port.size)] for port in block.output_ports]
    if block.joins_continuous_system:
        function = f"outputs_{i}"
        called[function] = block.outputs
        target = "".join("(" + "".join(f"{n}, " for n in port) + "), " for port in results)
        writer.line(f"{_assigned(target)}{function}(float_math, {time}, [{', '.join(state)}], "
                    f"{_input_lists(wiring, i, outputs)})")
    else:                               # flat: the fed-through inputs in, every output out
        names = _input_names(wiring, i, outputs)
        fed = [names[Symbol("input", (p, j))] for p in block.fed_ports
               for j in range(block.input_ports[p].size)]
        flat = [n for port in results for n in port]
        direct = _direct_calls(block, i, called)
        if direct is not None:
            _emit_direct_outputs(writer, block, direct, time, fed, flat)
        else:
            function = f"outputs_flat_{i}"
            called[function] = block.outputs_flat
            writer.line(f"{_assigned(''.join(n + ', ' for n in flat))}"
                        f"{function}({time}, [{', '.join(fed)}])")
    for p, port in enumerate(results):
        for e, name in enumerate(port):
            outputs[(i, p, e)] = name


def _assigned(target: str) -> str:
    """``target = `` before a call, or nothing for a block without outputs (an FMU
    recording nothing: the call is kept for what it does to the FMU)."""
    return f"{target}= " if target else ""


def _emit_called_derivatives(writer: Writer, wiring: Wiring, i: int, time: str,
                             state: list[str], outputs: dict, called: dict) -> list[str]:
    """Block i's derivatives at ``time`` by a call of its bound ``derivatives``."""
    function = f"derivatives_{i}"
    called[function] = wiring.blocks[i].derivatives
    results = [writer.temp("d") for _ in state]
    writer.line(f"{''.join(n + ', ' for n in results)}= {function}(float_math, {time}, "
                f"[{', '.join(state)}], {_input_lists(wiring, i, outputs)})")
    return results


def _histories(wiring: Wiring, roles: Roles) -> dict[int, tuple[_History, _History]]:
    """Each stepped block's output and input histories (its extrapolation)."""
    result = {}
    for i in roles.stepped:
        block, order = wiring.blocks[i], roles.extrapolation[i]
        result[i] = (_History(f"ho{i}", order, sum(p.size for p in block.output_ports)),
                     _History(f"hi{i}", order, sum(p.size for p in block.input_ports)))
    return result


def _emit_stepped_step(writer: Writer, wiring: Wiring, i: int, histories: dict,
                       outputs: dict, called: dict) -> None:
    """A block that steps itself takes its step from t over h, as the continuous master's
    ``_SteppedBlock.step`` does: its outputs and inputs at t added to their histories,
    its ``advance_flat`` with the inputs' predicted mean over the step."""
    block = wiring.blocks[i]
    own = [outputs[(i, p, e)] for p, port in enumerate(block.output_ports)
           for e in range(port.size)]
    names = _input_names(wiring, i, outputs)
    inputs = [names[Symbol("input", (p, j))] for p, port in enumerate(block.input_ports)
              for j in range(port.size)]
    held_outputs, held_inputs = histories[i]
    _emit_push(writer, held_outputs, own)
    _emit_push(writer, held_inputs, inputs)
    mean = _emit_mean(writer, held_inputs)
    for k in block.held_inputs():           # discrete inputs: their value at t
        mean[k] = inputs[k]
    _emit_advance(writer, block, i, mean, called)


def _emit_advance(writer: Writer, block, i: int, inputs: list[str], called: dict) -> None:
    """Block i's step from t over h with ``inputs`` (every input element) held: its
    ``advance_flat``, or the FMI calls it reduces to written inline (``_direct_calls``)."""
    direct = _direct_calls(block, i, called)
    if direct is None:
        function = f"advance_flat_{i}"
        called[function] = block.advance_flat
        writer.line(f"{function}(t, h, [{', '.join(inputs)}])")
        return
    set_name, _, step_name = direct["names"]
    if direct["stop"]:                      # the FMU ended the run in its last step
        writer.line(f"if {direct['stop']}[0] is not None: raise {direct['stop']}[0]")
    if inputs:                              # as _set_flat_inputs: skipped when unchanged
        held = writer.temp("u")
        writer.line(f"{held} = ({''.join(n + ', ' for n in inputs)})")
        writer.line(f"if {held} != {direct['last']}:")
        writer.indent += 1
        for k, name in enumerate(inputs):
            writer.line(f"{direct['inputs_values']}[{k}] = {name}")
        writer.line(f"fmi_status = {direct['set']}({direct['c']}, {direct['inputs']})")
        writer.line(f"if fmi_status > 1: {direct['fail']}({set_name!r}, fmi_status, t, h, "
                    f"'step')")
        writer.line(f"{direct['last']} = {held}")
        writer.indent -= 1
    step_args = "".join(f", {n}" for n in direct["step_args"])
    writer.line(f"fmi_status = {direct['step']}({direct['c']}, t, h{step_args})")
    terminated = f" or {direct['terminated']}.value" if direct["terminated"] else ""
    writer.line(f"if fmi_status > 1{terminated}: {direct['fail']}({step_name!r}, fmi_status, "
                f"t, h, 'step')")


def _direct_calls(block, i: int, called: dict) -> dict | None:
    """The names, bound in ``called``, of block i's direct calls
    (``cosim.solvers.plan.CalledBlock.direct_calls``: the FMI calls its ``outputs_flat`` and
    ``advance_flat`` reduce to), or None if it has none; made once per block and loop."""
    key = f"direct_{i}"
    if key not in called:
        offer = getattr(block, "direct_calls", None)
        calls = offer() if offer is not None else None
        called[key] = calls
    calls = called[key]
    if calls is None:
        return None
    names: dict[str, Any] = {"names": calls["names"], "terminated": None, "stop": None}
    for role in ("set", "get", "step", "fail"):
        names[role] = f"d{i}_{role}"
        called[names[role]] = calls[role]
    names["c"], called[f"d{i}_c"] = f"d{i}_c", calls["component"]
    if calls.get("stop") is not None:
        names["stop"], called[f"d{i}_stop"] = f"d{i}_stop", calls["stop"]
    names["last"], called[f"d{i}_last"] = f"d{i}_last", calls["last_inputs"]
    if calls["terminated"] is not None:
        names["terminated"], called[f"d{i}_term"] = f"d{i}_term", calls["terminated"]
    for role in ("inputs", "outputs", "fed"):
        buffer = calls[role]
        if buffer is None:
            continue
        arguments = []
        for k, value in enumerate(buffer["args"]):
            arguments.append(f"d{i}_{role}{k}")
            called[arguments[-1]] = value
        names[role] = ", ".join(arguments)
        names[f"{role}_values"], called[f"d{i}_{role}_v"] = f"d{i}_{role}_v", buffer["values"]
    names["step_args"] = []
    for k, value in enumerate(calls["step_args"]):
        names["step_args"].append(f"d{i}_s{k}")
        called[names["step_args"][-1]] = value
    return names


def _emit_direct_outputs(writer: Writer, block, direct: dict, time: str, fed: list[str],
                         results: list[str]) -> None:
    """``outputs_flat`` as the FMI calls it reduces to: the fed inputs set (then the last
    inputs set, if they are all of them), every output read."""
    set_name, get_name, _ = direct["names"]
    if fed:
        for k, name in enumerate(fed):
            writer.line(f"{direct['fed_values']}[{k}] = {name}")
        writer.line(f"fmi_status = {direct['set']}({direct['c']}, {direct['fed']})")
        writer.line(f"if fmi_status > 1: {direct['fail']}({set_name!r}, fmi_status, {time}, "
                    f"h, 'outputs')")
        if len(block.fed_ports) == len(block.input_ports):
            writer.line(f"{direct['last']} = ({''.join(n + ', ' for n in fed)})")
    writer.line(f"fmi_status = {direct['get']}({direct['c']}, {direct['outputs']})")
    writer.line(f"if fmi_status > 1: {direct['fail']}({get_name!r}, fmi_status, {time}, h, "
                f"'outputs')")
    for k, name in enumerate(results):
        writer.line(f"{name} = {direct['outputs_values']}[{k}]")


def _emit_push(writer: Writer, history: _History, values: list[str]) -> None:
    """``Extrapolator.push(t, values)``: the points shifted, the divided differences."""
    for j in range(history.order, 0, -1):
        writer.line(f"{history.t(j)} = {history.t(j - 1)}")
        for e in range(history.size):
            writer.line(f"{history.v(j, e)} = {history.v(j - 1, e)}")
    writer.line(f"{history.t(0)} = t")
    for e, value in enumerate(values):
        writer.line(f"{history.v(0, e)} = {value}")
    if history.order < 1 or not history.size:
        return
    writer.line("if k >= 1:")
    writer.indent += 1
    t0, t1, t2 = (history.t(j) for j in range(3))
    for e in range(history.size):
        writer.line(f"{history.d(1, e)} = " + _formula(
            "difference", a=history.v(0, e), b=history.v(1, e), ta=t0, tb=t1))
    if history.order >= 2:
        writer.line("if k >= 2:")
        writer.indent += 1
        for e in range(history.size):
            old = writer.temp("q")
            writer.line(f"{old} = " + _formula("difference", a=history.v(1, e),
                                               b=history.v(2, e), ta=t1, tb=t2))
            writer.line(f"{history.d(2, e)} = " + _formula(
                "difference", a=history.d(1, e), b=old, ta=t0, tb=t2))
        writer.indent -= 1
    writer.indent -= 1


def _emit_prediction(writer: Writer, history: _History, time: str) -> list[str]:
    """``Extrapolator.at(time)``: the names of the predicted values."""
    if history.order == 0 or not history.size:
        return [history.v(0, e) for e in range(history.size)]
    results = [writer.temp("p") for _ in range(history.size)]
    s0, s1 = writer.temp("s0_"), writer.temp("s1_")
    t0, t1 = history.t(0), history.t(1)
    if history.order >= 2:
        writer.line("if k >= 2:")
        writer.indent += 1
        writer.line(f"{s0} = {time} - {t0}")
        writer.line(f"{s1} = {s0} * ({time} - {t1})")
        for e, name in enumerate(results):
            writer.line(f"{name} = " + _formula("quadratic", y0=history.v(0, e),
                                                d1=history.d(1, e), d2=history.d(2, e),
                                                s0=s0, s1=s1))
        writer.indent -= 1
        writer.line("elif k >= 1:")
    else:
        writer.line("if k >= 1:")
    writer.indent += 1
    writer.line(f"{s0} = {time} - {t0}")
    for e, name in enumerate(results):
        writer.line(f"{name} = " + _formula("linear", y0=history.v(0, e), d1=history.d(1, e),
                                            s0=s0))
    writer.indent -= 1
    writer.line("else:")
    writer.line("    " + "".join(f"{n}, " for n in results) + "= "
                + "".join(f"{history.v(0, e)}, " for e in range(history.size)))
    return results


def _emit_mean(writer: Writer, history: _History) -> list[str]:
    """``Extrapolator.mean(t, h)``: the names of the predicted means over the step."""
    if history.order == 0 or not history.size:
        return [history.v(0, e) for e in range(history.size)]
    results = [writer.temp("m") for _ in range(history.size)]
    writer.line("if k >= 1:")
    writer.indent += 1
    nodes = []
    for node in GAUSS:
        name = writer.temp("tn")
        writer.line(f"{name} = t + {literal(node)} * h")
        nodes.append(_emit_prediction(writer, history, name))
    for e, name in enumerate(results):
        writer.line(f"{name} = " + _formula("midpoint", a=nodes[0][e], b=nodes[1][e]))
    writer.indent -= 1
    writer.line("else:")
    writer.line("    " + "".join(f"{n}, " for n in results) + "= "
                + "".join(f"{history.v(0, e)}, " for e in range(history.size)))
    return results


def _emit_predicted_outputs(writer: Writer, wiring: Wiring, i: int, time: str,
                            history: _History, outputs: dict) -> None:
    """A stepped block's outputs at ``time`` as its extrapolation predicts them."""
    predicted = _emit_prediction(writer, history, time)
    for k in wiring.blocks[i].held_outputs():    # discrete: as at the communication point
        predicted[k] = history.v(0, k)
    names = iter(predicted)
    for p, port in enumerate(wiring.blocks[i].output_ports):
        for e in range(port.size):
            outputs[(i, p, e)] = next(names)


#: generated loop functions by source: one per diagram structure, whatever the values of
#: its tunable parameters (they are the loop's ``params``); only loops that hold no
#: block's bound methods (FMUs) are kept
_LOOPS: dict[str, Callable] = {}
#: how many loops ``_LOOPS`` keeps (the oldest is dropped)
LOOP_CACHE_SIZE = 32


def _compile(writer: Writer, all_states: list[str], columns,
             called: dict[str, Any] | None = None, slots: list[float] = ()) -> GeneratedLoop:
    """The generated function from the loop's lines; ``called``: name -> the called blocks'
    bound methods (and what they need), locals of the function like the math runtime;
    ``slots``: the values of the parameter slots, passed at run time as ``params``."""
    unpack = f"    {', '.join(all_states)}, = x0\n" if all_states else ""
    if slots:
        unpack += f"    {''.join(f'P{k}, ' for k in range(len(slots)))}= params\n"
    names = {**RUNTIME, **{name: value for name, value in (called or {}).items()
                           if not name.startswith("direct_")}}    # _direct_calls' own
    header = ("def loop(n_steps, t_start, h, x0, progress, stride, bound, record_every, "
              "params, " + ", ".join(f"{name}={name}" for name in names) + "):\n")
    source = header + unpack + "\n".join(writer.lines) + "\n"
    reusable = set(called or {}) <= {"float_math"}
    function = _LOOPS.get(source) if reusable else None
    if function is None:
        namespace = dict(names)
        exec(compile(source, "<cosim generated loop>", "exec"), namespace)  # our own code
        function = namespace["loop"]
        if reusable:
            if len(_LOOPS) >= LOOP_CACHE_SIZE:
                _LOOPS.pop(next(iter(_LOOPS)))
            _LOOPS[source] = function
    return GeneratedLoop(function, columns, source, tuple(slots))


def _emit_coefficients(writer: Writer, method: TracedMethod, substeps: int) -> dict:
    """The method's step and coefficients, computed once (h is fixed): Symbol -> name."""
    writer.line(f"dt = h / {substeps}")
    return _coefficient_names(writer, method, "dt", lambda name: f"c_{name}")


def _coefficient_names(writer: Writer, method: TracedMethod, step: str,
                       variable: Callable[[str], str]) -> dict:
    """Write the method's coefficients for the step named ``step``, each into
    ``variable(name)`` (a coefficient that is the step itself is not copied): Symbol ->
    name."""
    names: dict = {STEP: step}
    for name, expr in method.coefficients.items():
        text = inline(expr, names)
        if text != step:
            target = variable(name)
            writer.line(f"{target} = {text}")
            text = target
        names[coefficient(name)] = text
    return names


def _emit_block_outputs(writer: Writer, wiring: Wiring, traced: list[TracedBlock | None],
                        i: int, time: str, state: list[str], outputs: dict,
                        called: dict | None = None) -> None:
    """Block i's outputs at ``time`` with ``state``, its inputs from ``outputs`` (updated);
    a called block (traced None) by a call of its ``outputs``."""
    if traced[i] is None:
        _emit_called_outputs(writer, wiring, i, time, state, outputs, called)
        return
    names: dict = {Symbol("time"): time}
    names.update({Symbol("state", (j,)): n for j, n in enumerate(state)})
    names.update(_input_names(wiring, i, outputs))
    roots = [e for port in traced[i].outputs for e in port]
    results = emit(writer, roots, names)
    position = 0
    for p, port in enumerate(traced[i].outputs):
        for e in range(len(port)):
            outputs[(i, p, e)] = results[position]
            position += 1


def _hold_outputs(writer: Writer, i: int, outputs: dict) -> None:
    """Copy block i's outputs into variables of their own, which keep the values between
    its sample instants (an output that is a state variable would follow the state)."""
    for key in [key for key in outputs if key[0] == i]:
        name = f"held{i}_{key[1]}_{key[2]}"
        writer.line(f"{name} = {outputs[key]}")
        outputs[key] = name


def _emit_sampled_step(writer: Writer, wiring: Wiring, traced: list[TracedBlock], i: int,
                       state: list[str], outputs: dict, period: int, substeps: int,
                       h: float) -> None:
    """At block i's sample instants: its state over one sample period, inputs held."""
    block = wiring.blocks[i]
    writer.line(f"if now{i}:")
    writer.indent += 1
    inputs = _input_names(wiring, i, outputs)
    if block.linear_model() is not None:
        new = _emit_zoh(writer, block, state, inputs, period * h)
    else:
        new = _emit_method(writer, traced[i], state, inputs, substeps, RK4_CODE,
                           step=f"({period} * h)")
    writer.line(f"{', '.join(state)}, = {', '.join(new)},")
    writer.indent -= 1


def _emit_system_step(writer: Writer, wiring: Wiring, traced: list[TracedBlock | None],
                      roles: Roles, state: dict, outputs: dict, held: dict, substeps: int,
                      method: TracedMethod, coefficients: dict, called: dict,
                      histories: dict) -> list[str]:
    """``substeps`` steps of the method over the stacked continuous state (the same
    operations as ``ExplicitMethod.step`` over ``_ContinuousSystem.derivatives``; with
    model-exchange FMUs joined, on the event integrator's grid, ``completedIntegratorStep``
    after each step); returns the names of the new state."""
    stacked = [(i, j) for i in roles.integrated for j in range(len(state[i]))]
    if not stacked:
        return []
    continuous = set(roles.continuous)
    # a called block's outputs at a stage only where a continuous block reads them (its
    # own derivatives put it at the stage's time, state and inputs again)
    read = {s.block for j in roles.continuous for s in wiring.sources[j]}

    def derivatives(time: str, stage: list[str], first: bool) -> list[str]:
        names = _per_block(stage, stacked, state)
        if first:
            stage_outputs = outputs         # the communication point's, just computed
        else:
            stage_outputs = dict(held)
            for i in roles.stepped:
                _emit_predicted_outputs(writer, wiring, i, time, histories[i][0],
                                        stage_outputs)
            for i in wiring.schedule:
                if i in continuous and (traced[i] is not None or i in read):
                    _emit_block_outputs(writer, wiring, traced, i, time,
                                        names.get(i, state[i]), stage_outputs, called)
        result = []
        for i in roles.integrated:
            if traced[i] is None:
                result += _emit_called_derivatives(writer, wiring, i, time, names[i],
                                                   stage_outputs, called)
                continue
            local: dict = {Symbol("time"): time}
            local.update({Symbol("state", (e,)): v for e, v in enumerate(names[i])})
            local.update(_input_names(wiring, i, stage_outputs))
            result += emit(writer, traced[i].derivatives, local)
        return result

    joined = [i for i in roles.integrated if wiring.blocks[i].joins_continuous_system]
    completing = [i for i in joined if wiring.blocks[i].needs_completed]
    completed = None
    if joined:                          # the event integrator's steps
        def completed(time: str, new: list[str]) -> None:
            """What the event integrator does after a step without events, for FMUs that
            need completedIntegratorStep: every block at (time, new state) (its
            indicators' evaluation), then completedIntegratorStep."""
            if not completing:
                return
            derivatives(time, new, False)
            names = _per_block(new, stacked, state)
            for i in completing:
                function = f"completed_{i}"
                called[function] = completed_step(wiring.blocks[i], wiring.names[i])
                writer.line(f"{function}({time}, [{', '.join(names[i])}])")
    return _emit_stages(writer, method, coefficients, "dt", substeps,
                        [state[i][j] for i, j in stacked], derivatives, completed)


def completed_step(block, name: str) -> Callable[[float, list[float]], None]:
    """A joined model-exchange FMU's end of a step without events, as the event integrator
    makes it: the FMU at (t, x) (its ``indicators``), then ``step_completed``; an FMU that
    asks for event mode there stops the run (the generated loop handles no events)."""
    def completed(t: float, x: list[float]) -> None:
        block.indicators(t, x)
        if block.step_completed():
            raise fmu_event_refused("generated", name, t)
    return completed


def _emit_stages(writer: Writer, method: TracedMethod, coefficients: dict, dt: str,
                 substeps: int, start: list[str], derivatives,
                 completed: Callable[[str, list[str]], None] | None = None) -> list[str]:
    """``substeps`` steps of ``method`` from the state named ``start``, written from the
    method's traced formulas (the operations of ``ExplicitMethod.step``): for each stage,
    its time and state, then ``derivatives(time, stage state, first)`` (``first``: the
    stage at the start of the only substep, where the communication point's values hold)
    writes the derivatives and returns their names. Returns the new state's names.

    With ``completed`` the steps are the event integrator's (``cosim.solvers.events``):
    each from the end of the one before to t + (j + 1) dt (the last to t + h), its
    coefficients computed for that size, then ``completed(end time, new state)``."""
    n = len(start)
    s = [writer.temp("s") for _ in range(n)]
    writer.line(f"{', '.join(s)}, = {', '.join(start)},")
    loop = substeps > 1
    if completed is not None:
        writer.line("tj = t")
    if loop:
        writer.line(f"for j in range({substeps}):")
        writer.indent += 1
        if completed is None:
            writer.line(f"tj = t + j * {dt}")
    elif completed is None:
        writer.line(f"tj = t + 0 * {dt}")
    if completed is not None:
        writer.line(f"tg = t + h if j == {substeps - 1} else t + (j + 1) * {dt}" if loop
                    else "tg = t + h")
        writer.line("dg = tg - tj")
        coefficients = _coefficient_names(writer, method, "dg", lambda name: f"g_{name}")
    times: dict[str | None, str] = {None: "tj"}
    ks: list[list[str]] = []
    for j, time in enumerate(method.stage_times):
        if time not in times:
            times[time] = f"t_{time}"
            writer.line(f"t_{time} = tj + {coefficients[coefficient(time)]}")
        if method.stage_is_start(j):
            stage = s
        else:
            stage = [writer.temp("a") for _ in range(n)]
            writer.line(f"{', '.join(stage)}, = " + ", ".join(
                inline(method.stage_states[j], _element(coefficients, s, ks, i))
                for i in range(n)) + ",")
        results = derivatives(times[time], stage, j == 0 and not loop)
        k = [writer.temp("k") for _ in range(n)]
        writer.line(f"{', '.join(k)}, = {', '.join(results)},")
        ks.append(k)
    writer.line(f"{', '.join(s)}, = " + ", ".join(
        inline(method.update, _element(coefficients, s, ks, i)) for i in range(n)) + ",")
    if completed is not None:
        completed("tg", s)
        writer.line("tj = tg")
    if loop:
        writer.indent -= 1
    return s


def _per_block(stage: list[str], stacked: list[tuple[int, int]], state: dict) -> dict:
    """The stacked stage state's names, back per block: block -> names."""
    result: dict[int, list[str]] = {}
    for name, (i, _) in zip(stage, stacked):
        result.setdefault(i, []).append(name)
    return result


def _emit_outputs(writer: Writer, wiring: Wiring, traced: list[TracedBlock | None],
                  state: dict, called: dict) -> dict[tuple[int, int, int], str]:
    """Outputs of every block at t, in evaluation order: (block, port, i) -> operand."""
    outputs: dict[tuple[int, int, int], str] = {}
    for i in wiring.schedule:
        _emit_block_outputs(writer, wiring, traced, i, "t", state[i], outputs, called)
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


def _emit_method(writer: Writer, traced: TracedBlock, state: list[str], held: dict,
                 substeps: int, method: TracedMethod, step: str = "h") -> list[str]:
    """``substeps`` steps of ``method`` over one communication step of one block, inputs
    held (the same operations as ``ExplicitMethod.step``); the terms that depend on neither
    state nor time are computed once, before the stages."""
    roots = traced.derivatives
    invariant_names = dict(held)
    varying = depends_on(roots, {"state", "time"})
    invariant = [node for node in nodes_in_order(roots) if node.key not in varying]
    emit(writer, invariant, invariant_names)
    dt = writer.temp("dt")
    writer.line(f"{dt} = {step} / {substeps}")
    names = _coefficient_names(writer, method, dt,       # its own: the system's c_* stay
                               lambda name: writer.temp(f"c_{name}_"))

    def derivatives(time: str, stage: list[str], first: bool) -> list[str]:
        stage_names = dict(invariant_names)
        stage_names[Symbol("time")] = time
        stage_names.update({Symbol("state", (i,)): v for i, v in enumerate(stage)})
        return emit(writer, roots, stage_names)

    return _emit_stages(writer, method, names, dt, substeps, state, derivatives)


def _element(names: dict, state: list[str], ks: list[list[str]], i: int) -> dict:
    """The names of element i's symbols in a method formula."""
    element = dict(names)
    element[STATE] = state[i]
    element.update({stage_derivative(j): k[i] for j, k in enumerate(ks)})
    return element


def _emit_zoh(writer: Writer, block, state: list[str], held: dict, h: float) -> list[str]:
    """x+ = Ad x + Bd u with the zero-order-hold matrices, as ``zoh_stepper`` does it."""
    A, B, _, _ = block.linear_model()
    Ad, Bd = zero_order_hold(A, B, h)
    inputs = [held[Symbol("input", (p, j))] for p, port in enumerate(block.input_ports)
              for j in range(port.size)]
    new = [writer.temp("z") for _ in state]
    for name, ra, rb in zip(new, Ad, Bd):
        terms_a = [f"{literal(v)} * {state[j]}" for j, v in enumerate(ra) if v != 0.0]
        terms_b = [f"{literal(v)} * {inputs[j]}" for j, v in enumerate(rb) if v != 0.0]
        sum_a = " + ".join(["0.0"] + terms_a)
        sum_b = " + ".join(["0.0"] + terms_b)
        writer.line(f"{name} = ({sum_a}) + ({sum_b})")
    return new


def simulate_generated(diagram: Diagram, wiring: Wiring, recorded: list[tuple[int, int, slice]],
                       progress: Progress | None = None) -> RawRun:
    """Run the diagram with a generated loop; raises TracingError if it cannot be made."""
    if any(block.is_hybrid for block in wiring.blocks):
        from cosim.solvers.generated_hybrid import simulate_generated_hybrid
        return simulate_generated_hybrid(diagram, wiring, recorded, progress)
    settings = diagram.settings
    if settings.coupling == "continuous":
        roles = block_roles(diagram, wiring)
        stopped = join_or_stop(diagram, wiring, roles.continuous + roles.stepped, progress)
        if stopped is not None:
            return stopped
        key = ("continuous", repr(roles), repr(recorded), settings.substeps,
               settings.record_every,
               settings.step if any(wiring.blocks[i].state_size for i, _, _ in roles.sampled)
               else None)                        # a sampled state's ZOH depends on h
        generated = _reused(wiring, key, lambda: generate_continuous_loop(
            wiring, roles, recorded, settings.substeps, settings.step, settings.record_every))
    else:
        key = (settings.coupling, repr(recorded), settings.substeps, settings.record_every,
               settings.step)
        generated = _reused(wiring, key, lambda: generate_loop(
            wiring, recorded, settings.substeps, settings.step, settings.record_every))
    x0 = tuple(v for b in wiring.blocks for v in b.initial_state)
    stride = max(1, settings.steps // 100)
    started = clock.perf_counter()
    rows, k, problem, block, states = generated.function(
        settings.steps, settings.t_start, settings.step, x0, progress, stride,
        settings.divergence_bound, settings.record_every, generated.parameters)
    wall = clock.perf_counter() - started
    t = settings.t_start + k * settings.step
    steps = recorded_steps(settings.steps, settings.steps, settings.record_every)[:len(rows)]
    run = RawRun(time=list(settings.t_start + settings.step * steps), records=[],
                 wall_time_s=wall)
    run.signals = split_rows(rows, recorded, wiring)
    if problem == "diverged":
        run.status = "diverged"
        run.error = DivergenceError(divergence_message(states, settings.divergence_bound),
                                    block=wiring.names[block], time=t + settings.step)
    elif isinstance(problem, KeyboardInterrupt):
        run.status, run.error = ended_by(problem, None, t)
    elif problem is not None:
        run.status = "failed"
        run.error = _failure(diagram, wiring, problem, states, k, t)
    if settings.coupling == "continuous" and x0 and problem in (None, "diverged"):
        # the stiffness estimate at the end (or at the start of a run that diverged)
        from cosim.solvers.continuous import warn_if_stiff   # a cycle at import time
        if problem is None:
            warn_if_stiff(diagram, wiring, list(states), t)
        else:
            warn_if_stiff(diagram, wiring, list(x0), settings.t_start)
    run.message = str(run.error) if run.error else ""
    if progress is not None:
        progress(1.0)
    return run


def _reused(wiring: Wiring, key: tuple, generate: Callable[[], GeneratedLoop]
            ) -> GeneratedLoop:
    """The loop generated for this wiring and ``key`` (what the source depends on besides
    the blocks: roles, records, substeps and, where the code holds it, h) if one was made
    already (the error estimate's run at 2h, a repeated ``cosim.run``), else ``generate()``.
    Not for diagrams with FMUs: their loops hold the FMU's calls, made anew each run."""
    if any(b.self_stepping or b.joins_continuous_system for b in wiring.blocks):
        return generate()
    loops = wiring.__dict__.setdefault("_generated_loops", {})
    if key not in loops:
        loops[key] = generate()
    return loops[key]


def join_continuous_system(wiring: Wiring, indices) -> None:
    """Tell the model-exchange FMUs among the blocks ``indices`` that the master integrates
    their states (as the continuous master does); EngineCannotRun for one with a time
    event, which only the interpreted engine's event integrator handles."""
    for i in indices:
        block = wiring.blocks[i]
        if block.joins_continuous_system:
            block.join_continuous_system()
            if getattr(block, "next_event_time", None) is not None:
                raise EngineCannotRun(f"the FMU has a time event at "
                                      f"{block.next_event_time:g} s, which only the "
                                      f"interpreted engine handles", block=wiring.names[i])
        elif block.self_stepping and getattr(block, "called_problem", None) is not None:
            # a model-exchange FMU that found out at initialization that it steps itself
            # (a time event of an FMU without state): not the generated loop's
            raise EngineCannotRun(block.called_problem, block=wiring.names[i])


def join_or_stop(diagram: Diagram, wiring: Wiring, indices,
                 progress: Progress | None) -> RawRun | None:
    """``join_continuous_system``, then None; if an FMU has a time event: raised again for
    the default engine (``run`` starts again on the interpreted one), else the run asked
    for stops before its first point (no rows)."""
    try:
        join_continuous_system(wiring, indices)
    except EngineCannotRun as error:
        if diagram.settings.engine is None:
            raise
        run = RawRun(time=[], records=[])
        run.stopped_by(error, None, time=diagram.settings.t_start)
        return run.finish(clock.perf_counter(), progress)
    return None


def _failure(diagram: Diagram, wiring: Wiring, problem: Exception, states: tuple, k: int,
             t: float) -> SimulationError:
    """What stopped the generated loop in step k, naming the block: the error itself if it
    names one (an FMU's failure does), else found by redoing the step with the blocks' own
    methods (not with called blocks: an FMU cannot redo a step it has taken)."""
    if isinstance(problem, CosimError) and getattr(problem, "block", None) is not None:
        return problem
    if not any(b.self_stepping or b.joins_continuous_system for b in wiring.blocks):
        located = locate_step_failure(diagram, wiring, _unflatten(states, wiring), k)
        if located is not None:
            return located
    return SimulationError(f"{type(problem).__name__}: {problem}", time=t)


def _unflatten(states: tuple, wiring: Wiring) -> list[list[float]]:
    result, start = [], 0
    for block in wiring.blocks:
        result.append(list(states[start:start + block.state_size]))
        start += block.state_size
    return result


def split_rows(rows: list[tuple], recorded, wiring: Wiring) -> list[np.ndarray]:
    """The recorded rows as one array per recorded signal."""
    sizes = [len(range(*e.indices(wiring.blocks[b].output_ports[p].size)))
             for b, p, e in recorded]
    table = np.array(rows, dtype=float).reshape(len(rows), sum(sizes))
    arrays, start = [], 0
    for size in sizes:
        arrays.append(table[:, start:start + size])
        start += size
    return arrays


@dataclass
class GeneratedRightHandSide:
    """The diagram's equations as two generated functions of (t, X), X the stacked state
    (blocks in diagram order): ``derivatives`` -> dX/dt and ``outputs`` -> the recorded
    values, for the monolithic solver."""

    derivatives: Callable
    outputs: Callable
    columns: list[tuple[int, int, int]]
    source: str


def generate_right_hand_side(wiring: Wiring, recorded: list[tuple[int, int, slice]]
                             ) -> GeneratedRightHandSide:
    """Write f(t, X) and the outputs at (t, X) from the traced equations, with the same
    operations as the interpreted evaluation; raises TracingError if a block cannot be."""
    traced = [trace_block(b, parameters_as_symbols=False) for b in wiring.blocks]
    blocks = wiring.blocks
    state = {i: [f"x{i}_{j}" for j in range(b.state_size)] for i, b in enumerate(blocks)}
    all_states = [n for i in range(len(blocks)) for n in state[i]]
    unpack = f"    {', '.join(all_states)}, = X.tolist()\n" if all_states else ""
    columns = [(b, p, e) for b, p, elements in recorded
               for e in range(*elements.indices(blocks[b].output_ports[p].size))]
    sources = {}
    for function in ("derivatives", "outputs"):
        writer = Writer()
        outputs: dict = {}
        for i in wiring.schedule:
            _emit_block_outputs(writer, wiring, traced, i, "t", state[i], outputs)
        if function == "derivatives":
            values = []
            for i in wiring.stateful:
                local: dict = {Symbol("time"): "t"}
                local.update({Symbol("state", (e,)): v for e, v in enumerate(state[i])})
                local.update(_input_names(wiring, i, outputs))
                values += emit(writer, traced[i].derivatives, local)
        else:
            values = [outputs[c] for c in columns]
        writer.line(f"return ({', '.join(values)}{',' if len(values) == 1 else ''})")
        sources[function] = (f"def {function}(t, X, "
                             + ", ".join(f"{name}={name}" for name in RUNTIME) + "):\n"
                             + unpack + "\n".join(writer.lines) + "\n")
    namespace = dict(RUNTIME)
    source = "\n".join(sources.values())
    exec(compile(source, "<cosim generated right-hand side>", "exec"), namespace)
    return GeneratedRightHandSide(namespace["derivatives"], namespace["outputs"], columns,
                                  source)
