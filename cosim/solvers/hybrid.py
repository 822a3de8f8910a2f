"""The hybrid master: the continuous master with discrete states, sample instants, time
events and zero crossings (the blocks' hybrid contract, ``cosim.core.hybrid``).

The run goes from point to point; a segment ends at the next of: the communication grid
point t_start + k h, a discrete block's sample instant (``cosim.solvers.discrete``), a
block's time event (``next_time_event``): each landed on exactly, the step cut there. Over
a segment the continuous system is integrated as on the continuous master (RK4 with
``substeps`` steps; a full grid step gives the continuous master's numbers). At its end
the zero crossings are compared with the sides they were on (``cosim.solvers.crossings``);
if one is an event, it is located by the Illinois search of ``cosim.solvers.events``
(re-integrating from the segment's start) to ``event_tolerance`` seconds, and the segment
ends just after it. At a point, in this order (docs/master.md):

1. the events, if any: the outputs just before are recorded; the time events first, then
   the zero crossings, call ``on_event``; the ``Reset``s are applied; the outputs are
   evaluated again; crossings that fire because of it iterate (``max_event_iterations``);
2. the outputs, discrete blocks at their instants: ``outputs(m, t_k, x, u(t_k), d_k)``
   (recorded: the row after the event, or the grid's row);
3. the discrete updates ``d = update(m, t_k, x, u(t_k), d_k)``, held blocks (the
   ``sample_time`` option) stepped.

A ``Reset(stop=True)`` ends the run after step 1 (status "stopped"). A block's events
closer than ``min_event_interval`` x max(1, |t|) s apart, an event iteration that does not
settle, or more than ``MAX_EVENTS_PER_STEP`` events within one communication step are a
SimulationError naming the block and time (chattering or Zeno); the results up to there
are kept, with the events (``RawRun.events``: time, block, kind, function).

What an FMU exporter of a hybrid block will need is on the master and the contract: the
crossings in one flat list (``crossings.crossings``: block, name, direction: the event
indicators), the sample clocks (``clocks``: period and offset, FMI 3 clocks or time
events), the next instant or time event (``upcoming``: nextEventTime), the states ``x``
and ``d``, and ``begin``/``advance`` to run the loop point by point (a CS doStep would run
``advance`` to its end with its inputs held).
"""
from __future__ import annotations

import math
import time as clock

from cosim.core.block import AFTER_EVENTS, BEFORE_EVENTS
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import SimulationError
from cosim.core.mathops import FLOAT_MATH
from cosim.core.methods import RK4
from cosim.solvers.continuous import ContinuousMaster
from cosim.solvers.crossings import Crossing, CrossingSet
from cosim.solvers.discrete import coincident, sample_clocks
from cosim.solvers.events import locate_crossing
from cosim.solvers.hybrid_events import MAX_EVENTS_PER_STEP, EventHandling  # noqa: F401
from cosim.solvers.hybrid_fmus import SteppedFmus
from cosim.solvers.hybrid_me import JoinedFmus
from cosim.solvers.hybrid_steps import AdaptiveSegments
from cosim.solvers.plan import evaluate_step
from cosim.solvers.raw import Progress, RawRun


