"""The YAML ``type: ssp`` block: a whole SSP system as one block of a diagram.

    motor:
      type: ssp
      path: motor.ssp        # relative to the YAML file's folder

The loader adds the system's components as blocks ``<name>__<component>`` (as ``cosim run
X.ssp`` would, cosim.ssp.description) and this block, named ``<name>``, as their boundary:
one input per top-level input connector of the system and one output per top-level output
connector (size 1 each, named after the connector), so the diagram connects to
``motor.<connector>`` and records ``motor.<connector>``. Inside, the boundary passes each
input on through its output ``inside_<connector>`` and each output comes from its input
``inside_<connector>``; every output depends only on its own input (no false algebraic
loop through the boundary), and a pass-through is exact.
"""
from __future__ import annotations

from typing import Sequence

from cosim.core.block import REQUIRED, Block, Param


class SspSystem(Block):
    """The boundary of an SSP system used as a block (``type: ssp``)."""

    type_name = "ssp"
    doc = ("An SSP 1.0 system (.ssp) as one block: its top-level input and output connectors "
           "are the ports (size 1, named after them); its FMUs become blocks "
           "<name>__<component>. `path` relative to the YAML file.")
    params = (Param("path", "str", default=REQUIRED, doc="the .ssp file, relative to the YAML "
                                                          "file"),)

    def __init__(self, name: str, inputs: Sequence[str] = (), outputs: Sequence[str] = (),
                 **values):
        self.system_inputs, self.system_outputs = list(inputs), list(outputs)
        super().__init__(name, **values)

    def configure(self) -> None:
        for port in self.system_inputs:
            self.add_input(port, 1)
        for port in self.system_outputs:
            self.add_input(f"inside_{port}", 1)
        for port in self.system_inputs:
            self.add_output(f"inside_{port}", 1, depends_on=[port])
        for port in self.system_outputs:
            self.add_output(port, 1, depends_on=[f"inside_{port}"])

    def outputs(self, m, t, x, u):
        passed_in = u[:len(self.system_inputs)]
        from_inside = u[len(self.system_inputs):]
        return [list(v) for v in passed_in] + [list(v) for v in from_inside]
