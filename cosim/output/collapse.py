"""A diagram as ``cosim draw`` shows it: each subsystem one box with its own ports.

The loader flattens subsystems (``Diagram.subsystems`` keeps each one's ports: the inner
inputs each input port feeds, the inner output each output port maps). ``collapsed``
returns a diagram for drawing only (it is never checked or run): the blocks of a
collapsed subsystem replaced by a ``SubsystemBox`` named by its path, the connections
across its edge attached to its ports (several inner inputs fed by one port: one wire),
the connections inside it left out. ``expand`` names the subsystems drawn open (their
inner subsystems are boxes in turn), or True for the flat diagram.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from cosim.core.block import Port
from cosim.core.diagram import Connection, Diagram
from cosim.core.signals import SignalRef, parse_signal


@dataclass
class SubsystemBox:
    """What the drawing reads of a block, for a collapsed subsystem."""

    name: str
    input_ports: list[Port] = field(default_factory=list)
    output_ports: list[Port] = field(default_factory=list)
    state_size: int = 0
    type_name: str = "subsystem"
    self_stepping: bool = False

    def port(self, ports: list[Port], name: str) -> str:
        """``name``, added to ``ports`` the first time."""
        if all(p.name != name for p in ports):
            ports.append(Port(name, 1))
        return name


def _box_of(block: str, closed: list[str]) -> str | None:
    """The collapsed subsystem drawn in place of ``block`` (the outermost), or None."""
    return next((path for path in closed if block.startswith(path + ".")), None)


def collapsed(diagram: Diagram, expand: bool | set[str] = frozenset()) -> Diagram:
    """The diagram with its subsystems as boxes (see the module doc)."""
    if expand is True or not diagram.subsystems:
        return diagram
    open_ = set(expand or ())
    closed = [p for p in diagram.subsystems              # outer ones first
              if p not in open_ and all(a in open_ for a in _ancestors(p, diagram))]
    if not closed:
        return diagram
    boxes = {path: SubsystemBox(path) for path in closed}
    blocks: dict = {}
    for name, block in diagram.blocks.items():
        path = _box_of(name, closed)
        if path is None:
            blocks[name] = block
        elif path not in blocks:
            blocks[path] = boxes[path]
        if path is not None:
            boxes[path].state_size += block.state_size
    for path, box in boxes.items():                       # the ports in their own order
        for port in diagram.subsystems[path]["inputs"]:
            box.port(box.input_ports, port)
        for port in diagram.subsystems[path]["outputs"]:
            box.port(box.output_ports, port)
    connections, seen = [], set()
    for c in diagram.connections:
        source_box, target_box = _box_of(c.source.block, closed), _box_of(c.target.block, closed)
        if source_box is not None and source_box == target_box:
            continue                                      # inside one box
        source = c.source if source_box is None else SignalRef(
            source_box, _output_port(diagram, boxes[source_box], c.source))
        target = c.target if target_box is None else SignalRef(
            target_box, _input_port(diagram, boxes[target_box], c.target))
        key = (str(source), str(target))
        if key not in seen:
            seen.add(key)
            connections.append(Connection(source, target, c.line))
    return Diagram(blocks=blocks, connections=connections, options=dict(diagram.options),
                   file=diagram.file, title=diagram.title)


def _ancestors(path: str, diagram: Diagram) -> list[str]:
    return [p for p in diagram.subsystems if path.startswith(p + ".")]


def _output_port(diagram: Diagram, box: SubsystemBox, source: SignalRef) -> str:
    """The box's output port that maps ``source`` (an inner output), else one named by
    the inner port (a connection that names an inner block directly)."""
    for port, inner in diagram.subsystems[box.name]["outputs"].items():
        ref = parse_signal(inner)
        if (ref.block, ref.port) == (source.block, source.port):
            return port
    return box.port(box.output_ports, f"{source.block[len(box.name) + 1:]}.{source.port}")


def _input_port(diagram: Diagram, box: SubsystemBox, target: SignalRef) -> str:
    """The box's input port that feeds ``target`` (an inner input), else one named by it."""
    for port, inners in diagram.subsystems[box.name]["inputs"].items():
        if str(target) in inners:
            return port
    return box.port(box.input_ports, f"{target.block[len(box.name) + 1:]}.{target.port}")
