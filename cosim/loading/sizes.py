"""Sizes that follow from the connected signal: a block whose width its parameters do not
fix (``size`` not written, every input built scalar from scalar parameters: a ``gain``
with ``k: 2.0``, a ``saturation`` with scalar limits, a ``unit_delay``) fed by a wider
signal is built again with ``size`` = that signal's width, before the diagram is
checked. Repeated until nothing changes, so the width flows down a chain (gain ->
saturation -> unit_delay). A block that cannot take the width (its parameters fix
another) is left as it is: the usual size check then names both ends.
"""
from __future__ import annotations

from typing import Callable

from cosim.core.block import Block
from cosim.core.diagram import Diagram
from cosim.core.errors import CosimError

#: builds a block again with the ``size`` given (the loader's factory and the entry)
Rebuild = Callable[[int], Block]


def source_width(diagram: Diagram, connection) -> int | None:
    """The width of a connection's source (its slice, or the whole port), None if the
    source is not (yet) a port of the diagram."""
    source = connection.source
    block = diagram.blocks.get(source.block)
    port = next((p for p in block.output_ports if p.name == source.port), None) \
        if block is not None else None
    if port is None:
        return None
    if source.start is not None:
        return source.stop - source.start
    return port.size


def infer_sizes(diagram: Diagram, rebuilders: dict[str, Rebuild]) -> list[str]:
    """Rebuild the blocks of ``rebuilders`` (those without a written ``size``) whose
    scalar inputs are fed wider signals; returns the names rebuilt, in order."""
    rebuilt: list[str] = []
    for _ in range(len(rebuilders) + 1):
        changed = False
        for connection in diagram.connections:
            name = connection.target.block
            if name not in rebuilders or name in rebuilt:
                continue
            block = diagram.blocks[name]
            port = next((p for p in block.input_ports if p.name == connection.target.port),
                        None)
            width = source_width(diagram, connection)
            if port is None or width is None or port.size != 1 or width == 1:
                continue
            if any(p.size != 1 for p in block.input_ports + block.output_ports):
                continue                         # its parameters fix a width already
            try:
                diagram.blocks[name] = rebuilders[name](width)
            except CosimError:
                continue                         # it cannot take that width: left as is
            rebuilt.append(name)
            changed = True
        if not changed:
            break
    return rebuilt
