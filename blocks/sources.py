"""Source blocks: signals of time only (no inputs)."""
from __future__ import annotations

from cosim.core.block import Block, Param


class Constant(Block):
    """A constant vector ``value``."""

    type_name = "constant"
    doc = "Constant vector. Output `y` (size of `value`)."
    params = (Param("value", "vector", doc="the constant output"),)

    def configure(self) -> None:
        self.add_output("y", len(self.p.value))

    def outputs(self, m, t, x, u):
        return [list(self.p.value)]
