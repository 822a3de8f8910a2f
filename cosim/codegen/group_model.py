"""A group of blocks as one model: the equations an exported FMU (or compiled run) computes.

``group_model(wiring, indices, step, substeps)`` traces the blocks of the group, wires
their inputs (from a block of the group, or from outside: an external input), and
composes everything into expressions over group-level symbols:

    Symbol("time")    time t (s)
    Symbol("p", (k,)) the k-th exposed parameter
    Symbol("x", (k,)) the k-th state of the group (block states concatenated)
    Symbol("u", (k,)) the k-th external input element

``output_exprs`` are every output element of every block of the group (internal wiring
substituted, so the evaluation order is implicit in the expressions); ``derivative_exprs``
the state derivatives (for Model Exchange). ``steppers`` say how the master advances each
stateful block over one communication step: ``zoh`` (linear blocks, exact) or ``rk4``
(``substeps`` classic RK4 steps on the block's own derivatives, in the block-local
symbols ``xb`` (i,) and ``ub`` (i,) for its state and its held inputs), with the block's
inputs at the start of the step as group-level expressions (Jacobi coupling).
A group with hybrid blocks also has ``hybrid`` (``cosim.codegen.hybrid_group``): its
discrete states ``Symbol("d", (k,))``, updates, zero crossings and resets.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from cosim.codegen.hybrid_group import (
    HeldOutputs,
    HybridGroup,
    compose_hybrid,
    discrete_mapping,
    discrete_offsets,
    hybrid_expressions,
)
from cosim.codegen.hybrid_tracing import trace_equations
from cosim.codegen.symbolic import (
    Expr,
    Symbol,
    constant,
    substitute,
    symbol,
    symbols_in,
    tunable_parameters,
)
from cosim.core.errors import ExportError, TracingError
from cosim.core.methods import RK4


@dataclass
class ParamSlot:
    """One exposed scalar parameter: ``<block>.<param>`` or ``<block>.<param>[i]``."""

    name: str
    block: str
    param: str
    index: int | None
    value: float
    unit: str = ""
    doc: str = ""
    fixed: bool = False        # only sets an initial state: cannot change after init
    derived: Any = None        # a derived slot's expression of the others (``Symbol("p")``)


@dataclass
class PortSlot:
    """One scalar element of a port: ``<block>.<port>[i]``."""

    name: str
    block: str
    port: str
    index: int
    unit: str = ""


@dataclass
class Stepper:
    """How one stateful block is advanced over a communication step."""

    block: str
    method: str                      # a method of cosim.core.methods ("rk4"), or "zoh"
    offset: int                      # first index of its state in the group state
    size: int
    input_exprs: list[Expr]          # its inputs (concatenated) at the start of the step
    derivatives: list[Expr]          # block-local: Symbols time, p, xb, ub
    A: np.ndarray | None = None      # zoh only: the block's linear model
    B: np.ndarray | None = None


@dataclass
class GroupModel:
    """What one exported model computes; see the module docstring."""

    names: list[str]
    params: list[ParamSlot]
    inputs: list[PortSlot]
    outputs: list[PortSlot]
    states: list[PortSlot]
    state_start: list[Expr]          # initial state, over Symbols p
    output_exprs: list[Expr]
    derivative_exprs: list[Expr]
    steppers: list[Stepper]
    step: float
    substeps: int
    description: str = ""
    frozen: list[str] = field(default_factory=list)   # parameters folded in as numbers
    #: how model_step advances the group: "jacobi" (each block on its own, its inputs held:
    #: RK4 or exact ZOH) or "continuous" (the group's whole state by the method, the
    #: outputs inside the group re-evaluated at every stage; external inputs held)
    coupling: str = "jacobi"
    method: str = RK4.name
    #: discrete states, updates, zero crossings and resets (``cosim.codegen.hybrid_group``;
    #: expressions also over Symbol("d", (k,))); None for a group without hybrid blocks
    hybrid: HybridGroup | None = None


def group_model(wiring, indices: Sequence[int], step: float, substeps: int) -> GroupModel:
    """The group of blocks ``indices`` (into ``wiring.blocks``) as one model.

    Raises ExportError naming every block whose equations cannot be generated.
    """
    wanted = set(indices)
    members = list(dict.fromkeys(i for i in wiring.schedule if i in wanted))
    member_set = set(members)
    for loop in wiring.loops:
        if set(loop.blocks) <= member_set:
            raise ExportError(f"cannot export: the group contains the algebraic "
                              f"{loop.description}, which an exported model does not solve "
                              f"(export a group that leaves out a block of the loop)")
    traced, failures = {}, []
    for i in members:
        try:
            traced[i] = trace_equations(wiring.blocks[i])
        except NotImplementedError:
            failures.append(f"'{wiring.names[i]}' ({wiring.blocks[i].type_name}): "
                            f"no equations to generate")
        except TracingError as error:
            failures.append(error.message)
    if failures:
        raise ExportError("cannot export: " + "; ".join(failures))
    return _Composer(wiring, members, traced, step, substeps).build()


class _Composer:
    """Builds a GroupModel: slots first, then the composed expressions."""

    def __init__(self, wiring, members, traced, step, substeps):
        self.wiring, self.members, self.traced = wiring, members, traced
        self.step, self.substeps = step, substeps
        # block idx -> {block-local parameter Symbol -> group Expr}
        self.param_map: dict[int, dict[Symbol, Expr]] = {}
        self.params: list[ParamSlot] = []
        self.frozen: list[str] = []
        self.state_offset: dict[int, int] = {}
        self.external: dict[tuple, int] = {}       # (block idx, port idx) -> first u index
        self.outputs_memo: dict[tuple, list[Expr]] = {}
        self.visiting: set = set()
        self.memo: dict = {}
        self.d_offset = discrete_offsets(wiring, members)
        # a discrete block's (one with update) outputs are held between its instants: the
        # rest of the group reads them as Symbol("yh", (k,)) from this offset
        self.held_offset: dict[int, int] = {}
        held = 0
        for i in members:
            if wiring.blocks[i].has_update:
                self.held_offset[i] = held
                held += sum(p.size for p in wiring.blocks[i].output_ports)

    def build(self) -> GroupModel:
        starts = self._parameters()
        states = self._states()
        inputs = self._inputs()
        outputs, output_exprs = [], []
        for i in self.members:
            block = self.wiring.blocks[i]
            for port_index, port in enumerate(block.output_ports):
                exprs = self._output(i, port_index)
                for e, expr in enumerate(exprs):
                    outputs.append(PortSlot(f"{block.name}.{port.name}[{e}]", block.name,
                                            port.name, e, port.unit))
                    output_exprs.append(expr)
        steppers = [self._stepper(i) for i in self.members if self.wiring.blocks[i].state_size]
        derivative_exprs = []
        for s in steppers:
            mapping = {Symbol("xb", (k,)): symbol("x", s.offset + k) for k in range(s.size)}
            mapping.update({Symbol("ub", (k,)): e for k, e in enumerate(s.input_exprs)})
            derivative_exprs += [substitute(d, mapping, {}) for d in s.derivatives]
        names = [self.wiring.names[i] for i in self.members]
        hybrid = compose_hybrid(self.wiring, self.members, self.traced, self.d_offset,
                                self.state_offset, self._local)
        if hybrid is not None:
            hybrid.held = [HeldOutputs(self.wiring.names[i], offset,
                                       [e for p in range(len(self.wiring.blocks[i].output_ports))
                                        for e in self._composed_output(i, p)])
                           for i, offset in self.held_offset.items()]
        return GroupModel(names=names, params=self.params, inputs=inputs, outputs=outputs,
                          states=states, state_start=starts, output_exprs=output_exprs,
                          derivative_exprs=derivative_exprs, steppers=steppers,
                          step=self.step, substeps=self.substeps, frozen=self.frozen,
                          hybrid=hybrid,
                          # the hybrid master integrates the group's state as one system
                          coupling="continuous" if hybrid is not None else "jacobi")

    # -- slots ----------------------------------------------------------------------------
    def _parameters(self) -> list[Expr]:
        """Expose parameters used by the equations or the initial state; initial state.

        Folded in as numbers (listed in ``frozen``): parameters that set the initial state
        other than one for one, and those a linear block's equations use (its zero-order
        hold is computed at export from their values)."""
        starts: list[Expr] = []
        for i in self.members:
            block, traced = self.wiring.blocks[i], self.traced[i]
            used = _symbols_of(traced.outputs,
                               list(traced.derivatives) + hybrid_expressions(traced))
            state_params, nontrivial = initial_state_parameters(block)
            # a linear block is stepped by ZOH matrices computed once, from today's values:
            # a parameter its equations use cannot be tuned later, so it is folded in
            linear = block.linear_model() is not None
            for name, value in traced.parameters.items():
                spec = block.param_spec(name)
                elements = value if isinstance(value, list) else [value]
                for e, v in enumerate(elements):
                    sym = Symbol("param", (name, e) if isinstance(value, list) else (name,))
                    label = f"{block.name}.{name}" + (f"[{e}]" if isinstance(value, list) else "")
                    in_state = (name, e) in state_params.values()
                    if name in nontrivial or (linear and sym in used):
                        self.frozen.append(label)
                        self.param_map.setdefault(i, {})[sym] = constant(v)
                        continue
                    if sym not in used and not in_state:
                        continue
                    self.param_map.setdefault(i, {})[sym] = symbol("p", len(self.params))
                    self.params.append(ParamSlot(label, block.name, name,
                                                 e if isinstance(value, list) else None,
                                                 float(v), spec.unit, spec.doc,
                                                 fixed=in_state and sym not in used))
            for k, x0 in enumerate(block.initial_state):
                source = state_params.get(k)
                if source is None:
                    starts.append(constant(x0))
                else:
                    name, e = source
                    value = traced.parameters[name]
                    sym = Symbol("param", (name, e) if isinstance(value, list) else (name,))
                    starts.append(self.param_map[i][sym])
        return starts

    def _states(self) -> list[PortSlot]:
        states, offset = [], 0
        for i in self.members:
            block = self.wiring.blocks[i]
            self.state_offset[i] = offset
            for k in range(block.state_size):
                states.append(PortSlot(f"{block.name}.state[{k}]", block.name, "state", k))
            offset += block.state_size
        return states

    def _inputs(self) -> list[PortSlot]:
        inputs, member_set = [], set(self.members)
        for i in self.members:
            block = self.wiring.blocks[i]
            for port_index, port in enumerate(block.input_ports):
                if self.wiring.sources[i][port_index].block in member_set:
                    continue
                self.external[(i, port_index)] = len(inputs)
                inputs += [PortSlot(f"{block.name}.{port.name}[{e}]", block.name, port.name, e,
                                    port.unit) for e in range(port.size)]
        return inputs

    # -- composition ----------------------------------------------------------------------
    def _input_expr(self, i: int, port_index: int) -> list[Expr]:
        """Group-level expressions of input port ``port_index`` of block ``i``."""
        size = self.wiring.blocks[i].input_ports[port_index].size
        first = self.external.get((i, port_index))
        if first is not None:
            return [symbol("u", first + e) for e in range(size)]
        source = self.wiring.sources[i][port_index]
        return self._output(source.block, source.port)[source.elements]

    def _block_mapping(self, i: int) -> dict[Symbol, Expr]:
        """Block-local parameter symbols -> group-level (numbers for frozen ones)."""
        return dict(self.param_map.get(i, {}))

    def _output(self, i: int, port_index: int) -> list[Expr]:
        """Group-level expressions of an output port; a discrete block's are held (yh)."""
        if i in self.held_offset:
            ports = self.wiring.blocks[i].output_ports
            first = self.held_offset[i] + sum(p.size for p in ports[:port_index])
            return [symbol("yh", first + e) for e in range(ports[port_index].size)]
        return self._composed_output(i, port_index)

    def _composed_output(self, i: int, port_index: int) -> list[Expr]:
        """An output port composed from the block's equations (its inputs substituted)."""
        key = (i, port_index)
        if key in self.outputs_memo:
            return self.outputs_memo[key]
        if key in self.visiting:
            raise ExportError(f"block '{self.wiring.names[i]}': an output uses an input it "
                              f"does not declare as fed through (a hidden algebraic loop)")
        self.visiting.add(key)
        block = self.wiring.blocks[i]
        mapping = self._block_mapping(i)
        exprs = self.traced[i].outputs[port_index]
        for port, _ in _input_ports_used(exprs):
            for e, value in enumerate(self._input_expr(i, port)):
                mapping[Symbol("input", (port, e))] = value
        mapping.update({Symbol("state", (k,)): symbol("x", self.state_offset[i] + k)
                        for k in range(block.state_size)})
        mapping.update(discrete_mapping(block, self.d_offset[i]))
        result = [substitute(e, mapping, {}) for e in exprs]
        self.visiting.discard(key)
        self.outputs_memo[key] = result
        return result

    def _stepper(self, i: int) -> Stepper:
        block = self.wiring.blocks[i]
        input_exprs, local = [], self._block_mapping(i)
        for port_index, port in enumerate(block.input_ports):
            for e, expr in enumerate(self._input_expr(i, port_index)):
                local[Symbol("input", (port_index, e))] = symbol("ub", len(input_exprs))
                input_exprs.append(expr)
        local.update({Symbol("state", (k,)): symbol("xb", k) for k in range(block.state_size)})
        local.update(discrete_mapping(block, self.d_offset[i]))
        derivatives = [substitute(d, local, {}) for d in self.traced[i].derivatives]
        model = block.linear_model()
        stepper = Stepper(block.name, RK4.name if model is None else "zoh", self.state_offset[i],
                          block.state_size, input_exprs, derivatives)
        if model is not None:
            stepper.A = np.asarray(model[0], dtype=float)
            stepper.B = np.asarray(model[1], dtype=float).reshape(block.state_size, -1)
        return stepper


    def _local(self, i: int, exprs: list[Expr]) -> list[Expr]:
        """Block i's expressions over the group's symbols (its parameters, states, inputs
        and discrete state), for its hybrid part."""
        block, mapping = self.wiring.blocks[i], self._block_mapping(i)
        for port, _ in _input_ports_used(exprs):
            for e, value in enumerate(self._input_expr(i, port)):
                mapping[Symbol("input", (port, e))] = value
        mapping.update({Symbol("state", (k,)): symbol("x", self.state_offset[i] + k)
                        for k in range(block.state_size)})
        mapping.update(discrete_mapping(block, self.d_offset[i]))
        return [substitute(e, mapping, {}) for e in exprs]


