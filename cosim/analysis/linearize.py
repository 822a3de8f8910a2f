"""Numerical linearisation of a block, a group of blocks or the closed loop.

About an operating point (time, states, inputs) the equations of the chosen blocks are
differentiated by central differences on ``outputs`` / ``derivatives`` (evaluated with
``FLOAT_MATH``, the master's namespace), giving a python-control ``StateSpace``:

    dx = A dx + B du,   dy = C dx + D du

* a block alone: states are its state, inputs all its input ports, outputs all its outputs;
* a group (``blocks=[...]``): states are the stacked states of the group's blocks, inputs
  the input ports fed from outside the group, outputs every output of the group (or
  ``outputs=[...]``); connections inside the group are evaluated in the schedule order;
* the whole diagram (``blocks=None``): the closed loop, no inputs; ``cut=["actuator.u"]``
  opens it at input ports, which become inputs, with the signals that fed them as outputs.

``frozen`` blocks keep their state at the operating point (it is not a state of the
model). Sources are evaluated at the operating point's time: a linearisation is at a
frozen time. Signal names are ``block/port[i]`` (python-control does not allow dots).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

import control
import numpy as np

from cosim.core.block import Block
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DiagramError, LinearizationError
from cosim.core.mathops import FLOAT_MATH
from cosim.core.signals import parse_signal

#: relative step of the central differences: eps**(1/3) balances truncation and rounding
RELATIVE_STEP = float(np.finfo(float).eps) ** (1.0 / 3.0)




@dataclass
class OperatingPoint:
    """Where to linearise: time (s), states by block name, inputs by ``block.port``.

    Missing states default to the block's initial state; missing inputs are what the
    diagram's wiring delivers at (t, states).
    """

    t: float = 0.0
    states: dict[str, list[float]] = field(default_factory=dict)
    inputs: dict[str, list[float]] = field(default_factory=dict)


def central_jacobian(function: Callable[[np.ndarray], np.ndarray], z0: np.ndarray,
                     steps: np.ndarray | None = None) -> np.ndarray:
    """d function / d z at z0 by central differences, step RELATIVE_STEP * max(1, |z|)."""
    z0 = np.asarray(z0, dtype=float)
    if steps is None:
        steps = RELATIVE_STEP * np.maximum(1.0, np.abs(z0))
    f0 = np.asarray(function(z0), dtype=float)
    jacobian = np.zeros((f0.size, z0.size))
    for j in range(z0.size):
        z_plus, z_minus = z0.copy(), z0.copy()
        z_plus[j] += steps[j]
        z_minus[j] -= steps[j]
        difference = np.asarray(function(z_plus)) - np.asarray(function(z_minus))
        jacobian[:, j] = difference / (z_plus[j] - z_minus[j])
    return jacobian


def _labels(name: str, ports) -> list[str]:
    return [f"{name}/{p.name}[{i}]" for p in ports for i in range(p.size)]


def _split(vector: Sequence[float], sizes: Iterable[int]) -> list[list[float]]:
    parts, start = [], 0
    for size in sizes:
        parts.append([float(v) for v in vector[start:start + size]])
        start += size
    return parts


def linearize_block(block: Block, t: float, x: Sequence[float],
                    u: Sequence[Sequence[float]]) -> control.StateSpace:
    """One block's linearisation at (t, x, u); u one list per input port."""
    n_x = block.state_size
    sizes = [p.size for p in block.input_ports]
    if len(x) != n_x:
        raise LinearizationError(f"block '{block.name}': state must have {n_x} element(s), "
                                 f"got {len(x)}")
    if [len(v) for v in u] != sizes:
        raise LinearizationError(f"block '{block.name}': inputs must have sizes {sizes}, "
                                 f"got {[len(v) for v in u]}")
    m = FLOAT_MATH

    def evaluate(z: np.ndarray) -> np.ndarray:
        xs, us = list(map(float, z[:n_x])), _split(z[n_x:], sizes)
        y = [v for port in block.outputs(m, t, xs, us) for v in port]
        dx = list(block.derivatives(m, t, xs, us)) if n_x else []
        return np.array(dx + y, dtype=float)

    z0 = np.array(list(x) + [v for port in u for v in port], dtype=float)
    J = central_jacobian(evaluate, z0)
    return control.ss(J[:n_x, :n_x], J[:n_x, n_x:], J[n_x:, :n_x], J[n_x:, n_x:],
                      states=[f"{block.name}/x[{i}]" for i in range(n_x)],
                      inputs=_labels(block.name, block.input_ports),
                      outputs=_labels(block.name, block.output_ports))


