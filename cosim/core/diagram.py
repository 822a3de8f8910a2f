"""A diagram: blocks, the connections between their ports, and how to run it.

``Diagram.check()`` validates the wiring (names, sizes, every input fed exactly once, no
algebraic loop unless ``simulation.algebraic_loops`` is ``solve``) and returns the ``Wiring`` every solver runs from: the evaluation order
and, for each input port, where its value comes from. Errors name the connection's line
when the diagram came from a file.
"""
from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

from cosim.core.block import Block, Port
from cosim.core.block_options import BlockOptions, block_kind, check_options
from cosim.core.errors import CosimError, DiagramError, ParameterError
from cosim.core.graph import (
    LoopGroup,
    check_no_algebraic_loop,
    dependency_graph,
    evaluation_order,
    loop_groups,
)
from cosim.core.settings import SimulationSettings
from cosim.core.signals import SignalRef, parse_signal
from cosim.core.units import check_connection

#: what a block may be called: the first part of a signal name (``block.port[0]``)
BLOCK_NAME = re.compile(r"[A-Za-z_][\w-]*")
#: the name of a block inside subsystems: the path of names (``loop.ctrl.pid``), made by
#: the loader when it flattens a subsystem (Diagram.add takes BLOCK_NAME only)
BLOCK_PATH = re.compile(r"[A-Za-z_][\w-]*(?:\.[A-Za-z_][\w-]*)*")


NO_OPTIONS = BlockOptions()


@dataclass(frozen=True)
class Connection:
    """An output (or a slice of it) feeding one whole input port."""

    source: SignalRef
    target: SignalRef
    line: int | None = None

    def __str__(self) -> str:
        return f"{self.source} -> {self.target}"


@dataclass(frozen=True)
class InputSource:
    """Where one input port's value comes from: block index, port index, element slice."""

    block: int
    port: int
    elements: slice


@dataclass(frozen=True)
class WiredLoop:
    """An algebraic loop solved as one unit (``simulation.algebraic_loops: solve``): its
    blocks are ``schedule[position:position + len(blocks)]``; its unknowns the outputs
    ``ports`` (block index, port index)."""

    blocks: tuple[int, ...]
    ports: tuple[tuple[int, int], ...]
    position: int
    description: str                       # "loop through blocks a, b (a.y, b.y)"


@dataclass
class Wiring:
    """The checked structure of a diagram, computed once and shared by the solvers."""

    names: list[str]                       # block names, in diagram order
    blocks: list[Block]
    sources: list[list[InputSource]]       # per block, per input port
    schedule: list[int]                    # block indices in evaluation order
    stateful: list[int]                    # indices of blocks with continuous state
    loops: list[WiredLoop] = field(default_factory=list)   # algebraic loops to solve
    #: each block's equations traced with its parameters as numbers, or why not
    #: (``cosim.codegen.contract.trace_blocks`` fills it on first use)
    traced: list | None = field(default=None, repr=False, compare=False)


