"""What every solver hands back (``RawRun``), and the words for a diverged state."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

from cosim.core.errors import CosimError

#: called with the fraction of the run done, 0..1
Progress = Callable[[float], None]


@dataclass
class RawRun:
    """What a solver hands back: the grid, the per-step records and how it ended."""

    time: list[float]
    records: list[list]
    status: str = "ok"
    message: str = ""
    error: CosimError | None = None
    wall_time_s: float = 0.0
    signals: list | None = None   # one array per recorded signal, when a solver makes them
    step_control: dict | None = None  # what the step control did, when it ran


def divergence_message(x: Sequence[float], bound: float) -> str:
    """Why a state counts as diverged: NaN, or beyond the bound."""
    if any(v != v for v in x):
        return "state became NaN"
    return f"state exceeded the divergence bound {bound:g} (max |x| = {max(map(abs, x)):.3g})"
