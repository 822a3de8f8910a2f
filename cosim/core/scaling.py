"""A scaled connection: ``Diagram.connect(source, target, scale=k)`` and YAML's ``scale:``.

The connection becomes source -> gain ``<target block>_<port>_scale`` (y = k u) -> target,
the gain's ports in the two ends' units, after checking that k converts the source's unit
into the target's (``cosim.core.units.check_scale``). The gain is the block library's
``gain``: core does not import the library, so the library registers how to build one
(``register_scale_block``, done when ``blocks`` is imported: by every loaded diagram and by
any script that builds blocks from ``blocks``).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

from cosim.core.errors import CosimError, DiagramError
from cosim.core.signals import parse_signal
from cosim.core.units import check_scale, set_units

if TYPE_CHECKING:                      # pragma: no cover
    from cosim.core.block import Block, Port

#: builds the gain block: (name, gains, one per element) -> block with ports u and y
ScaleBlockFactory = Callable[[str, list[float]], "Block"]
_FACTORY: list[ScaleBlockFactory] = []


def register_scale_block(factory: ScaleBlockFactory) -> None:
    """How a scaled connection's gain is built (the block library registers its ``gain``)."""
    _FACTORY[:] = [factory]


def add_scaled(diagram: Any, source: str, target: str, scale: object,
               line: int | None = None, file: str | None = None) -> None:
    """Connect ``source`` to ``target`` of ``diagram`` (a ``cosim.core.diagram.Diagram``) through a gain of ``scale`` (see module doc); a
    DiagramError or UnitError (located at the diagram's file and ``line``) for a scale that
    is not a number, unknown ports, a sliced target, or a scale that does not convert the
    ports' units; ``file`` (default the diagram's) is the file the connection is in."""
    where = f"connection {source} -> {target}"
    try:
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or scale != scale:
            raise DiagramError(f"{where}: scale must be a number, got {scale!r}")
        src, tgt = parse_signal(source), parse_signal(target)
        src_port, size = _port_of(diagram, src, "output")
        tgt_port, _ = _port_of(diagram, tgt, "input")
        if tgt.is_slice:
            raise DiagramError(f"{where}: the target must be a whole input port")
        check_scale(float(scale), src_port.unit, tgt_port.unit, where)
        if not _FACTORY:
            raise DiagramError(f"{where}: a scaled connection needs the block library's "
                               f"gain (import blocks first)")
        gain = _FACTORY[0](f"{tgt.block}_{tgt.port}_scale", [float(scale)] * size)
        set_units(gain, {"u": src_port.unit, "y": tgt_port.unit})
        diagram.add(gain)
    except CosimError as error:
        raise error.located(file or diagram.file, line)
    gain.source_line = line
    diagram.connect(source, f"{gain.name}.u", line=line)
    diagram.connect(f"{gain.name}.y", target, line=line)


def _port_of(diagram: Any, ref, kind: str) -> tuple["Port", int]:
    """(port, elements referred to) of one end of a scaled connection (a DiagramError if
    the block or port is unknown)."""
    block = diagram.blocks.get(ref.block)
    if block is None:
        raise DiagramError(f"unknown block '{ref.block}' in signal '{ref}'")
    index = block.output_index(ref.port) if kind == "output" else block.input_index(ref.port)
    if index is None:
        raise DiagramError(f"block '{ref.block}' has no {kind} port '{ref.port}'")
    port = (block.output_ports if kind == "output" else block.input_ports)[index]
    size = ref.stop - ref.start if ref.is_slice else port.size
    return port, size
