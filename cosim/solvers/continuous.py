"""The continuous master (the default coupling), on the interpreted engine.

One communication step from t_k to t_k+1 = t_k + h (docs/master.md has a picture):

1. every block's outputs at t_k in evaluation order, recorded (a sampled block only at its
   sample instants; in between it holds its outputs);
2. the blocks that step themselves (co-simulation FMUs) take their step over [t_k, t_k+1]
   with the mean of their extrapolated inputs; sampled blocks at a sample instant advance
   their state to the next instant with their inputs held;
3. the continuous system (every other block: those with continuous state, and the
   fed-through blocks between them) is integrated as one ODE by the method (RK4, with
   ``substeps`` steps): at every stage the fed-through outputs are evaluated again at the
   stage's time and state, sampled blocks' outputs held, and a stepped block's outputs
   extrapolated from past communication points (``cosim.solvers.extrapolation``).

The generated and compiled engines write the same scheme as code; all three give the same
numbers. ``cosim.solvers.interpreted`` keeps the held-input couplings (Jacobi, Gauss-Seidel).
"""
from __future__ import annotations

import logging
import time as clock

from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import CosimError, DivergenceError, SimulationError, StoppedInsideStep
from cosim.core.mathops import FLOAT_MATH
from cosim.core.methods import RK4
from cosim.solvers.events import EventIntegrator
from cosim.solvers.extrapolation import Extrapolator
from cosim.solvers.implicit import ImplicitIntegrator
from cosim.solvers.plan import (
    Roles,
    block_roles,
    build_plan,
    evaluate_step,
    evaluation_steps,
    initial_buffers,
    locate_failure,
    steps_of,
)
from cosim.solvers.raw import Progress, RawRun, divergence_message
from cosim.solvers.steppers import make_stepper
from cosim.solvers.stiffness import stiff_mode, stiffness_warning

LOG = logging.getLogger(__name__)