def _symbols_of(outputs: list[list[Expr]], derivatives: list[Expr]) -> set[Symbol]:
    """Every Symbol under the given expressions."""
    return symbols_in([e for port in outputs for e in port] + list(derivatives))


def _input_ports_used(exprs: list[Expr]) -> list[tuple[int, int]]:
    """(port, element) of every input Symbol under ``exprs``, sorted."""
    return sorted({s.index for s in _symbols_of([exprs], []) if s.kind == "input"})


def initial_state_parameters(block) -> tuple[dict[int, tuple[str, int]], set[str]]:
    """Which tunable parameter element each initial-state element equals, found by probing.

    Rebuilds the block with one parameter element changed at a time: a state element that
    takes exactly the probe value comes from that element. Returns {state index: (param,
    element)} and the names of parameters that change the initial state in any other way
    (those cannot be exposed faithfully and are folded in as numbers).
    """
    if not block.state_size:
        return {}, set()
    found: dict[int, tuple[str, int]] = {}
    nontrivial: set[str] = set()
    values = block.parameter_values()
    for name, value in tunable_parameters(block).items():
        elements = value if isinstance(value, list) else [value]
        for e, v in enumerate(elements):
            probe = v * 1.25 + 0.3125 if v else 0.7109375
            changed = list(elements)
            changed[e] = probe
            try:
                other = type(block)(block.name, **{**values, name: changed if
                                                   isinstance(value, list) else probe})
            except Exception:   # a probe outside the valid range: leave the element alone
                continue
            for k, (a, b) in enumerate(zip(block.initial_state, other.initial_state)):
                if b == probe and a == v:
                    found[k] = (name, e)
                elif a != b:
                    nontrivial.add(name)
    return found, nontrivial
