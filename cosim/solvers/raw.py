"""What every solver hands back (``RawRun``), and the words for a diverged state."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from cosim.core.errors import CosimError, RunInterrupted, SimulationError, signal_name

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


def divergence_message(x: Sequence[float], bound: float) -> str:
    """Why a state counts as diverged: NaN, or beyond the bound."""
    if any(v != v for v in x):
        return "state became NaN"
    return f"state exceeded the divergence bound {bound:g} (max |x| = {max(map(abs, x)):.3g})"


def recorded_steps(reached: int, n_steps: int, every: int) -> np.ndarray:
    """The step numbers k recorded by a run that reached step ``reached`` of ``n_steps``:
    every ``every``-th from 0, and the last point t_end when the run got there."""
    steps = np.arange(0, reached + 1, every)
    if reached == n_steps and steps[-1] != n_steps:
        steps = np.append(steps, n_steps)
    return steps


def stopped_by(error: BaseException, block: str | None, time: float) -> tuple[str, CosimError]:
    """The status and error of a run stopped by ``error`` in ``block`` at ``time``: an
    interrupt (Ctrl-C, SIGTERM), or any exception a block raised (its type and message)."""
    if isinstance(error, KeyboardInterrupt):
        return "interrupted", RunInterrupted(signal_name(error), time=time)
    if isinstance(error, SimulationError):
        return "failed", error
    return "failed", SimulationError(f"{type(error).__name__}: {error}", block=block, time=time)