def simulate_continuous(diagram: Diagram, wiring: Wiring,
                        recorded: list[tuple[int, int, slice]] | None = None,
                        progress: Progress | None = None) -> RawRun:
    """Run the diagram with the continuous coupling; never raises for a failure midway."""
    settings = diagram.settings
    n_steps, bound = settings.steps, settings.divergence_bound
    every = settings.record_every
    master = ContinuousMaster(diagram, wiring)
    times: list[float] = []
    records: list[list] = []
    run = RawRun(time=times, records=records)
    stride = max(1, n_steps // 100)
    started = clock.perf_counter()
    t = settings.t_start
    try:
        for k in range(n_steps + 1):
            t = master.evaluate(k)
            if k % every == 0 or k == n_steps:
                times.append(t)
                records.append(master.values[:])
            if k == n_steps:
                break
            try:
                master.step(k)
            except StoppedInsideStep as stop:        # a last, shorter step to the FMU's time
                master.step_at(t, stop.at - t)
                master.evaluate_at(stop.at)
                times.append(stop.at)
                records.append(master.values[:])
                raise
            master.check_divergence(bound, t + settings.step)
            if progress is not None and k % stride == 0:
                progress(k / n_steps)
    except (Exception, KeyboardInterrupt) as error:  # a block raised, or Ctrl-C / SIGTERM
        run.stopped_by(error, master.failure, time=master.time)
    del times[len(records):]      # an interrupt between the two appends: the pairs only
    return run.finish(started, progress)


def warn_if_stiff(diagram: Diagram, wiring: Wiring, states: list[float], t: float) -> None:
    """After a generated run that ended at t (s) with the blocks' states ``states`` (flat,
    in block order): the stiffness estimate of ``ContinuousMaster.check_stiffness`` there
    (the generated loop has no check of its own within the run)."""
    master = ContinuousMaster(diagram, wiring)
    if master.stiffness_due is None:
        return
    start = 0
    for i, block in enumerate(wiring.blocks):
        size = block.state_size
        master.x[i] = states[start:start + size]
        start += size
    try:
        master.evaluate_at(t, every_block=True)
        for block in master.stepped:            # their outputs held at t for the probes
            block.outputs.push(t, [e for port in master.values[block.index] for e in port])
        master.check_stiffness(t, master.system.start(t))
    except Exception as error:       # an estimate: never the run's failure  # noqa: BLE001
        LOG.debug("no stiffness estimate at t = %g s: %s", t, error)


def locate_step_failure(diagram: Diagram, wiring: Wiring, x: list[list[float]],
                        k: int) -> SimulationError | None:
    """Redo step k from the states x with the blocks' own methods, to learn which block
    fails and when (the generated and compiled engines only know that the step failed)."""
    settings = diagram.settings
    if settings.coupling != "continuous":
        return locate_failure(wiring, x, settings.t_start + k * settings.step, settings.step,
                              settings.substeps)
    master = ContinuousMaster(diagram, wiring)
    master.x[:] = [list(v) for v in x]
    try:
        master.evaluate(k, every_block=True)
        master.step(k)
    except CosimError as error:
        return error if isinstance(error, SimulationError) else None
    except Exception as error:                      # whatever a block raised
        return master.failure(error)
    return None


class ContinuousMaster:
    """The continuous coupling's state and its two moves: evaluate at a communication
    point, and step to the next one (see the module docstring)."""

    def __init__(self, diagram: Diagram, wiring: Wiring,
                 discrete: list[list[float]] | None = None):
        settings = diagram.settings
        self.h, self.t_start, self.substeps = settings.step, settings.t_start, settings.substeps
        self.names = wiring.names
        roles = self.roles = block_roles(diagram, wiring)
        blocks = wiring.blocks
        for i in roles.continuous:        # first: the plan binds their (fast) stage calls
            if blocks[i].joins_continuous_system:
                blocks[i].join_continuous_system()
        plan = self.plan = build_plan(wiring, None, discrete=discrete)
        self.x, self.values, self.inputs = initial_buffers(blocks)
        self.system = _ContinuousSystem(wiring, plan, roles, self)
        self.sampled = [(i, period, offset,
                         make_stepper(blocks[i], period * self.h, self.substeps),
                         plan.sources[i]) for i, period, offset in roles.sampled]
        self.stepped = [_SteppedBlock(i, blocks[i], plan.sources[i], roles.extrapolation[i],
                                      self.values) for i in roles.stepped]
        self.system.stepped = self.stepped
        self.joined = [i for i in roles.integrated if blocks[i].joins_continuous_system]
        #: simulation.method bdf | radau: scipy's implicit integration instead of RK4
        self.implicit = diagram.settings.implicit_method
        self.tolerances = (diagram.settings.rtol, diagram.settings.atol)
        #: the continuous system's right-hand side changes only with t and its state (no
        #: stepped or sampled block feeding it): an implicit solver goes on across points
        self.autonomous = not (self.stepped or self.sampled or roles.discrete)
        self.events = _SystemEvents(self, blocks) if self.joined else None
        self.implicit_system = _ImplicitSystem(self) if self.implicit and not self.joined \
            and roles.integrated else None
        self.held = {i for i, _, _ in roles.sampled} | set(roles.discrete)
        #: RK4: the stiffness estimate after steps 1, 10, 100, ... until it warns once
        #: (not for the error estimate's runs at other steps: ``error_estimate._with_step``)
        self.stiffness_due = 1 if roles.integrated and not self.implicit \
            and not getattr(diagram, "estimating", False) else None
        self.steps_taken = 0
        self.every = evaluation_steps(wiring, plan)
        self.checked = roles.integrated + [i for i in self.held if blocks[i].state_size]
        self.now: set[int] = set()
        self.current = -1                 # the block being evaluated, for failures
        self.time = self.t_start          # the time it is evaluated at

    def evaluate(self, k: int, every_block: bool = False) -> float:
        """Every block's outputs at communication point k (sampled ones at their instants);
        returns t_k."""
        t = self.t_start + k * self.h
        self.now = self.instants(k)
        self.evaluate_at(t, every_block=every_block or k == 0)
        return t

    def instants(self, k: int) -> set[int]:
        """The sampled blocks whose sample instant communication point k is."""
        return {i for i, period, offset, _, _ in self.sampled if _instant(k, period, offset)}

    def evaluate_at(self, t: float, every_block: bool = False) -> None:
        """Every block's outputs at t, a sampled block only at its instants (``now``)."""
        x, values, inputs, held, now = self.x, self.values, self.inputs, self.held, self.now
        self.time = t
        m = FLOAT_MATH
        for i, out, src in self.every:
            if i in held and i not in now and not every_block:
                continue
            self.current = i
            evaluate_step(i, out, src, m, t, x, values, inputs)

    def step(self, k: int) -> None:
        """From communication point k (just evaluated) to k + 1."""
        self.step_at(self.t_start + k * self.h, self.h)

    def step_at(self, t: float, h: float) -> None:
        """From t (just evaluated; sampled blocks at their instants ``now``) to t + h (s)."""
        x, values = self.x, self.values
        for block in self.stepped:
            self.current = block.index
            block.step(t, h)
        for i, _, _, step, src in self.sampled:
            if i in self.now:
                self.current = i
                x[i] = step(t, x[i], [values[b][p][e] for b, p, e in src])
        self.integrate(t, h)

    def integrate(self, t: float, h: float) -> None:
        """The continuous system from t (its outputs just evaluated) over h (s)."""
        if self.events is not None:
            self.system.finish(self.events.advance(t, h, self.system.start(t)))
            return
        if self.implicit_system is not None:
            self.system.finish(self.implicit_system.advance(t, h, self.system.start(t)))
            return
        state = self.rk4(t, h, self.substeps)
        self.system.finish(state)
        self.steps_taken += 1
        if self.steps_taken == self.stiffness_due:
            self.check_stiffness(t + h, state)

    def check_stiffness(self, t: float, state: list[float]) -> None:
        """Warn (once) if the continuous system at (t, state) is stiff for RK4 at its step
        (``cosim.solvers.stiffness``); next check after ten times as many steps. The
        probes leave the blocks' states as they were (the next point evaluates every
        output again)."""
        dt = self.h / self.substeps
        mode = stiff_mode(self.system.derivatives, t, state, dt)
        self.system.finish(state)
        self.system.t_now = None
        if mode is None:
            self.stiffness_due = 10 * self.stiffness_due
            return
        self.stiffness_due = None
        names = [self.names[i] for i, _, _, _, _ in self.system.integrated]
        what = "the continuous system (" + ", ".join(names[:4]) + (", ..." if len(names) > 4
                                                                   else "") + ")"
        self.stiffness = stiffness_warning(mode, t, dt, what)
        LOG.warning("%s", self.stiffness)

    def rk4(self, t: float, h: float, steps: int) -> list[float]:
        """``steps`` RK4 steps of h / steps over the continuous system from t (its outputs
        just evaluated at the blocks' states): the stacked state at t + h, not yet put back
        into the blocks."""
        dt = h / steps
        state = self.system.start(t)
        for j in range(steps):
            state = RK4.step(self.system.derivatives, t + j * dt, state, dt)
        return state

    def check_divergence(self, bound: float, t: float) -> None:
        """DivergenceError naming the first block whose state is NaN or beyond the bound
        at t (s)."""
        for i in self.checked:
            xi = self.x[i]
            if not (max(xi) < bound and min(xi) > -bound and sum(xi) == sum(xi)):
                raise DivergenceError(divergence_message(xi, bound), block=self.names[i],
                                      time=t)

    def failure(self, error: Exception) -> SimulationError:
        """A float error raised by a block's equations, as a failure naming the block."""
        name = self.names[self.current] if self.current >= 0 else None
        return SimulationError(f"{type(error).__name__}: {error}", block=name, time=self.time)


def _instant(k: int, period: int, offset: int) -> bool:
    """Communication point k is a sample instant of a block sampled every ``period``
    steps from step ``offset``."""
    return k >= offset and (k - offset) % period == 0


class _ContinuousSystem:
    """The continuous blocks as one ODE over their stacked states: f(t, X) -> dX/dt."""

    def __init__(self, wiring: Wiring, plan, roles: Roles, master: "ContinuousMaster"):
        blocks = wiring.blocks
        continuous = set(roles.continuous)
        self.stage_steps = steps_of(evaluation_steps(wiring, plan), continuous)
        self.integrated = []
        start = 0
        for i in roles.integrated:
            size = blocks[i].state_size
            self.integrated.append((i, start, start + size, plan.derivatives[i],
                                    plan.sources[i]))
            start += size
        self.master = master
        self.x, self.values, self.inputs = master.x, master.values, master.inputs
        self.stepped: list[_SteppedBlock] = []
        self.t_now: float | None = None       # the point the output buffers hold, if any
        self.state_now: list[float] = []

    def start(self, t: float) -> list[float]:
        """The stacked state at communication point t, whose outputs are just evaluated."""
        self.t_now = t
        self.state_now = [v for i, _, _, _, _ in self.integrated for v in self.x[i]]
        return self.state_now

    def finish(self, state: list[float]) -> None:
        """Put the stacked state back into the blocks' states."""
        for i, a, b, _, _ in self.integrated:
            self.x[i] = state[a:b]

    def derivatives(self, t: float, state: list[float]) -> list[float]:
        """dX/dt at (t, X): the continuous blocks' outputs at (t, X), then their derivatives.

        At the communication point itself, while the buffers still hold its outputs (until
        any other point is evaluated), they are used as they are (the same numbers: nothing
        is recomputed)."""
        x, values, inputs, m = self.x, self.values, self.inputs, FLOAT_MATH
        master = self.master
        master.time = t
        if not (t == self.t_now and state == self.state_now):
            for i, a, b, _, _ in self.integrated:
                x[i] = state[a:b]
            for block in self.stepped:
                values[block.index] = block.outputs_at(t)
            for i, out, src in self.stage_steps:
                master.current = i
                evaluate_step(i, out, src, m, t, x, values, inputs)
            self.t_now = None                 # the buffers hold another point now
        derivatives: list[float] = []
        for i, _, _, derivative, src in self.integrated:
            master.current = i
            derivatives += derivative(m, t, x[i], [values[b][p][e] for b, p, e in src])
        return derivatives


class _SystemEvents:
    """The continuous system as the ``ContinuousModel`` of ``EventIntegrator``, for diagrams
    where model-exchange FMUs joined it: their state events are located for the whole
    system (regula falsi on the RK4 step from its start), their time events cut the step,
    and an event is handled in every joined FMU at once (an FMU without one iterates and
    leaves its states as they are)."""

    def __init__(self, master: "ContinuousMaster", blocks):
        self.master, self.system = master, master.system
        self.members = [(i, blocks[i]) for i in master.joined]
        self.slices = {i: (a, b) for i, a, b, _, _ in master.system.integrated}
        self.sources = {i: src for i, _, _, _, src in master.system.integrated}
        first = blocks[master.joined[0]]
        names = ", ".join(master.names[i] for i in master.joined)
        if master.implicit:
            self.integrator = ImplicitIntegrator(self, master.implicit, *master.tolerances,
                                                 block=names)
        else:
            self.integrator = EventIntegrator(self, master.substeps, first.p.event_tolerance,
                                              block=names)
        self.started = False

    def advance(self, t: float, h: float, state: list[float]) -> list[float]:
        integrator = self.integrator
        if not self.started:
            integrator.start(t, state, self._next_time())
            self.started = True
        integrator.x = list(state)
        jumps = len(integrator.event_times)
        self._input_events(t)
        if self.master.implicit:
            same = self.master.autonomous and len(integrator.event_times) == jumps
            x = integrator.advance(t, h, same_inputs=same)
        else:
            x = integrator.advance(t, h)
        for _, block in self.members:
            block.step_ended()
        return x

    def _input_events(self, t: float) -> None:
        """FMUs whose discrete inputs changed at communication point t set them in event
        mode; the system continues from the states after (they may jump)."""
        values = self.system.values
        changed = [(i, block) for i, block in self.members if block.pending_input_event(
            [values[b][p][e] for b, p, e in self.sources[i]])]
        if not changed:
            return
        x = self.integrator.x
        for i, block in changed:
            a, b = self.slices[i]
            x[a:b], block.next_event_time = block.input_event(t, x[a:b])
        self.system.t_now = None    # the FMUs' states and outputs may have changed
        self.integrator.jumped(t, x, self._next_time())

    def _next_time(self) -> float | None:
        times = [b.next_event_time for _, b in self.members if b.next_event_time is not None]
        return min(times) if times else None

    # -- ContinuousModel ---------------------------------------------------------------
    def state_derivatives(self, t: float, x: list[float]) -> list[float]:
        return self.system.derivatives(t, x)

    def indicators(self, t: float, x: list[float]) -> list[float]:
        self.system.derivatives(t, x)            # every input and state set at (t, x)
        z: list[float] = []
        for i, block in self.members:
            a, b = self.slices[i]
            z += block.indicators(t, x[a:b])
        return z

    def step_completed(self) -> bool:
        return any([block.step_completed() for _, block in self.members])

    def handle_event(self, t: float, x: list[float]) -> tuple[list[float], float | None]:
        x = list(x)
        for i, block in self.members:
            a, b = self.slices[i]
            block.indicators(t, x[a:b])
            new, block.next_event_time = block.handle_event(t, x[a:b])
            x[a:b] = new
            block.integrator.event_times.append(t)
        self.system.t_now = None    # the FMUs' discrete states changed: so may the outputs
        return x, self._next_time()


class _ImplicitSystem:
    """The continuous system of native blocks only (no model-exchange FMU joined) as the
    ``ContinuousModel`` of ``ImplicitIntegrator`` (``simulation.method: bdf | radau``):
    no event indicators, no events."""

    def __init__(self, master: "ContinuousMaster"):
        self.system = master.system
        self.autonomous = master.autonomous
        self.integrator = ImplicitIntegrator(self, master.implicit, *master.tolerances)
        self.started = False

    def advance(self, t: float, h: float, state: list[float]) -> list[float]:
        integrator = self.integrator
        if not self.started:
            integrator.start(t, state, None)
            self.started = True
        integrator.x = list(state)
        return integrator.advance(t, h, same_inputs=self.autonomous)

    def state_derivatives(self, t: float, x: list[float]) -> list[float]:
        return self.system.derivatives(t, x)

    def indicators(self, t: float, x: list[float]) -> list[float]:
        return []

    def step_completed(self) -> bool:
        return False

    def handle_event(self, t: float, x: list[float]) -> tuple[list[float], float | None]:
        return list(x), None


class _SteppedBlock:
    """A block that steps itself, with the extrapolation of its outputs and inputs."""

    def __init__(self, index: int, block, sources, order: int, values: list):
        self.index, self.block, self.sources, self.values = index, block, sources, values
        self.input_sizes = [port.size for port in block.input_ports]
        self.output_sizes = [port.size for port in block.output_ports]
        self.outputs = Extrapolator(order)
        self.inputs = Extrapolator(order)
        self.held = block.held_inputs()       # given as they are at t: discrete inputs
        self.held_outputs = block.held_outputs()     # and held within the step

    def step(self, t: float, h: float) -> None:
        """Take the block's step from t over h (s), its inputs the predicted mean, the held
        ones their value at t (the block holds its own state)."""
        values = self.values
        now = [e for b, p, elements in self.sources for e in values[b][p][elements]]
        if not (self.outputs.times and self.outputs.times[0] == t):  # (again from t: the
            self.outputs.push(t, [e for port in values[self.index] for e in port])  # last,
            self.inputs.push(t, now)                                 # shorter step)
        inputs = list(self.inputs.mean(t, h))
        for k in self.held:
            inputs[k] = now[k]
        self.block.advance(t, h, _ports(inputs, self.input_sizes))

    def outputs_at(self, t: float) -> list[list[float]]:
        """The block's outputs as predicted at t (s), one list per port; the held ones
        (discrete) as they were at the communication point."""
        predicted = self.outputs.at(t)
        if self.held_outputs:
            predicted, last = list(predicted), self.outputs.values[0]
            for k in self.held_outputs:
                predicted[k] = last[k]
        return _ports(predicted, self.output_sizes)


def _ports(flat: list[float], sizes: list[int]) -> list[list[float]]:
    """A flat list cut into one list per port."""
    result, start = [], 0
    for size in sizes:
        result.append(flat[start:start + size])
        start += size
    return result
