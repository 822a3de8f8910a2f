"""The continuous master with its communication step adapted to an error estimate.

``simulation.step_control: {tolerance, min_step, max_step}``. Results stay on the output
grid t_k = t_start + k ``step``: a step never crosses an output point, so ``max_step`` is
at most ``step``, and sampled blocks (whose instants are output points) are untouched.
Each step from t over h (the continuous master's step, ``cosim.solvers.continuous``) is
judged by the larger of two estimates, each scaled by tolerance (1 + |value|):

- the continuous system's local error, by step doubling: the step is taken once over h and
  twice over h/2; their difference / 15 is the error of RK4 over h/2 twice (the result
  kept);
- for each co-simulation FMU, the extrapolation defect: its output at t + h after its
  doStep against the output its extrapolation predicted there.

A step whose error exceeds 1 is rolled back (the native states, the extrapolation
histories, and each FMU's state by fmi2GetFMUstate / fmi3GetFMUState) and retried with a
smaller h; a step is accepted anyway at ``min_step``. Where an FMU cannot get and set its
state, steps cannot be rolled back: they are adapted forward only (the next step is made
smaller) and the summary says so. The next step is h min(4, max(0.2, 0.9 error^(-1/5))).
Runs on the interpreted engine.
"""
from __future__ import annotations

import copy
import time as clock
from dataclasses import dataclass, field

from cosim.core.diagram import Diagram, Wiring
from cosim.solvers.continuous import ContinuousMaster
from cosim.solvers.raw import Progress, RawRun

#: how much the step may grow and shrink at once, and the safety factor
GROWTH, SHRINK, SAFETY = 4.0, 0.2, 0.9


@dataclass
class StepStatistics:
    """What the step control did, for the summary."""

    accepted: int = 0
    rejected: int = 0
    smallest: float = float("inf")
    largest: float = 0.0
    rollback: str = "native and FMU states"
    forward_only: list[str] = field(default_factory=list)

    def summary(self, tolerance: float) -> dict:
        return {"tolerance": tolerance, "steps": self.accepted, "rejected": self.rejected,
                "smallest_step": self.smallest if self.accepted else None,
                "largest_step": self.largest if self.accepted else None,
                "rollback": self.rollback}


