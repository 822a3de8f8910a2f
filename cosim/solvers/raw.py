"""What every solver hands back (``RawRun``), and the words for a diverged state."""
from __future__ import annotations

import time as clock
from dataclasses import dataclass
from typing import Callable, Sequence

from cosim.core.errors import CosimError, DivergenceError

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

    def stopped_by(self, error: Exception, name_failure: Callable[[Exception], CosimError]
                   ) -> None:
        """The run ended early: diverged, or failed (a float error in a block's equations
        becomes the failure ``name_failure`` makes of it, naming the block and time)."""
        if isinstance(error, DivergenceError):
            self.status, self.error = "diverged", error
        elif isinstance(error, CosimError):
            self.status, self.error = "failed", error
        else:
            self.status, self.error = "failed", name_failure(error)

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
