"""The monolithic reference: the whole diagram as one ODE, solved by scipy.

All continuous states are stacked into one vector; at each right-hand-side evaluation the
outputs are evaluated in the same order as the master's, with no hold between blocks.
Where every block traces, the right-hand side and the outputs are the generated functions
of ``cosim.solvers.generated.generate_right_hand_side`` (the same operations, without the
per-call overhead: the numbers are identical); otherwise the blocks' own methods.
This is what the co-simulation is measured against: the difference is the price of the
communication step. Methods: scipy's solve_ivp methods (LSODA by default), or ``adams``,
the pure Adams predictor-corrector of ``scipy.integrate.ode('vode')`` the paper used.
"""
from __future__ import annotations

import time as clock
import warnings

import numpy as np
from scipy.integrate import ode, odeint, solve_ivp

from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import CosimError, DiagramError, SimulationError, TracingError
from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.plan import (
    build_plan,
    evaluate_outputs,
    evaluation_steps,
    initial_buffers,
    locate_failure,
)
from cosim.solvers.raw import Progress, RawRun, ended_by, recorded_steps


def _join(block, name: str) -> None:
    """A model-exchange FMU without events joins the stacked system; anything else that
    steps itself is refused (DiagramError)."""
    if not block.joins_continuous_system:
        raise DiagramError(f"block '{name}' steps itself (a co-simulation FMU block) and "
                           f"cannot be part of a monolithic solve; use simulation.solver: "
                           f"cosim, or its model-exchange interface")
    if block.nz or block.next_event_time is not None:
        raise DiagramError(f"block '{name}' is a model-exchange FMU with events (event "
                           f"indicators or time events), which the monolithic solver does "
                           f"not locate; use simulation.solver: cosim")
    if getattr(block, "discrete_inputs", None):
        raise DiagramError(f"block '{name}' is a model-exchange FMU with discrete inputs "
                           f"({', '.join(block.discrete_inputs)}), which are set in event "
                           f"mode, which the monolithic solver does not have; use "
                           f"simulation.solver: cosim")
    block.join_continuous_system()


class StackedSystem:
    """The diagram's right-hand side f(t, X) over the stacked states."""

    def __init__(self, wiring: Wiring, step: float = 1e-3, recorded=None):
        self.wiring = wiring
        self.step = step            # s; used only to name a failing block the master's way
        blocks = wiring.blocks
        for i, block in enumerate(blocks):
            if block.self_stepping:
                _join(block, wiring.names[i])
        self.slices = []
        start = 0
        for block in blocks:
            self.slices.append(slice(start, start + block.state_size))
            start += block.state_size
        self.size = start
        self.failure: SimulationError | None = None   # the first block failure met
        # vode keeps retrying NaN derivatives for its whole step budget: stop it by raising
        self.raise_on_failure = False
        plan = build_plan(wiring, None)
        self.steps = evaluation_steps(wiring, plan)
        self.stateful = [(i, blocks[i].derivatives, self.slices[i], plan.sources[i])
                         for i, block in enumerate(blocks) if block.state_size]
        self.generated = _generated(wiring, recorded or [])

    def initial_state(self) -> np.ndarray:
        return np.array([v for b in self.wiring.blocks for v in b.initial_state], dtype=float)

    def evaluate(self, t: float, X) -> tuple[list, list]:
        """Outputs and inputs of every block at (t, X)."""
        states, values, inputs = initial_buffers(self.wiring.blocks)
        states = [list(X[s]) for s in self.slices]
        evaluate_outputs(self.steps, FLOAT_MATH, t, states, values, inputs)
        return values, states

    def rhs(self, t: float, X) -> np.ndarray:
        """dX/dt; where a block fails, NaN (so the solver stops) and ``failure`` is set."""
        if self.generated is not None:
            try:
                return np.array(self.generated.derivatives(t, X))
            except (ArithmeticError, ValueError):
                pass                        # the blocks' own methods say which failed
        try:
            values, states = self.evaluate(t, X)
            m = FLOAT_MATH
            dX = np.empty(self.size)
            for i, derivatives, s, src in self.stateful:
                dX[s] = derivatives(m, t, states[i], [values[b][p][e] for b, p, e in src])
            return dX
        except Exception as error:         # whatever a block raised
            if self.failure is None:
                self.failure = self.failure_at(t, X, error)
            if self.raise_on_failure:
                raise
            return np.full(self.size, np.nan)

    def failure_at(self, t: float, X, error: Exception) -> SimulationError:
        """The error of the block that fails at (t, X), named as the master names it."""
        if isinstance(error, SimulationError):
            return error
        located = locate_failure(self.wiring, [list(X[s]) for s in self.slices], t, self.step, 1)
        return located or SimulationError(f"{type(error).__name__}: {error}", time=t)


