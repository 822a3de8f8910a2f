"""Sample instants of discrete blocks (those with ``update``), and when two times coincide.

A discrete block updates at t_j = t_start + offset + j T (j = 0, 1, ...), each computed from
j, never accumulated, so a 10 ms clock in a 1 ms diagram lands on the grid's own numbers
and a 0.3 ms clock anywhere between. T is the block's ``sample_time`` or, if it leaves it
None, its diagram entry's ``sample_time`` option (the offset likewise). The hybrid master
(``cosim.solvers.hybrid``) ends a step at every instant.
"""
from __future__ import annotations

from dataclasses import dataclass

#: two times closer than this times max(1, |t|) are one instant (rounding of t_start + j T)
COINCIDENT = 1e-12


def coincident(a: float, b: float) -> bool:
    """Whether the times a and b (s) are the same instant, up to rounding."""
    return abs(a - b) <= COINCIDENT * max(1.0, abs(a), abs(b))


@dataclass
class SampleClock:
    """The instants of one discrete block: ``index`` in the wiring, period and offset (s)."""

    index: int
    period: float
    offset: float
    t_start: float
    j: int = 0                       # the number of the next instant

    @property
    def next(self) -> float:
        """The next instant (s) not yet taken."""
        return self.t_start + self.offset + self.j * self.period

    def taken(self) -> None:
        """The instant ``next`` was taken: move on to the one after."""
        self.j += 1


def sample_clocks(diagram, wiring, indices: list[int]) -> list[SampleClock]:
    """A SampleClock per discrete block in ``indices`` (its period and offset, module
    docstring); a block without a period has been refused before the run (DiagramError)."""
    clocks = []
    t_start = diagram.settings.t_start
    for i in indices:
        block = wiring.blocks[i]
        options = diagram.options_of(wiring.names[i])
        if block.sample_time is not None:
            period, offset = float(block.sample_time), float(block.sample_offset)
        else:
            period, offset = float(options.sample_time), float(options.sample_offset)
        clocks.append(SampleClock(i, period, offset, t_start))
    return clocks


def sample_period_problem(diagram, name: str, block) -> str | None:
    """Why a discrete block's sample period is missing or given twice, or None."""
    option = diagram.options_of(name).sampled
    if block.sample_time is None and not option:
        return (f"block '{name}' ({block.type_name}) has update but no sample_time (set "
                f"self.sample_time in configure, or give the block's entry a sample_time)")
    if block.sample_time is not None and option:
        return (f"block '{name}' ({block.type_name}) sets its own sample_time "
                f"{block.sample_time:g} s; its entry's sample_time option would be a second "
                f"one (remove it)")
    return None
