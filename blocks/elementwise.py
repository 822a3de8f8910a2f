"""What the element-wise blocks share: a ``size`` that follows from their vector
parameters (the longest one, the others broadcast to it)."""
from __future__ import annotations

from cosim.core.block import Block, Param

#: ``size`` of an element-wise block whose vector parameters give it by default
SIZE_FROM_VECTORS = Param("size", "int", default=None, minimum=1, structural=True,
                          doc="number of elements (default: the longest vector parameter)")


def elements(block: Block, *names: str) -> int:
    """The block's size (``size``, else the longest of the vector parameters ``names``),
    with each of those parameters broadcast to it (a ParameterError if one cannot be)."""
    size = block.p.size or max(len(getattr(block.p, n)) for n in names)
    for name in names:
        block.vector(name, size)
    return size
