"""Sinks: stop (ends the run when its input becomes nonzero)."""
from __future__ import annotations

from cosim.core.block import Block, Param, Reset


class Stop(Block):
    """Ends the run cleanly when any element of u becomes nonzero."""

    type_name = "stop"
    doc = ("Stop the run when the input becomes nonzero: status stopped, the reason naming "
           "the block and time in summary.json, exit status 0. Input `u`.")
    equations = "stop at the first t where some u_i != 0"
    events = ("A zero crossing of where(|u_i|, 1, -1) (rising) per element: -1 while u_i = 0, "
              "+1 once it is not; its event stops the run.")
    example = {}
    params = (Param("size", "int", default=1, minimum=1, structural=True,
                    doc="elements of u"),)

    def configure(self) -> None:
        self.add_input("u", self.p.size)
        for i in range(self.p.size):
            self.add_zero_crossing(f"nonzero_{i}", "rising")

    def outputs(self, m, t, x, u):
        return []

    def zero_crossings(self, m, t, x, u):
        return [m.where(m.abs(v), 1.0, -1.0) for v in u[0]]

    def on_event(self, m, t, x, u, event):
        # no reason of its own: the master's names the block, the event (nonzero_i: which
        # element) and the time, on every engine (a reason with t in it would not trace)
        return Reset(stop=True)
