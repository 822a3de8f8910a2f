"""The native zero crossings of a diagram: their values, directions and what each has seen.

Every crossing remembers the sign of its last value that was not 0 (``side``: +1, -1, or 0
before it had one). Between that and a new value z there is a crossing

- rising if the side was -1 and z >= 0, falling if the side was +1 and z <= 0;

and it is an event if the crossing's direction allows it. A value that reaches 0 exactly
has crossed; a value that stays at 0 (a saturation sitting at its limit) crosses nothing
more. After an event, a crossing whose value a reset put at exactly 0 is taken to be on
the side it came from (a ball put back on the floor is above it): if it crosses again
within ``min_event_interval`` that is chattering (``cosim.solvers.hybrid`` probes for it).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Crossing:
    """One declared crossing: its block (index, name), name and direction."""

    block: int
    block_name: str
    name: str
    direction: str


def _fires(side: int, z: float, direction: str) -> bool:
    """Whether going from ``side`` to the value z is an event in ``direction``."""
    if side < 0 and z >= 0.0:
        return direction != "falling"
    if side > 0 and z <= 0.0:
        return direction != "rising"
    return False


class CrossingSet:
    """The diagram's crossings in one flat list, with their sides (module docstring)."""

    def __init__(self, crossings: list[Crossing]):
        self.crossings = crossings
        self.side = [0] * len(crossings)
        self.zero = [False] * len(crossings)   # at 0, its side already past the crossing
        self.at_zero: list[int] = []        # crossings a reset left at exactly 0

    def __len__(self) -> int:
        return len(self.crossings)

    def start(self, z: list[float]) -> None:
        """The sides from the values at the start of the run (no event there)."""
        self.side = [1 if v > 0.0 else -1 if v < 0.0 else 0 for v in z]
        self.zero = [False] * len(z)

    def fired(self, z: list[float]) -> list[int]:
        """The crossings (indices) that are events between their sides and the values z;
        changes nothing."""
        return [j for j, (s, v, c) in enumerate(zip(self.side, z, self.crossings))
                if not (v == 0.0 and self.zero[j]) and _fires(s, v, c.direction)]

    def accept(self, z: list[float]) -> None:
        """The values z are the new point: each side follows its value (0 keeps the side,
        except that a crossing that reached 0 has crossed to the other side, once)."""
        for j, v in enumerate(z):
            if v > 0.0:
                self.side[j], self.zero[j] = 1, False
            elif v < 0.0:
                self.side[j], self.zero[j] = -1, False
            elif self.side[j] != 0 and not self.zero[j]:
                self.side[j], self.zero[j] = -self.side[j], True

    def settle(self, before: list[int], at_event: list[float], z: list[float]) -> list[int]:
        """After an event's resets, the values z: the crossings that fire again (the event
        iteration goes on), each side following its value; a value the event put at
        exactly 0 (it was ``at_event`` before) fires nothing and takes the side it had
        before the event (``before``), noted in ``at_zero``."""
        again = []
        for j, v in enumerate(z):
            if v == 0.0:
                if before[j] != 0 and at_event[j] != 0.0:
                    self.side[j] = before[j]
                    if j not in self.at_zero:
                        self.at_zero.append(j)
                self.zero[j] = True
                continue
            if _fires(self.side[j], v, self.crossings[j].direction):
                again.append(j)
            self.side[j], self.zero[j] = (1 if v > 0.0 else -1), False
        return again