@dataclass
class Diagram:
    """Blocks and connections, with run settings and what to record, measure and plot."""

    blocks: dict[str, Block] = field(default_factory=dict)
    connections: list[Connection] = field(default_factory=list)
    settings: SimulationSettings = field(default_factory=SimulationSettings)
    record: list[str] | None = None        # signals to record; None records every output
    metrics: dict[str, dict[str, Any]] = field(default_factory=dict)
    plots: dict[str, dict[str, Any]] = field(default_factory=dict)
    options: dict[str, BlockOptions] = field(default_factory=dict)  # sampling, extrapolation
    file: str | None = None                # the YAML file it came from, for messages
    title: str = ""
    #: a subsystem's ports as names of the flat diagram's signals (the loader fills it):
    #: ``ctrl1.u`` -> ``ctrl1.sat.y`` (an output), an input -> the output that feeds it
    aliases: dict[str, str] = field(default_factory=dict)
    #: each subsystem by its path: {"inputs": {port: [inner inputs]}, "outputs": {port:
    #: inner output}} (``cosim draw`` draws one as a box)
    subsystems: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: draws the diagram as SVG text for a notebook (the loader sets
    #: cosim.output.drawing.diagram_svg; core does not import the drawing)
    drawer: Callable[["Diagram"], str] | None = field(default=None, repr=False, compare=False)

    def __repr__(self) -> str:
        title = f" '{self.title}'" if self.title else ""
        source = f" from {self.file}" if self.file else ""
        return (f"<Diagram{title}{source}: {len(self.blocks)} blocks, "
                f"{len(self.connections)} connections>")

    def _repr_html_(self) -> str | None:
        """The drawn diagram in a notebook (None, i.e. the plain repr, without a drawer)."""
        return self.drawer(self) if self.drawer is not None else None

    # -- building in code -------------------------------------------------------------
    def add(self, *blocks: Block) -> "Diagram":
        """Add blocks; a name that signals could not name (``plant.x``) or a name used
        twice is a DiagramError."""
        for block in blocks:
            if not isinstance(block.name, str) or not BLOCK_NAME.fullmatch(block.name):
                raise DiagramError(f"block name {block.name!r}: a block name is letters, "
                                   f"digits, '_' and '-', starting with a letter or '_' (it "
                                   f"is the first part of a signal name like "
                                   f"block.port[0])", file=self.file)
            if block.name in self.blocks:
                raise DiagramError(f"block '{block.name}' is defined twice")
            self.blocks[block.name] = block
        return self

    def set(self, path: str, value: Any) -> "Diagram":
        """Change one parameter of a built block, ``diagram.set("plant.m2", 1.5)``: the
        value is checked as the YAML's are (a ParameterError otherwise, the block left as
        it was) and the block is built again with it (``block.p`` is read-only)."""
        name, _, parameter = path.partition(".")
        block = self.blocks.get(name)
        if block is None or not parameter:
            raise DiagramError(f"set {path!r}: expected <block>.<parameter> of one of the "
                               f"blocks ({', '.join(self.blocks)})")
        values = block.parameter_values()
        if parameter not in values:
            known = ", ".join(sorted(values)) or "none"
            raise ParameterError(name, parameter, f"is unknown (expected one of: {known})")
        values[parameter] = value
        values = {k: v for k, v in values.items() if v is not None}   # unset: its default
        rebuilt = copy.copy(block)          # keeps what the subclass set before building
        Block.__init__(rebuilt, name, **values)
        self.blocks[name] = rebuilt
        return self

    def connect(self, source: str, target: str, line: int | None = None,
                scale: float | None = None) -> "Diagram":
        """Connect ``source`` (``block.port`` or a slice of it) to the input ``target``;
        with ``scale`` through a gain of that value, which must convert the source port's
        unit into the target's (as YAML's ``scale:``; ``cosim.core.scaling``)."""
        if scale is not None:
            from cosim.core.scaling import add_scaled
            add_scaled(self, source, target, scale, line)
            return self
        try:
            connection = Connection(parse_signal(source), parse_signal(target), line)
        except CosimError as error:
            raise error.located(self.file, line)
        if connection.target.is_slice:
            raise DiagramError(f"connection target '{target}' must be a whole input port "
                               f"(use a mux block to assemble a vector)", file=self.file, line=line)
        self.connections.append(connection)
        return self

    # -- checking -----------------------------------------------------------------------
    def check(self) -> Wiring:
        """Validate the settings and the wiring, and compute the evaluation order.

        The settings are checked here too (not only when loaded from YAML), so settings
        changed in code that contradict each other are refused before any run."""
        try:
            self.settings.check()
        except CosimError as error:
            raise error.located(self.file, None)
        if not self.blocks:
            raise DiagramError("the diagram has no blocks", file=self.file)
        self._check_options()
        names = list(self.blocks)
        refusals = self._offer_unconnected_inputs()
        index = {name: i for i, name in enumerate(names)}
        sources: list[list[InputSource | None]] = [
            [None] * len(self.blocks[n].input_ports) for n in names]
        for connection in self.connections:
            src_block, src_port, elements = self._check_source(connection)
            tgt_block, tgt_port = self._check_target(connection)
            size = len(range(*elements.indices(src_port.size)))
            if size != tgt_port.size:
                raise self._error(connection, f"size mismatch: {connection.source} has {size} "
                                              f"element(s), {connection.target} expects "
                                              f"{tgt_port.size}")
            self._check_units(connection, src_port, tgt_port)
            self._warn_integer_width(connection, src_block, src_port, tgt_block, tgt_port)
            slot = tgt_block.input_index(tgt_port.name)
            row = sources[index[tgt_block.name]]
            if row[slot] is not None:
                raise self._error(connection, f"input {connection.target} is connected twice")
            row[slot] = InputSource(index[src_block.name],
                                    src_block.output_index(src_port.name), elements)
        for name in names:
            block = self.blocks[name]
            for slot, port in enumerate(block.input_ports):
                if sources[index[name]][slot] is None:
                    why = refusals.get(name, "")
                    raise DiagramError(f"input {name}.{port.name} is not connected "
                                       f"(expected {port.size} element(s){why})",
                                       file=self.file)
        graph = dependency_graph(self.blocks, self.connections)
        groups: list[LoopGroup] = []
        try:
            if self.settings.algebraic_loops == "solve":
                groups = loop_groups(self.blocks, graph)
                self._check_loop_members(groups)
            else:
                check_no_algebraic_loop(graph)
        except CosimError as error:
            raise error.located(self.file, None)
        schedule, loops = self._schedule(evaluation_order(self.blocks, graph, groups), index)
        blocks = [self.blocks[n] for n in names]
        return Wiring(names=names, blocks=blocks, sources=sources,  # type: ignore[arg-type]
                      schedule=schedule, loops=loops,
                      stateful=[i for i, b in enumerate(blocks) if b.state_size])

    def _warn_integer_width(self, connection, src_block, src_port, tgt_block,
                            tgt_port) -> None:
        """A 64-bit integer output into a double port: a warning, once per diagram and
        connection (``cosim.core.integer_signals``)."""
        from cosim.core.integer_signals import LOG, integer_width_warning
        text = integer_width_warning(str(connection.source), str(connection.target),
                                     src_block, tgt_block, src_port.name, tgt_port.name)
        warned = self.__dict__.setdefault("_integer_width_warned", set())
        if text is not None and text not in warned:
            warned.add(text)
            LOG.warning("%s", text)

    def _offer_unconnected_inputs(self) -> dict[str, str]:
        """Offer each block its unconnected inputs (``Block.accept_unconnected``: an FMU
        keeps their start values); the reasons of the blocks that refuse, by block name
        (each '' or '; ' and the reason), for the 'not connected' error."""
        connected = {(c.target.block, c.target.port) for c in self.connections}
        refusals = {}
        for name, block in self.blocks.items():
            open_ports = [port.name for port in block.input_ports
                          if (name, port.name) not in connected]
            if not open_ports:
                continue
            why = block.accept_unconnected(open_ports)
            if why is not None:
                refusals[name] = f"; {why}" if why else ""
        return refusals

    def _schedule(self, order: list, index: dict[str, int]) -> tuple[list[int], list[WiredLoop]]:
        """The evaluation order as block indices, each loop group's blocks in a row."""
        schedule: list[int] = []
        loops: list[WiredLoop] = []
        for entry in order:
            if isinstance(entry, LoopGroup):
                ports = tuple((index[b], self.blocks[b].output_index(p)) for b, p in entry.ports)
                loops.append(WiredLoop(tuple(index[b] for b in entry.blocks), ports,
                                       len(schedule), str(entry)))
                schedule += [index[b] for b in entry.blocks]
            else:
                schedule.append(index[entry])
        return schedule, loops

    def _check_loop_members(self, groups: list[LoopGroup]) -> None:
        """A sampled block holds its outputs between its instants, which would cut the loop
        open between them: refused inside an algebraic loop."""
        for group in groups:
            for name in group.blocks:
                if self.options_of(name).sampled:
                    raise DiagramError(f"block '{name}' has a sample_time but is inside an "
                                       f"algebraic {group}; a sampled block cannot be part of "
                                       f"a loop solved by Newton iteration (remove its "
                                       f"sample_time, or break the loop)")

    def options_of(self, name: str) -> BlockOptions:
        """The master's options of block ``name`` (defaults if none were given)."""
        return self.options.get(name, NO_OPTIONS)

    def _check_options(self) -> None:
        for name, options in self.options.items():
            if name not in self.blocks:
                raise DiagramError(f"options given for block '{name}', which is not in the "
                                   f"diagram", file=self.file)
            try:
                check_options(name, options, block_kind(self.blocks[name]),
                              self.settings.step, self.settings.coupling, self.settings.solver)
            except CosimError as error:
                raise error.located(self.file, None)

    def signal_names(self) -> list[str]:
        """The recorded signals: ``record`` if given, else every output port."""
        if self.record is not None:
            # what the metrics and plots read is recorded too
            needed = [spec["signal"] for spec in self.metrics.values()]
            for spec in self.plots.values():
                for key in ("signals", "x", "y"):
                    value = spec.get(key, [])
                    needed += [value] if isinstance(value, str) else list(value)
            names = list(self.record)
            for signal in needed:
                whole = str(parse_signal(signal)).split("[")[0]
                if whole not in names and signal not in names:
                    names.append(whole)
            return names
        return [f"{name}.{port.name}" for name, block in self.blocks.items()
                for port in block.output_ports]

    def _check_units(self, connection: Connection, source: Port, target: Port) -> None:
        """The connection joins compatible units (``cosim.core.units``), else a UnitError
        with the connection's file and line."""
        if source.unit == target.unit or not source.unit or not target.unit:
            return
        try:
            check_connection(source.unit, target.unit, f"connection {connection}")
        except CosimError as error:
            raise error.located(self.file, connection.line)

    def _error(self, connection: Connection, message: str) -> DiagramError:
        return DiagramError(message, file=self.file, line=connection.line)

    def _check_source(self, connection: Connection):
        ref = connection.source
        block = self._block(ref, connection)
        index = block.output_index(ref.port)
        if index is None:
            raise self._error(connection, _unknown_port(block, ref.port, "output",
                                                        block.output_ports))
        port = block.output_ports[index]
        if ref.is_slice:
            if ref.stop > port.size:
                raise self._error(connection, f"{ref} is out of range: {ref.block}.{ref.port} "
                                              f"has {port.size} element(s)")
            return block, port, slice(ref.start, ref.stop)
        return block, port, slice(None)

    def _check_target(self, connection: Connection):
        ref = connection.target
        block = self._block(ref, connection)
        index = block.input_index(ref.port)
        if index is None:
            kind = "input"
            if block.output_index(ref.port) is not None:
                kind = "input (it is an output)"
            raise self._error(connection, _unknown_port(block, ref.port, kind, block.input_ports))
        return block, block.input_ports[index]

    def _block(self, ref: SignalRef, connection: Connection) -> Block:
        if ref.block not in self.blocks:
            raise self._error(connection, f"unknown block '{ref.block}' in connection "
                                          f"{connection} (blocks: {', '.join(self.blocks)})")
        return self.blocks[ref.block]


def _unknown_port(block: Block, port: str, kind: str, ports: Iterable) -> str:
    names = ", ".join(p.name for p in ports) or "none"
    return (f"block '{block.name}' ({block.type_name}) has no {kind} port '{port}' "
            f"(its {kind.split()[0]}s: {names})")


def resolve_output(diagram: Diagram, text: str) -> tuple[str, str, slice]:
    """Check that ``text`` names an output (or a slice of one): (block, port, elements)."""
    ref = parse_signal(text)
    if ref.block not in diagram.blocks:
        raise DiagramError(f"unknown block '{ref.block}' in signal '{text}'")
    block = diagram.blocks[ref.block]
    index = block.output_index(ref.port)
    if index is None:
        raise DiagramError(f"signal '{text}': "
                           + _unknown_port(block, ref.port, "output", block.output_ports))
    size = block.output_ports[index].size
    if ref.is_slice and ref.stop > size:
        raise DiagramError(f"signal '{text}' is out of range: {ref.block}.{ref.port} has "
                           f"{size} element(s)")
    return ref.block, ref.port, slice(ref.start, ref.stop) if ref.is_slice else slice(None)