def _generated(wiring: Wiring, recorded):
    """The generated right-hand side, or None where a block does not trace or the diagram
    has an algebraic loop (solved by the blocks' own methods, ``cosim.solvers.algebraic``)."""
    from cosim.solvers.generated import generate_right_hand_side
    if wiring.loops:
        return None
    try:
        return generate_right_hand_side(wiring, recorded)
    except (TracingError, NotImplementedError):
        return None


def simulate_monolithic(diagram: Diagram, wiring: Wiring,
                        recorded: list[tuple[int, int, slice]] | None = None,
                        progress: Progress | None = None) -> RawRun:
    """Solve the diagram as one ODE and record every output on the communication grid
    (``recorded``: the solvers' common signature, unused here)."""
    if any(block.is_hybrid for block in wiring.blocks):
        from cosim.solvers.hybrid_monolithic import simulate_hybrid_monolithic
        return simulate_hybrid_monolithic(diagram, wiring, recorded, progress)
    settings = diagram.settings
    system = StackedSystem(wiring, settings.step, recorded)
    grid = settings.t_start + settings.step * np.arange(settings.steps + 1)
    started = clock.perf_counter()
    run = RawRun(time=[], records=[])
    try:
        states, reached, problem = _integrate(system, settings, grid)
        if system.generated is not None and system.failure is None:
            _record_generated(system, grid, states, recorded, run)
            states = []                 # recorded already
        for t, X in zip(grid[:len(states)], states):
            if system.failure is not None and (t >= system.failure.time
                                               or not np.all(np.isfinite(X))):
                break       # past the failure, or interpolated through its NaN
            try:
                values, _ = system.evaluate(float(t), X)
            except Exception as error:
                system.failure = system.failure_at(float(t), X, error)
                break
            run.time.append(float(t))
            run.records.append(values)
        if system.failure is not None:
            run.status, run.error = "failed", system.failure
        elif problem:
            run.status = "diverged"
            run.error = SimulationError(problem, time=reached)
    except CosimError as error:
        run.status, run.error = "failed", error
    except Exception as error:
        run.status, run.error = ended_by(error, None, run.time[-1] if run.time
                                           else settings.t_start)
    except KeyboardInterrupt as interrupt:      # Ctrl-C or SIGTERM: keep what was solved
        run.status, run.error = ended_by(interrupt, None, run.time[-1] if run.time
                                           else settings.t_start)
    _pairs_only(run)
    _keep_recorded(run, settings)
    run.message = str(run.error) if run.error else ""
    run.wall_time_s = clock.perf_counter() - started
    if progress is not None:
        progress(1.0)
    return run


def _pairs_only(run: RawRun) -> None:
    """After an interrupt between recording a time and its outputs: the pairs only."""
    if run.signals is None:
        del run.time[len(run.records):]
        return
    count = min([len(run.time)] + [len(values) for values in run.signals])
    del run.time[count:]
    run.signals = [values[:count] for values in run.signals]