class HybridMaster(EventHandling, ContinuousMaster):
    """The continuous master's buffers and equations, with ``d``, clocks and crossings."""

    def __init__(self, diagram: Diagram, wiring: Wiring):
        blocks = wiring.blocks
        self.d = [list(b.initial_discrete_state) for b in blocks]
        super().__init__(diagram, wiring, discrete=self.d)
        settings = diagram.settings
        self.blocks = blocks
        self.n_steps = settings.steps
        self.record_every = settings.record_every
        self.bound = settings.divergence_bound
        self.tolerance = settings.event_tolerance
        self.max_iterations = settings.max_event_iterations
        self.min_interval = settings.min_event_interval
        self.clocks = sample_clocks(diagram, wiring, self.roles.clocked)
        self.timed = [i for i, b in enumerate(blocks) if b.has_time_events]
        self.watchers = [i for i, b in enumerate(blocks) if b.watches_input_jumps]
        self.next_time: dict[int, float | None] = {}
        native = [Crossing(i, self.names[i], c.name, c.direction)
                  for i, b in enumerate(blocks) for c in b.zero_crossing_list]
        self.crossing_blocks = [(i, blocks[i], self.plan.sources[i],
                                 len(blocks[i].zero_crossing_list))
                                for i in dict.fromkeys(c.block for c in native)]
        self.me = JoinedFmus(self)         # model-exchange FMUs: events in this loop
        self.has_me = bool(self.me)
        self.crossings = CrossingSet(native + self.me.crossings(self.names))
        self.events: list[tuple[float, str, str, str]] = []
        self.last_event: dict[int, float] = {}
        self.stop_reason: str | None = None
        self.k = 0                         # the last grid point reached
        self.t = self.t_start              # where the run is
        self.z: list[float] = []           # the crossings' values at t
        self.events_in_step = 0
        self.upcoming = math.inf           # the next sample instant or time event (s)
        self.epoch = 0                     # counts the points where something jumped
        self.probing = False               # the crossing search is probing a time
        self.holds_inputs = False          # the Jacobi coupling's master: True
        self.fmus = SteppedFmus(self.stepped, wiring, self.h, self.t_start)
        self.has_fmus = bool(self.stepped)   # plain flags: tested at every evaluation
        if not self.has_fmus:              # no FMU: the continuous master's, uncalled
            self.evaluate_at = super().evaluate_at
        self.adaptive = (AdaptiveSegments(self, settings.step_control)
                         if settings.step_control is not None else None)
        if self.adaptive is not None:      # the search's probes integrate the same way
            self.integrate_from = self.adaptive.integrate

    # -- evaluating ------------------------------------------------------------------
    def inputs_of(self, i: int) -> list[list[float]]:
        values = self.values
        return [values[b][p][e] for b, p, e in self.plan.sources[i]]

    def crossing_values(self, t: float) -> list[float]:
        """Every crossing's value at t, from the outputs the buffers hold."""
        x, d, m = self.x, self.d, FLOAT_MATH
        z: list[float] = []
        for i, block, src, count in self.crossing_blocks:
            self.current = i
            values = self.values
            got = block.call_zero_crossings(m, t, x[i], [values[b][p][e] for b, p, e in src],
                                            d[i])
            if len(got) != count:
                raise SimulationError(f"zero_crossings returned {len(got)} value(s), but the "
                                      f"block declares {count} crossing(s)",
                                      block=self.names[i], time=t)
            z += [float(v) for v in got]
        if self.has_me:
            z += self.me.indicator_values(t)
        return z

    def evaluate_at(self, t: float, every_block: bool = False) -> None:
        """Every block's outputs at t (held ones at their instants, ``now``); a
        co-simulation FMU's are its own only at the communication point it has reached,
        elsewhere in its step they are extrapolated (as at the continuous master's stages)."""
        if not self.has_fmus or self.fmus.arrived(t):
            super().evaluate_at(t, every_block)
            return
        x, values, inputs, held, now = self.x, self.values, self.inputs, self.held, self.now
        for block in self.stepped:
            values[block.index] = block.outputs_at(t)
        self.time = t
        skip, m = self.fmus.indices, FLOAT_MATH
        for i, out, src in self.every:
            if i in skip or (i in held and i not in now and not every_block):
                continue
            self.current = i
            evaluate_step(i, out, src, m, t, x, values, inputs)

    def evaluate_state(self, t: float, state: list[float]) -> None:
        """The continuous blocks' outputs at t with the stacked state ``state`` (put into
        the blocks' states); held blocks keep theirs, co-simulation FMUs' outputs are
        extrapolated within their step and their own at its end (``evaluate_at``)."""
        system, x, m = self.system, self.x, FLOAT_MATH
        for i, a, b, _, _ in system.integrated:
            x[i] = state[a:b]
        self.time = t
        if self.has_fmus:
            system.t_now = None
            if self.fmus.arrived(t):
                self.now = set()
                self.evaluate_at(t)           # the FMUs' outputs at their step's end
                return
            for block in self.stepped:
                self.values[block.index] = block.outputs_at(t)
        for i, out, src in system.stage_steps:
            self.current = i
            evaluate_step(i, out, src, m, t, x, self.values, self.inputs)
        system.t_now = None

    def integrate_from(self, t: float, state: list[float], h: float) -> list[float]:
        """The stacked state after h (s) from (t, state): RK4 with ``substeps`` steps."""
        dt = h / self.substeps
        for j in range(self.substeps):
            state = RK4.step(self.system.derivatives, t + j * dt, state, dt)
        return state

    # -- the run ---------------------------------------------------------------------
    def begin(self, record) -> None:
        """Everything at t_start: outputs (all blocks), the first sample of the history
        blocks (their time event at t_start, recorded as no event), the first row, then
        the updates."""
        t = self.t_start
        for i in self.timed:
            self.next_time[i] = self._next_time_event(i, t)
        self.now = self.instants(0) | {c.index for c in self.clocks if coincident(c.next, t)}
        self.evaluate_at(t, every_block=True)
        history = [i for i in self.timed if self.blocks[i].history_events]
        if history:                      # their first sample: the input at t_start itself
            self._store_history(t, history)
            self.evaluate_at(t, every_block=True)
        self.z = self.crossing_values(t)
        self.crossings.start(self.z)
        record(t, self.values[:], grid=True)
        self._updates(t, 0)
        self.upcoming = self._upcoming()

    def _upcoming(self) -> float:
        """The next sample instant or time event (s), inf if there is none."""
        return min([c.next for c in self.clocks]
                   + [v for v in self.next_time.values() if v is not None]
                   + ([self.me.next_time()] if self.has_me else []), default=math.inf)

    def advance(self, record) -> bool:
        """One segment and the point it ends at; False once the run is over."""
        t, k = self.t, self.k
        grid = self.t_start + (k + 1) * self.h
        target = min(grid, self.upcoming)
        at_grid = coincident(target, grid)
        if at_grid:
            target = grid
        if self.crossings.at_zero:           # a reset left a crossing at 0: probe it
            probe = t + self.min_interval * max(1.0, abs(t))
            if probe < target:
                target, at_grid = probe, False
            self.crossings.at_zero = []
        if self.has_fmus:
            target, at_grid = self._fmu_segment(t, target, at_grid, grid)
        start = self.system.start(t)
        if self.holds_inputs:
            self.hold_inputs()
        if self.adaptive is not None:
            self.adaptive.begin_segment()
            state = self.adaptive.integrate(t, start, target - t, accepted=True)
        else:
            state = self.integrate_from(t, start, target - t)
        self.evaluate_state(target, state)
        z = self.crossing_values(target) if len(self.crossings) else []
        fired = self.crossings.fired(z)
        if fired:
            target, state, z = self._locate(t, start, target, z)
            at_grid = target == grid         # located at the grid point itself: one point
            if self.has_fmus and not self.fmus.arrived(target):
                self.fmus.roll_back(self, target)
            self.evaluate_state(target, state)
            z = self.crossing_values(target)
            fired = self.crossings.fired(z)
        self.system.finish(state)
        if self.has_fmus:
            self.fmus.discard()
        self.t = target
        if self.has_me:
            self._point(target, z, fired, at_grid, record, self.me.completed())
        else:
            self._point(target, z, fired, at_grid, record)
        if at_grid:
            self.k += 1
            self.events_in_step = 0
            self.check_divergence(self.bound, target)
        return self.stop_reason is None and self.k < self.n_steps

    def hold_inputs(self) -> None:
        """At a segment's start, before it is integrated: nothing here (the held-input
        coupling keeps its inputs: ``cosim.solvers.hybrid_jacobi``)."""

    def _fmu_segment(self, t: float, target: float, at_grid: bool,
                     grid: float) -> tuple[float, bool]:
        """The co-simulation FMUs stepped to the segment's end target, if they are at t; if
        they are ahead (a located event cut their last segment), the segment ends where
        they are at the latest (``cosim.solvers.hybrid_fmus``)."""
        fmus = self.fmus
        if fmus.arrived(t):
            if not coincident(target, t):    # an event located at a grid point: the
                fmus.step(self, t, target)   # segment to it is empty, the FMUs are there
        elif fmus.until < target:
            target = fmus.until
            at_grid = coincident(target, grid)
            if at_grid:
                target = grid
        return target, at_grid

    def _locate(self, t: float, start: list[float], t1: float, z1: list[float]):
        """The earliest crossing event in (t, t1]: (its time, the state and values there)."""
        def probe(tau: float):
            state = self.integrate_from(t, start, tau - t)
            self.probing = True
            try:
                self.evaluate_state(tau, state)
            finally:
                self.probing = False
            return self.crossing_values(tau), state

        def width(b: float) -> float:
            return max(self.tolerance, 4.0 * math.ulp(b))

        b, state, zb = locate_crossing(probe, t, self.z, t1, z1, self.crossings.fired, width)
        if state is None:                    # the segment's end itself
            state = self.integrate_from(t, start, t1 - t)
        return b, state, zb

    def _point(self, t: float, z: list[float], fired: list[int], at_grid: bool,
               record, completed: list[int] = ()) -> None:
        """What happens at the point t the segment ended at (module docstring, 1 to 3);
        ``completed``: the model-exchange FMUs asking for event mode there."""
        if coincident(t, self.upcoming):
            timed = [i for i, v in self.next_time.items() if v is not None and coincident(v, t)]
            clocks = [c for c in self.clocks if coincident(c.next, t)]
            timed_fmus = self.me.timed(t) if self.has_me else []
        else:
            timed, clocks, timed_fmus = [], [], []
        fmu_events = ([(i, "time", "nextEventTime") for i in timed_fmus] +
                      [(i, "step", "completedIntegratorStep") for i in completed
                       if i not in timed_fmus]) if self.has_me else []
        k = self.k + 1 if at_grid else None
        self.now = (self.instants(k) if at_grid else set()) | {c.index for c in clocks}
        history = [i for i in timed if self.blocks[i].history_events]
        loud = [i for i in timed if not self.blocks[i].history_events]
        event = bool(fired or loud or fmu_events)
        watch = bool(self.watchers and (event or self.now))
        if event:
            record(t, self.values[:], grid=False)            # just before the event
        if watch:                            # the inputs before the point's events
            self._watch(t, BEFORE_EVENTS)
        if event:
            self._events(t, z, fired, loud, fmu_events)
        else:
            self.crossings.accept(z)
        if history and not watch:
            self._store_history(t, history)
        if event or self.now or history:   # at a plain grid point evaluate_state did it all
            self.evaluate_at(t)
            if self.has_me and self._input_events(t):
                event = True
            if self.now and len(self.crossings):            # outputs that jumped at an
                z = self.crossing_values(t)                  # instant may fire crossings
                again = self.crossings.fired(z)
                if again:
                    record(t, self.values[:], grid=False)   # just before these events
                    self._events(t, z, again, [])
                    self.evaluate_at(t)
                    event = True
            if watch:                        # the inputs after them, then the samples
                self._watch(t, AFTER_EVENTS)
                if history:
                    self._store_history(t, history)
                    self.evaluate_at(t)
        if event or (at_grid and (k % self.record_every == 0 or k == self.n_steps)):
            record(t, self.values[:], grid=at_grid)
        for i in timed:
            self.next_time[i] = self._next_time_event(i, t)
        if self.stop_reason is None:
            self._updates(t, k)
        if timed or clocks or self.has_me:
            self.upcoming = self._upcoming()
        if event or self.now or history:
            self.epoch += 1                  # x, d or held outputs may have jumped
        if not (event or self.now or history):
            self.z = z
        elif len(self.crossings):
            self.z = self.crossing_values(t)
            self.crossings.accept(self.z)

    def _updates(self, t: float, k: int | None) -> None:
        """The discrete updates of the blocks at their instant t, and the held (sampled)
        blocks' steps at grid point k; after the outputs at t."""
        x, d, m = self.x, self.d, FLOAT_MATH
        for c in self.clocks:
            if coincident(c.next, t):
                i = c.index
                self.current = i
                new = self.blocks[i].update(m, t, x[i], self.inputs_of(i), d[i])
                if len(new) != len(d[i]):
                    raise SimulationError(f"update returned {len(new)} value(s) for a discrete "
                                          f"state of {len(d[i])}", block=self.names[i], time=t)
                d[i] = [float(v) for v in new]
                c.taken()
        if k is None:
            return
        for i, _, _, step, src in self.sampled:
            if i in self.now:
                self.current = i
                x[i] = step(t, x[i], [self.values[b][p][e] for b, p, e in src])