@dataclass
class _Channel:
    """An input port of the model: which block and port, and its operating value."""

    block: int
    port: int
    value: list[float]


class GroupModel:
    """The equations of a group of blocks as one function of (states, external inputs)."""

    def __init__(self, diagram: Diagram, point: OperatingPoint, blocks: Sequence[str] | None,
                 frozen: Sequence[str] = (), cut: Sequence[str] = (),
                 outputs: Sequence[str] | None = None):
        self.wiring: Wiring = diagram.check()
        if self.wiring.loops:
            raise LinearizationError(
                f"the diagram has the algebraic {self.wiring.loops[0].description}, and "
                f"linearisation does not solve algebraic loops yet (it evaluates the "
                f"diagram's outputs once, in order)")
        self.point = point
        names = self.wiring.names
        self.group = self._names(diagram, names if blocks is None else blocks, "block")
        frozen_set = set(self._names(diagram, frozen, "frozen block"))
        self.cut = [_parse_input(diagram, c) for c in cut]
        self.states_full = self._states(diagram)
        self.base_values = self._evaluate_all()
        index = {n: i for i, n in enumerate(names)}
        members = {index[n] for n in self.group}
        self.schedule = [i for i in self.wiring.schedule if i in members]
        self.free = [i for i in sorted(members) if self.wiring.blocks[i].state_size
                     and names[i] not in frozen_set]
        self.channels = self._channels(members, index)
        self.output_refs = self._outputs(diagram, outputs, members, index)

    # -- set-up ---------------------------------------------------------------------
    @staticmethod
    def _names(diagram: Diagram, wanted: Iterable[str], what: str) -> list[str]:
        wanted = list(wanted)
        for name in wanted:
            if name not in diagram.blocks:
                raise DiagramError(f"unknown {what} '{name}' (blocks: {', '.join(diagram.blocks)})")
        return list(dict.fromkeys(wanted))

    def _states(self, diagram: Diagram) -> list[list[float]]:
        states = []
        for name in self.point.states:
            if name not in diagram.blocks:
                raise DiagramError(f"operating point: unknown block '{name}'")
        for name, block in zip(self.wiring.names, self.wiring.blocks):
            x = self.point.states.get(name, block.initial_state)
            if len(x) != block.state_size:
                raise LinearizationError(f"operating point: block '{name}' has "
                                         f"{block.state_size} state(s), got {len(x)}")
            states.append([float(v) for v in x])
        return states

    def _evaluate_all(self) -> list[list[list[float]]]:
        """Every block's outputs at the operating point, with the diagram's own wiring."""
        blocks = self.wiring.blocks
        values = [[[0.0] * p.size for p in b.output_ports] for b in blocks]
        for i in self.wiring.schedule:
            u = [values[s.block][s.port][s.elements] for s in self.wiring.sources[i]]
            values[i] = blocks[i].outputs(FLOAT_MATH, self.point.t, self.states_full[i], u)
        return values

    def _channels(self, members: set[int], index: dict[str, int]) -> list[_Channel]:
        cut = {(index[b], p) for b, p in self.cut}
        channels = []
        for i in sorted(members):
            block = self.wiring.blocks[i]
            for slot, port in enumerate(block.input_ports):
                source = self.wiring.sources[i][slot]
                if source.block in members and (i, slot) not in cut:
                    continue
                key = f"{self.wiring.names[i]}.{port.name}"
                value = self.point.inputs.get(
                    key, self.base_values[source.block][source.port][source.elements])
                if len(value) != port.size:
                    raise LinearizationError(f"operating point: input {key} has {port.size} "
                                             f"element(s), got {len(value)}")
                channels.append(_Channel(i, slot, [float(v) for v in value]))
        for key in self.point.inputs:
            ref = parse_signal(key)
            i = index.get(ref.block)
            slot = self.wiring.blocks[i].input_index(ref.port) if i is not None else None
            if not any(c.block == i and c.port == slot for c in channels):
                raise LinearizationError(f"operating point: input {key} is not an input of "
                                         f"the model (its inputs: {self._channel_names(channels)})")
        return channels

    def _channel_names(self, channels: Sequence[_Channel]) -> str:
        return ", ".join(f"{self.wiring.names[c.block]}."
                         f"{self.wiring.blocks[c.block].input_ports[c.port].name}"
                         for c in channels) or "none"

    def _outputs(self, diagram: Diagram, outputs: Sequence[str] | None, members: set[int],
                 index: dict[str, int]) -> list[tuple[int, int, slice]]:
        from cosim.core.diagram import resolve_output

        if outputs is None:
            if self.cut:
                return [(s.block, s.port, s.elements) for s in
                        (self.wiring.sources[index[b]][p] for b, p in self.cut)]
            return [(i, k, slice(None)) for i in sorted(members)
                    for k in range(len(self.wiring.blocks[i].output_ports))]
        refs = []
        for text in outputs:
            block, port, elements = resolve_output(diagram, text)
            if index[block] not in members:
                raise LinearizationError(f"output {text}: block '{block}' is not in the group")
            refs.append((index[block], self.wiring.blocks[index[block]].output_index(port),
                         elements))
        return refs

    # -- the function ---------------------------------------------------------------
    @property
    def x0(self) -> np.ndarray:
        return np.array([v for i in self.free for v in self.states_full[i]], dtype=float)

    @property
    def u0(self) -> np.ndarray:
        return np.array([v for c in self.channels for v in c.value], dtype=float)

    def evaluate(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dx, y) of the group at states x and external inputs u."""
        blocks, t, m = self.wiring.blocks, self.point.t, FLOAT_MATH
        states = list(self.states_full)
        for i, part in zip(self.free, _split(x, [blocks[i].state_size for i in self.free])):
            states[i] = part
        external = {}
        for c, part in zip(self.channels, _split(u, [self._size(c) for c in self.channels])):
            external[(c.block, c.port)] = part
        values = [list(v) for v in self.base_values]

        def inputs_of(i: int) -> list:
            return [external[(i, slot)] if (i, slot) in external
                    else values[s.block][s.port][s.elements]
                    for slot, s in enumerate(self.wiring.sources[i])]

        for i in self.schedule:
            values[i] = blocks[i].outputs(m, t, states[i], inputs_of(i))
        # derivatives see the inputs after every output is evaluated (a block without
        # feedthrough may be evaluated before the blocks that feed it)
        dx = [v for i in self.free for v in blocks[i].derivatives(m, t, states[i], inputs_of(i))]
        y = [v for b, p, e in self.output_refs for v in values[b][p][e]]
        return np.array(dx, dtype=float), np.array(y, dtype=float)

    def _size(self, channel: _Channel) -> int:
        return self.wiring.blocks[channel.block].input_ports[channel.port].size

    def labels(self) -> tuple[list[str], list[str], list[str]]:
        names, blocks = self.wiring.names, self.wiring.blocks
        states = [f"{names[i]}/x[{k}]" for i in self.free for k in range(blocks[i].state_size)]
        inputs = [f"{names[c.block]}/{blocks[c.block].input_ports[c.port].name}[{k}]"
                  for c in self.channels for k in range(self._size(c))]
        outputs = []
        for b, p, e in self.output_refs:
            port = blocks[b].output_ports[p]
            outputs += [f"{names[b]}/{port.name}[{k}]" for k in range(port.size)[e]]
        return states, inputs, outputs

    def state_space(self) -> control.StateSpace:
        """The linearisation (A, B, C, D) by central differences."""
        x0, u0 = self.x0, self.u0
        n_x = x0.size

        def stacked(z: np.ndarray) -> np.ndarray:
            dx, y = self.evaluate(z[:n_x], z[n_x:])
            return np.concatenate([dx, y])

        J = central_jacobian(stacked, np.concatenate([x0, u0]))
        states, inputs, outputs = self.labels()
        n_y = len(outputs)
        J = J.reshape(n_x + n_y, n_x + u0.size)
        return control.ss(J[:n_x, :n_x], J[:n_x, n_x:], J[n_x:, :n_x], J[n_x:, n_x:],
                          states=states, inputs=inputs, outputs=outputs)


def _parse_input(diagram: Diagram, text: str) -> tuple[str, int]:
    ref = parse_signal(text)
    if ref.block not in diagram.blocks:
        raise DiagramError(f"cut {text}: unknown block '{ref.block}'")
    slot = diagram.blocks[ref.block].input_index(ref.port)
    if slot is None or ref.is_slice:
        ports = ", ".join(p.name for p in diagram.blocks[ref.block].input_ports) or "none"
        raise DiagramError(f"cut {text}: expected a whole input port of '{ref.block}' "
                           f"(its inputs: {ports})")
    return ref.block, slot


def linearize(diagram: Diagram, blocks: Sequence[str] | None = None, *,
              point: OperatingPoint | None = None, frozen: Sequence[str] = (),
              cut: Sequence[str] = (), outputs: Sequence[str] | None = None
              ) -> control.StateSpace:
    """Linearise ``blocks`` of ``diagram`` (all of it if None) about ``point``.

    ``frozen`` blocks keep their operating-point state; ``cut`` opens input ports of the
    group (they become model inputs); ``outputs`` picks signals (default: see module doc).
    """
    model = GroupModel(diagram, point or OperatingPoint(t=diagram.settings.t_start),
                       blocks, frozen, cut, outputs)
    return model.state_space()


def operating_point_at(diagram: Diagram, t: float) -> OperatingPoint:
    """The states of every block after running ``diagram`` from t_start to ``t`` (s).

    Runs ``cosim.run`` with ``simulation.t_end = t`` (interpreted loop) and reads each
    block's state at the last communication point (the time is rounded to the grid).
    """
    from cosim.solvers.run import run

    settings = diagram.settings
    if t < settings.t_start:
        raise LinearizationError(f"--at {t:g}: before the start time {settings.t_start:g} s")
    if t - settings.t_start < 0.5 * settings.step:
        return OperatingPoint(t=settings.t_start, states={
            name: list(b.initial_state) for name, b in diagram.blocks.items()})
    # the generated and compiled engines never call the blocks' methods: interpreted
    changes = {"t_end": float(t), "error_estimate": "none",
               "engine": None if settings.solver == "monolithic" else "interpreted"}
    copy = dataclasses.replace(diagram, settings=dataclasses.replace(settings, **changes))
    seen: dict[str, tuple[float, list[float]]] = {}
    own = {name: b.__dict__.get("outputs") for name, b in diagram.blocks.items()}
    for name, block in diagram.blocks.items():
        block.outputs = _recording(block.outputs, name, seen)  # type: ignore[method-assign]
    try:
        results = run(copy)
    finally:
        for name, block in diagram.blocks.items():
            if own[name] is None:
                block.__dict__.pop("outputs", None)     # an ME FMU drops it at its stop
            else:
                block.outputs = own[name]
    if results.status != "ok":
        raise LinearizationError(f"the run to t = {t:g} s did not finish: "
                                 f"{results.summary.get('message', results.status)}")
    t_reached = float(results.time[-1])
    _check_fmu_states(diagram, seen, t_reached)
    states = {name: list(seen[name][1]) for name in diagram.blocks if name in seen}
    return OperatingPoint(t=t_reached, states=states)


def _check_fmu_states(diagram: Diagram, seen: dict, t: float) -> None:
    """A LinearizationError for a model-exchange FMU whose states the run did not record
    (its own fast stage calls replace the recording ``outputs``, or it stepped itself):
    taking its initial state at t would be silently wrong."""
    from cosim.fmi.importer.model_exchange import ModelExchangeFmu

    for name, block in diagram.blocks.items():
        if isinstance(block, ModelExchangeFmu) and block.fmu.state_count() and (
                name not in seen or len(seen[name][1]) != block.fmu.state_count()):
            raise LinearizationError(f"block '{name}' (a model-exchange FMU): the run to "
                                     f"t = {t:g} s does not record its states; linearise "
                                     f"it at t_start")


def _recording(outputs, name: str, seen: dict) -> Callable:
    """``outputs`` that also remembers the (t, x) of its latest call."""
    def recorded(m, t, x, u, *d):             # d: a hybrid block's discrete state
        if m is FLOAT_MATH:
            seen[name] = (t, [float(v) for v in x])
        return outputs(m, t, x, u, *d)
    return recorded
