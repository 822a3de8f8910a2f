"""Model-exchange FMUs inside a hybrid diagram: their events in the hybrid master's loop.

A model-exchange FMU integrated by the master (``integrator: rk4``, joined to the
continuous system) is one more continuous block of the hybrid master
(``cosim.solvers.hybrid``), and its events go through the same running loop as the native
ones, with the same search (``events.locate_crossing``) and the same rules:

- its event indicators are crossings of direction ``either`` (FMI has no direction: the
  FMU decides in event mode what a sign change means), named ``indicator_<j>``, in the
  master's flat list after the native crossings; located to ``event_tolerance`` like them;
- its time events (``nextEventTime``) are time events of the master: the segment is cut
  there, no search;
- at each point a segment ends, ``completedIntegratorStep``: an FMU asking for event mode
  there has a step event;
- a discrete input changed at a point (a native discrete block's instant, a relay's mode)
  is set in event mode at that point (an input event).

At an event of the FMU (any of these) it enters event mode, iterates, and comes back with
its states (a reset: the master's ``x`` of the block) and its next time event, as a
native ``on_event`` with its ``Reset``; then the outputs are evaluated again and the event
iteration goes on as for native crossings. Events are listed with kind ``state_event``
(function ``indicator_<j>``), ``time_event``, ``step_event`` or ``input_event``.
"""
from __future__ import annotations

import math

from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.crossings import Crossing
from cosim.solvers.discrete import coincident


class JoinedFmus:
    """The hybrid master's joined model-exchange FMUs: indicators, time and step events."""

    def __init__(self, master):
        blocks = master.blocks
        self.master = master
        self.members = [(i, blocks[i]) for i in master.roles.continuous   # stateless too
                        if blocks[i].joins_continuous_system]
        self.indices = {i for i, _ in self.members}
        self.counted = [(i, b, int(getattr(b, "nz", 0))) for i, b in self.members]

    def __bool__(self) -> bool:
        return bool(self.members)

    def crossings(self, names: list[str]) -> list[Crossing]:
        """Each FMU's event indicators as crossings of direction either."""
        return [Crossing(i, names[i], f"indicator_{j}", "either")
                for i, _, count in self.counted for j in range(count)]

    def _put(self, t: float, i: int, block) -> None:
        """FMU i at time t, the master's x and every input (its outputs' evaluation sets
        only the inputs they depend on): through ``derivatives``, the contract's call."""
        self.master.current = i
        block.derivatives(FLOAT_MATH, t, self.master.x[i], self.master.inputs_of(i))

    def indicator_values(self, t: float) -> list[float]:
        """Every FMU's indicators at t, at the master's x and inputs."""
        z: list[float] = []
        for i, block, count in self.counted:
            if count:
                self._put(t, i, block)
                z += [float(v) for v in block.indicators(t, self.master.x[i])]
        return z

    def next_time(self) -> float:
        """The FMUs' next time event (s), inf if none."""
        times = [b.next_event_time for _, b in self.members
                 if getattr(b, "next_event_time", None) is not None]
        return min(times, default=math.inf)

    def timed(self, t: float) -> list[int]:
        """The FMUs whose time event is at t."""
        return [i for i, b in self.members if getattr(b, "next_event_time", None) is not None
                and coincident(b.next_event_time, t)]

    def completed(self) -> list[int]:
        """completedIntegratorStep at the point a segment ended: the FMUs asking for event
        mode there; every FMU's next outputs call is at a point."""
        asking = []
        for i, block in self.members:
            self.master.current = i
            if block.step_completed():
                asking.append(i)
            block.step_ended()
        return asking

    def handle(self, t: float, i: int) -> None:
        """FMU i's event at t: event mode at the master's x, its states after (a reset)
        and its next time event."""
        master = self.master
        block = master.blocks[i]
        self._put(t, i, block)
        new, block.next_event_time = block.handle_event(t, list(master.x[i]))
        master.x[i] = [float(v) for v in new]
        block.integrator.event_times.append(t)

    def input_events(self, t: float) -> list[int]:
        """The FMUs whose discrete inputs changed at the point t: set in event mode, their
        states and next time event taken; the FMUs (indices) that had one."""
        master = self.master
        changed = []
        for i, block in self.members:
            master.current = i
            u = master.inputs_of(i)
            if block.pending_input_event(u):
                new, block.next_event_time = block.input_event(t, list(master.x[i]))
                master.x[i] = [float(v) for v in new]
                changed.append(i)
        return changed
