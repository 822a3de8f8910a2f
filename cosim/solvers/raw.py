"""What every solver hands back (``RawRun``), and the words for a diverged state."""
from __future__ import annotations

import time as clock
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from cosim.core.errors import (
    CosimError,
    DivergenceError,
    RunInterrupted,
    SimulationError,
    signal_name,
)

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
    events: list | None = None    # hybrid runs: (time s, block, kind, function) per event
    stop_reason: str | None = None  # a block's Reset(stop=True) ended the run (status stopped)

    def stopped_by(self, error: BaseException,
                   name_failure: Callable[[Exception], CosimError | None],
                   time: float | None = None) -> None:
        """The run ended early: interrupted (Ctrl-C, SIGTERM: at ``time``), diverged, or
        failed (any other exception a block raised becomes the failure ``name_failure``
        makes of it, naming the block and time)."""
        if isinstance(error, KeyboardInterrupt):
            self.status, self.error = "interrupted", RunInterrupted(signal_name(error),
                                                                    time=time)
        elif isinstance(error, DivergenceError):
            self.status, self.error = "diverged", error
        elif isinstance(error, CosimError):
            self.status, self.error = "failed", error
        else:
            self.status, self.error = "failed", name_failure(error) or SimulationError(
                f"{type(error).__name__}: {error}", time=time)

    def finish(self, started: float, progress: "Progress | None") -> "RawRun":
        """The message, the loop's wall time since ``started`` (perf_counter), progress 1."""
        self.message = str(self.error) if self.error else ""
        self.wall_time_s = clock.perf_counter() - started
        if progress is not None:
            progress(1.0)
        return self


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


def ended_by(error: BaseException, block: str | None, time: float) -> tuple[str, CosimError]:
    """The status and error of a run stopped by ``error`` in ``block`` at ``time``: an
    interrupt (Ctrl-C, SIGTERM), or any exception a block raised (its type and message)."""
    if isinstance(error, KeyboardInterrupt):
        return "interrupted", RunInterrupted(signal_name(error), time=time)
    if isinstance(error, SimulationError):
        return "failed", error
    return "failed", SimulationError(f"{type(error).__name__}: {error}", block=block, time=time)