def simulate_step_controlled(diagram: Diagram, wiring: Wiring,
                             recorded: list[tuple[int, int, slice]] | None = None,
                             progress: Progress | None = None) -> RawRun:
    """Run with the adapted step; never raises for a failure midway."""
    settings = diagram.settings
    control = settings.step_control
    grid_step, n_points = settings.step, settings.steps
    largest = control.max_step if control.max_step is not None else grid_step
    smallest = control.min_step if control.min_step is not None else grid_step * 1e-6
    master = ContinuousMaster(diagram, wiring)
    stats = StepStatistics()
    unsaved = [wiring.names[b.index] for b in master.stepped
               if not wiring.blocks[b.index].can_save_state()]
    if unsaved:
        stats.rollback = (f"forward only: {', '.join(unsaved)} cannot save its state, so "
                          f"a step is never redone, the next one is made smaller")
    else:                       # a step may be redone: FMUs are told (doStep's flag)
        for b in master.stepped:
            getattr(wiring.blocks[b.index], "allow_rollback", lambda: None)()
    times: list[float] = []
    records: list[list] = []
    run = RawRun(time=times, records=records)
    started = clock.perf_counter()
    t, k, h = settings.t_start, 0, largest
    try:
        t = master.evaluate(0)
        times.append(t)
        records.append(master.values[:])
        while k < n_points:
            grid_next = settings.t_start + (k + 1) * grid_step
            h = min(h, largest)
            lands = t + h >= grid_next - 1e-9 * grid_step
            if lands:
                h = grid_next - t
            elif t + 2.0 * h > grid_next:        # two even steps, not one and a sliver
                h = 0.5 * (grid_next - t)
            snapshot = _Snapshot(master, wiring, unsaved)
            error = _attempt(master, t, h, grid_next if lands else None, k + 1 if lands
                             else None, control.tolerance)
            if error > 1.0 and h > smallest and not unsaved:
                snapshot.restore(master, wiring)
                stats.rejected += 1
                h *= max(SHRINK, SAFETY * error ** -0.2)
                continue
            snapshot.discard(wiring)
            stats.accepted += 1
            stats.smallest, stats.largest = min(stats.smallest, h), max(stats.largest, h)
            master.check_divergence(settings.divergence_bound, grid_next if lands else t + h)
            if lands:
                k += 1
                t = grid_next
                if k % settings.record_every == 0 or k == n_points:
                    times.append(t)
                    records.append(master.values[:])
                if progress is not None and k % max(1, n_points // 100) == 0:
                    progress(k / n_points)
            else:
                t = t + h
            h *= min(GROWTH, max(SHRINK, SAFETY * error ** -0.2)) if error > 0 else GROWTH
    except (Exception, KeyboardInterrupt) as failure:   # a block raised, or Ctrl-C / SIGTERM
        run.stopped_by(failure, master.failure, time=t)
    del times[len(records):]      # an interrupt between the two appends: the pairs only
    run.step_control = stats.summary(control.tolerance)
    return run.finish(started, progress)


def _attempt(master: ContinuousMaster, t: float, h: float, grid_point: float | None,
             k_next: int | None, tolerance: float) -> float:
    """Take the step from t over h (s) and return its scaled error (<= 1: acceptable).
    Afterwards every output is evaluated at t + h (at an output point, k_next)."""
    x, values = master.x, master.values
    for block in master.stepped:
        master.current = block.index
        block.step(t, h)
    # what the continuous blocks were shown at t + h (the history now ends at t)
    predicted = [block.outputs.at(t + h) if len(block.outputs.times) > 1 else None
                 for block in master.stepped]
    for i, _, _, step, src in master.sampled:
        if i in master.now:
            master.current = i
            x[i] = step(t, x[i], [values[b][p][e] for b, p, e in src])
    error = _doubled_integration(master, t, h, tolerance)
    if k_next is not None:
        master.now = master.instants(k_next)
        master.evaluate_at(grid_point)
    else:
        master.now = set()
        master.evaluate_at(t + h)
    for block, guess in zip(master.stepped, predicted):
        if guess is None:
            continue
        actual = [e for port in values[block.index] for e in port]
        for a, g in zip(actual, guess):
            error = max(error, abs(a - g) / (tolerance * (1.0 + abs(a))))
    return error


def _doubled_integration(master: ContinuousMaster, t: float, h: float,
                         tolerance: float) -> float:
    """The continuous system over h twice as two halves (kept) and once whole; the scaled
    local error of the halves, |halves - whole| / 15 (RK4's 2^4 - 1)."""
    system = master.system
    start = system.start(t)
    if not start:
        return 0.0
    saved_values = master.values[:]
    saved_inputs = master.inputs[:]
    whole = master.rk4(t, h, master.substeps)
    master.values[:], master.inputs[:] = saved_values, saved_inputs   # outputs at (t, X)
    system.finish(start)
    state = master.rk4(t, h, 2 * master.substeps)     # the two halves, substeps each
    system.finish(state)
    return max((abs(a - b) / 15.0 / (tolerance * (1.0 + abs(a)))
                for a, b in zip(state, whole)), default=0.0)


class _Snapshot:
    """What a rolled-back step restores: native states, outputs, extrapolation histories,
    each FMU's own state."""

    def __init__(self, master: ContinuousMaster, wiring: Wiring, unsaved: list[str]):
        self.x = [list(v) for v in master.x]
        self.values, self.inputs, self.now = master.values[:], master.inputs[:], set(master.now)
        self.histories = [copy.deepcopy((b.outputs.times, b.outputs.values, b.inputs.times,
                                         b.inputs.values)) for b in master.stepped]
        self.fmu_states = [] if unsaved else [
            (b.index, wiring.blocks[b.index].save_state()) for b in master.stepped]

    def restore(self, master: ContinuousMaster, wiring: Wiring) -> None:
        master.x[:] = [list(v) for v in self.x]
        master.values[:], master.inputs[:] = self.values[:], self.inputs[:]
        master.now = set(self.now)
        for block, (ot, ov, it, iv) in zip(master.stepped, self.histories):
            block.outputs.restore(list(ot), list(ov))
            block.inputs.restore(list(it), list(iv))
        for index, saved in self.fmu_states:
            wiring.blocks[index].restore_state(saved)
        self.discard(wiring)

    def discard(self, wiring: Wiring) -> None:
        for index, saved in self.fmu_states:
            wiring.blocks[index].discard_state(saved)
        self.fmu_states = []
