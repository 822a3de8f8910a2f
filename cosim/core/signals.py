"""Signal references: ``block.port``, ``block.port[i]`` and ``block.port[a:b]``."""
from __future__ import annotations

import re
from dataclasses import dataclass

from cosim.core.errors import DiagramError

#: a block name may be dotted (``ctrl1.pi``: a block inside subsystem ctrl1); the port is
#: the part after the last dot
_REFERENCE = re.compile(r"^\s*([A-Za-z_][\w-]*(?:\.[A-Za-z_][\w-]*)*)\.([A-Za-z_]\w*)\s*(?:\[\s*(\d+)\s*(?::\s*(\d+)\s*)?\])?\s*$")


@dataclass(frozen=True)
class SignalRef:
    """A port of a block, optionally a slice [start, stop) of its elements."""

    block: str
    port: str
    start: int | None = None
    stop: int | None = None

    @property
    def is_slice(self) -> bool:
        return self.start is not None

    def __str__(self) -> str:
        if self.start is None:
            return f"{self.block}.{self.port}"
        if self.stop == self.start + 1:
            return f"{self.block}.{self.port}[{self.start}]"
        return f"{self.block}.{self.port}[{self.start}:{self.stop}]"


def parse_signal(text: object) -> SignalRef:
    """Parse ``block.port``, ``block.port[i]`` or ``block.port[a:b]``."""
    if not isinstance(text, str):
        raise DiagramError(f"expected a signal like 'block.port', got {text!r}")
    match = _REFERENCE.match(text)
    if not match:
        raise DiagramError(f"expected a signal like 'block.port' or 'block.port[0]', got '{text}'")
    block, port, start, stop = match.groups()
    if start is None:
        return SignalRef(block, port)
    start_index = int(start)
    stop_index = int(stop) if stop is not None else start_index + 1
    if stop_index <= start_index:
        raise DiagramError(f"empty slice in '{text}'")
    return SignalRef(block, port, start_index, stop_index)