def simulate_hybrid(diagram: Diagram, wiring: Wiring,
                    recorded: list[tuple[int, int, slice]] | None = None,
                    progress: Progress | None = None, master=None,
                    prepare=None) -> RawRun:
    """Run a diagram with hybrid blocks on the interpreted engine (or on ``master``, a
    HybridMaster class: the monolithic one); never raises for a failure midway (the rows
    and events up to it are kept). ``prepare(master)``, if given, is called on the master
    before the run (the generated engine's hook)."""
    master = (master or HybridMaster)(diagram, wiring)
    if prepare is not None:
        prepare(master)
    times: list[float] = []
    records: list[list] = []
    run = RawRun(time=times, records=records)
    run.events = master.events
    stride = max(1, master.n_steps // 100)
    started = clock.perf_counter()

    def record(t: float, values: list, grid: bool) -> None:
        records.append(values)
        times.append(t)

    try:
        master.begin(record)
        while master.advance(record):
            if progress is not None and master.k % stride == 0:
                progress(master.k / master.n_steps)
    except (Exception, KeyboardInterrupt) as error:  # a block raised, or Ctrl-C / SIGTERM
        run.stopped_by(error, master.failure, time=master.time)
    del records[len(times):]
    run.finish(started, progress)
    if master.adaptive is not None:
        run.step_control = master.adaptive.stats.summary(master.adaptive.tolerance)
    if run.error is None and master.stop_reason is not None:
        run.status, run.message = "stopped", master.stop_reason
        run.stop_reason = master.stop_reason
    return run
