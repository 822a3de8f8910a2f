"""Step control on the hybrid master: the continuous system's steps adapted inside each
segment, so a step is never judged across an event.

With ``simulation.step_control: {tolerance, min_step, max_step}`` and hybrid blocks, the
hybrid master (``cosim.solvers.hybrid``) integrates each segment (which already ends at
every grid point, sample instant, time event and located zero crossing) by RK4 steps
whose size is adapted by step doubling, with the error measure of the continuous
master's step control (``cosim.solvers.step_control``): a step over dt is taken once and
as two steps of dt / 2; |difference| / 15 over tolerance (1 + |value|), the largest over
the stacked state, is its error; above 1 it is retried smaller (down to ``min_step``),
the two half steps are kept, the next dt is dt min(4, max(0.2, 0.9 error^(-1/5))).

The search for a crossing integrates from the segment's start to each probe the same way,
each probe from the same first step size, so the values it compares are one function of
the time. A segment starts with the step the last one ended with (at most ``max_step``,
default the communication step). The statistics go to the summary's ``step_control``.
Co-simulation FMUs step over whole segments (their extrapolation defect is not judged).
"""
from __future__ import annotations

from cosim.core.methods import RK4
from cosim.solvers.step_control import GROWTH, SAFETY, SHRINK, StepStatistics


class AdaptiveSegments:
    """The adapted integration of the hybrid master's segments (module docstring)."""

    def __init__(self, master, control):
        self.master = master
        self.tolerance = control.tolerance
        self.largest = control.max_step if control.max_step is not None else master.h
        self.smallest = control.min_step if control.min_step is not None else master.h * 1e-6
        self.first = self.largest          # the step a segment starts with
        self.next_first = self.largest
        self.stats = StepStatistics(rollback="native states (steps inside a segment)")
        self.counting = False

    def begin_segment(self) -> None:
        """A new segment: it starts with the step the last accepted one proposed."""
        self.first = min(self.next_first, self.largest)

    def integrate(self, t: float, state: list[float], span: float,
                  accepted: bool = False) -> list[float]:
        """The stacked state after ``span`` (s) from (t, state); ``accepted``: the
        segment's own integration (counted, and its last step proposed for the next)."""
        f, end = self.master.system.derivatives, t + span
        s, dt = t, self.first
        while end - s > 1e-12 * max(1.0, abs(end)):
            tried = dt
            dt = min(dt, end - s)
            if s + dt > end - 1e-9 * self.master.h:
                dt = end - s
            full = RK4.step(f, s, state, dt)
            half = RK4.step(f, s, state, 0.5 * dt)
            two = RK4.step(f, s + 0.5 * dt, half, 0.5 * dt)
            error = max((abs(a - b) / 15.0 / (self.tolerance * (1.0 + abs(a)))
                         for a, b in zip(two, full)), default=0.0)
            if error > 1.0 and dt > self.smallest:
                if accepted:
                    self.stats.rejected += 1
                dt = max(self.smallest, dt * max(SHRINK, SAFETY * error ** -0.2))
                tried = dt
                continue
            if accepted:
                stats = self.stats
                stats.accepted += 1
                stats.smallest, stats.largest = min(stats.smallest, dt), max(stats.largest, dt)
            cut = dt < tried                 # shortened to land on the segment's end
            state, s = two, s + dt
            proposed = dt * (min(GROWTH, max(SHRINK, SAFETY * error ** -0.2)) if error > 0
                             else GROWTH)
            dt = tried if cut else min(proposed, self.largest)
            if accepted:
                self.next_first = dt
        return state