def _keep_recorded(run: RawRun, settings) -> None:
    """Keep every ``record_every``-th point of the grid (and t_end)."""
    if settings.record_every == 1 or not run.time:
        return
    keep = recorded_steps(len(run.time) - 1, settings.steps, settings.record_every)
    run.time = [run.time[k] for k in keep]
    if run.signals is None:
        run.records = [run.records[k] for k in keep]
    else:
        run.signals = [values[keep] for values in run.signals]


def _record_generated(system: StackedSystem, grid, states, recorded, run: RawRun) -> None:
    """The recorded outputs on the grid, by the generated outputs function; a failure at a
    grid point falls back to the blocks' methods to name the block."""
    from cosim.solvers.generated import split_rows
    rows = []
    for t, X in zip(grid[:len(states)], states):
        try:
            rows.append(system.generated.outputs(float(t), X))
        except (ArithmeticError, ValueError) as error:
            system.failure = system.failure_at(float(t), X, error)
            break
        run.time.append(float(t))
    run.signals = split_rows(rows, recorded, system.wiring)


def _integrate(system: StackedSystem, settings, grid: np.ndarray):
    """States on the grid (possibly cut short), the time reached, and any problem."""
    X0 = system.initial_state()
    bound = settings.divergence_bound
    if system.size == 0:
        return [X0] * len(grid), grid[-1], ""
    max_step = settings.max_step or np.inf
    if settings.method == "LSODA" and system.generated is not None:
        states = _lsoda_on_the_grid(system, settings, grid, X0)
        if states is not None:
            return states, grid[-1], ""
    if settings.method == "adams":
        solver = ode(system.rhs).set_integrator(
            "vode", method="adams", rtol=settings.rtol, atol=settings.atol,
            nsteps=10**7, max_step=0.0 if max_step == np.inf else max_step)
        solver.set_initial_value(X0, grid[0])
        states = [X0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            system.raise_on_failure = True
            for t in grid[1:]:
                try:
                    X = solver.integrate(t)
                except Exception:
                    if system.failure is None:
                        raise
                    return states, system.failure.time, ""
                if not solver.successful():
                    return states, float(solver.t), "the Adams solver failed"
                if not np.all(np.abs(X) < bound):
                    return states, float(t), _bound_problem(X, bound)
                states.append(X.copy())
        return states, grid[-1], ""

    def beyond_bound(t, X):
        return bound - np.max(np.abs(X))
    beyond_bound.terminal = True

    solution = solve_ivp(system.rhs, (grid[0], grid[-1]), X0, method=settings.method,
                         t_eval=grid, rtol=settings.rtol, atol=settings.atol,
                         max_step=max_step, events=beyond_bound)
    states = list(solution.y.T)
    if solution.status == 1:
        return states, float(solution.t_events[0][0]), \
            f"state exceeded the divergence bound {bound:g}"
    if solution.status < 0:
        return states, float(solution.t[-1]) if len(solution.t) else grid[0], solution.message
    return states, grid[-1], ""


def _lsoda_on_the_grid(system: StackedSystem, settings, grid: np.ndarray, X0):
    """LSODA through scipy's ``odeint`` (ODEPACK's LSODA stepping to each grid point in
    Fortran: half the time of ``solve_ivp``'s Python stepping for the paper's diagrams),
    or None when the run is not a plain success (a block failed, a state passed the bound,
    the solver gave up): ``solve_ivp`` then redoes it and locates what happened."""
    derivatives = system.generated.derivatives
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            states, info = odeint(derivatives, X0, grid, rtol=settings.rtol,
                                  atol=settings.atol, hmax=settings.max_step,
                                  mxstep=10**6, full_output=True, tfirst=True)
        except (ArithmeticError, ValueError):
            return None
    if info["message"] != "Integration successful.":
        return None
    if not (np.all(np.isfinite(states)) and np.max(np.abs(states)) < settings.divergence_bound):
        return None
    return list(states)


def _bound_problem(X, bound: float) -> str:
    if np.any(np.isnan(X)):
        return "state became NaN"
    return f"state exceeded the divergence bound {bound:g}"
