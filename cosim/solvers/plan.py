"""What the Python engines compute once from a diagram's wiring, and how they evaluate it.

``build_plan`` binds each block's methods, resolves where each input comes from, and makes
a stepper per stateful block; ``evaluation_steps`` / ``evaluate_outputs`` evaluate every
output at one time in the evaluation order. The interpreted master runs on these; the
monolithic solver uses them as its right-hand side; the generated and compiled engines use
``locate_failure`` to name the block that failed in their loop, by redoing that step here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from cosim.core.block_options import DEFAULT_EXTRAPOLATION, whole_multiple
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import SimulationError
from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.algebraic import LOOP, loop_solvers
from cosim.solvers.steppers import Stepper, make_stepper


@dataclass
class Plan:
    """What the loop runs, computed once from the wiring."""

    outputs: list
    sources: list[tuple]
    schedule: list[int]
    steppers: list[tuple[int, Stepper]]     # in evaluation order
    checked: list[int]                      # blocks whose state is checked for divergence
    derivatives: list = field(default_factory=list)   # each block's, d bound (as outputs)


@dataclass
class Roles:
    """What each block is to the continuous master (``cosim.solvers.continuous``).

    ``continuous`` blocks are evaluated at every stage of the method, and those of them with
    state (``integrated``) are integrated together; ``sampled`` ones (index, period, offset,
    both in communication steps) hold their outputs between sample instants; ``stepped``
    ones (co-simulation FMUs) step themselves, their outputs and inputs extrapolated with
    the order in ``extrapolation``; ``discrete`` ones (blocks with ``update`` and no
    continuous state, hybrid diagrams) are evaluated at their sample instants only
    (``cosim.solvers.discrete``); ``clocked`` ones are every block with ``update`` (the
    discrete ones and those with a continuous state too: continuous blocks whose ``d``
    is updated at their instants and held between)."""

    continuous: list[int]
    integrated: list[int]
    sampled: list[tuple[int, int, int]]
    stepped: list[int]
    extrapolation: dict[int, int] = field(default_factory=dict)
    discrete: list[int] = field(default_factory=list)
    clocked: list[int] = field(default_factory=list)


class CalledBlock(Protocol):
    """A block whose equations do not trace (an imported FMU) but that the generated loop
    can call through the block contract instead of inlining it: one that steps itself
    (``self_stepping``: ``outputs_flat`` and ``advance_flat``, the contract's ``outputs``
    and ``advance`` with values flat, the outputs reading only the ``fed_ports``) or joins
    the continuous system (``joins_continuous_system``: ``outputs`` and ``derivatives``,
    and of the ``ContinuousModel`` of ``cosim.solvers.events`` ``indicators`` and
    ``step_completed``, called after each step of the method). ``has_state_events``: it has event indicators,
    which only the interpreted engine's event integrator locates; ``needs_completed``
    (once started): it wants ``completedIntegratorStep`` after every step."""

    has_state_events: bool
    needs_completed: bool
    fed_ports: list[int]
    called_problem: str | None          # why the generated loop cannot call it, or None

    def outputs_flat(self, t: float, fed: list[float]) -> list[float]: ...

    def advance_flat(self, t: float, h: float, inputs: list[float]) -> None: ...

    def indicators(self, t: float, x: list[float]) -> list[float]: ...

    def step_completed(self) -> bool: ...

    def direct_calls(self) -> dict | None:
        """Once started: the FMI calls ``outputs_flat``/``advance_flat`` reduce to, for the
        generated loop to write inline (``set``/``get``/``step`` bound functions,
        ``component``, ``inputs``/``fed``/``outputs`` buffers as ``{"args", "values"}``,
        ``step_args``, ``names``, ``terminated``, ``last_inputs``, ``fail``), or None to be
        called through its methods (``cosim.fmi.importer.block.CoSimulationFmu``)."""
        ...


def fmu_event_refused(engine: str, name: str, t: float) -> SimulationError:
    """What the generated and compiled loops say when a joined ME FMU asks for event mode
    at completedIntegratorStep (they handle no FMU events)."""
    return SimulationError(f"the FMU asked for event mode at completedIntegratorStep; the "
                           f"{engine} engine handles no FMU events (use simulation.engine: "
                           f"interpreted)", block=name, time=t)


def called_block_problem(diagram: Diagram, wiring: Wiring, i: int) -> str | None:
    """Why the generated loop cannot call block i (whose equations do not trace), or None
    if it can (a ``CalledBlock`` on the continuous coupling)."""
    block, name = wiring.blocks[i], wiring.names[i]
    where = f"block '{name}' ({block.type_name})"
    if not (block.self_stepping or block.joins_continuous_system):
        return f"{where} has no equations to trace and does not step itself"
    coupling = diagram.settings.coupling
    if coupling == "gauss-seidel" or (coupling != "continuous"
                                      and block.joins_continuous_system):
        return (f"{where} does not trace, and the generated {coupling} loop calls FMU "
                f"blocks only on the continuous coupling (co-simulation FMUs also on "
                f"jacobi)")
    problem = getattr(block, "called_problem", None)
    if problem is not None:
        return f"{where} {problem}"
    if block.joins_continuous_system:
        if getattr(block, "has_state_events", True):
            return (f"{where} has event indicators, whose events only the interpreted "
                    f"engine's event integrator locates")
        if diagram.options_of(name).sampled:
            return f"{where} is sampled, which the generated loop does not do for an FMU"
    return None


def block_roles(diagram: Diagram, wiring: Wiring) -> Roles:
    """Each block's role, from its kind and its options (sample_time, extrapolation)."""
    step = diagram.settings.step
    order = list(dict.fromkeys(wiring.schedule))
    sampled, stepped, discrete, extrapolation = [], [], [], {}
    for i in order:
        options = diagram.options_of(wiring.names[i])
        if wiring.blocks[i].self_stepping and not wiring.blocks[i].joins_continuous_system:
            stepped.append(i)
            extrapolation[i] = (DEFAULT_EXTRAPOLATION if options.extrapolation is None
                                else options.extrapolation)
        elif wiring.blocks[i].has_update and not wiring.blocks[i].state_size:
            discrete.append(i)
        elif options.sampled and not wiring.blocks[i].has_update:
            sampled.append((i, whole_multiple(options.sample_time, step),
                            whole_multiple(options.sample_offset, step)))
    special = set(stepped) | {i for i, _, _ in sampled} | set(discrete)
    continuous = [i for i in order if i not in special]
    return Roles(continuous=continuous,
                 integrated=[i for i in continuous if wiring.blocks[i].state_size],
                 sampled=sampled, stepped=stepped, extrapolation=extrapolation,
                 discrete=discrete,
                 clocked=[i for i in order if wiring.blocks[i].has_update])


def build_plan(wiring: Wiring, h: float | None, substeps: int = 1,
               discrete: list[list[float]] | None = None) -> Plan:
    """What the loop needs, computed once: methods, sources and a stepper per block.

    With ``h`` None no steppers are made: what a solver that only evaluates the blocks (the
    monolithic one) needs, without discretising linear blocks for a step it never takes.
    ``discrete``: the hybrid master's discrete states, one list per block; the outputs and
    derivatives of a block with a discrete state are then bound to read ``discrete[i]``
    (whatever list it holds when called), so they take (m, t, x, u) like any other.
    """
    blocks = wiring.blocks
    advancing = [i for i in wiring.schedule if blocks[i].state_size
                 or blocks[i].self_stepping]
    advancing = list(dict.fromkeys(advancing))
    return Plan(
        outputs=[_with_d(b.outputs, i, discrete) if b.has_discrete_state else b.outputs
                 for i, b in enumerate(blocks)],
        derivatives=[_with_d(b.derivatives, i, discrete) if b.has_discrete_state
                     else b.derivatives for i, b in enumerate(blocks)],
        sources=[tuple((s.block, s.port, s.elements) for s in row) for row in wiring.sources],
        schedule=wiring.schedule,
        steppers=[] if h is None else [(i, make_stepper(blocks[i], h, substeps))
                                       for i in advancing],
        checked=[i for i in advancing if blocks[i].state_size],
    )


def _with_d(method, i: int, discrete: list[list[float]] | None):
    """``method(m, t, x, u)`` calling the block's ``method(m, t, x, u, discrete[i])``."""
    if discrete is None:
        raise ValueError("a block with a discrete state needs the hybrid master's discrete "
                         "states (build_plan(..., discrete=...))")
    return lambda m, t, x, u: method(m, t, x, u, discrete[i])


def initial_buffers(blocks) -> tuple[list, list, list]:
    """States, outputs and inputs before the first evaluation (outputs and inputs zero)."""
    x = [list(b.initial_state) for b in blocks]
    values = [[[0.0] * p.size for p in b.output_ports] for b in blocks]
    inputs = [[[0.0] * p.size for p in b.input_ports] for b in blocks]
    return x, values, inputs


def evaluation_steps(wiring: Wiring, plan: "Plan") -> list[tuple]:
    """(index, outputs method, sources) per evaluation; sources None for blocks whose
    outputs depend on no input, which are evaluated with their last inputs. An algebraic
    loop is one step (its last block, its ``LoopSolver``, ``LOOP``), run as
    ``solver(m, t, x, values, inputs)``."""
    solvers = loop_solvers(wiring, plan.outputs, plan.sources)
    steps = []
    position = 0
    while position < len(plan.schedule):
        if position in solvers:
            solver = solvers[position]
            steps.append((solver.loop.blocks[-1], solver, LOOP))
            position += len(solver.loop.blocks)
            continue
        i = plan.schedule[position]
        fed_through = any(wiring.blocks[i].feedthrough.values())
        steps.append((i, plan.outputs[i], plan.sources[i] if fed_through else None))
        position += 1
    return steps


def steps_of(steps: list[tuple], keep: set[int]) -> list[tuple]:
    """The evaluation steps of the blocks in ``keep``; a loop is solved for those of its
    blocks that are in ``keep`` (the others' outputs are taken as they are)."""
    kept = []
    for i, out, src in steps:
        if src is LOOP:
            solver = out.restricted(keep)
            if solver is not None:
                kept.append((solver.loop.blocks[-1], solver, LOOP))
        elif i in keep:
            kept.append((i, out, src))
    return kept


def evaluate_step(i: int, out, src, m, t: float, x: list, values: list, inputs: list) -> None:
    """One entry of ``evaluation_steps`` at t: block i's outputs from its inputs gathered
    from ``values`` (``src`` None: its last inputs, which its outputs do not read), or an
    algebraic loop solved (``src`` LOOP, ``out`` its LoopSolver). Updates ``values`` and
    ``inputs``; every engine that calls the blocks' methods evaluates through this."""
    if src is LOOP:
        out(m, t, x, values, inputs)
        return
    if src is not None:
        inputs[i] = [values[b][p][e] for b, p, e in src]
    values[i] = out(m, t, x[i], inputs[i])


def evaluate_outputs(steps, m, t: float, x: list, values: list, inputs: list) -> None:
    """Evaluate every block's outputs at t in order, updating ``values`` and ``inputs``."""
    for i, out, src in steps:
        evaluate_step(i, out, src, m, t, x, values, inputs)


def locate_failure(wiring: Wiring, x: list[list[float]], t: float, h: float,
                   substeps: int) -> SimulationError | None:
    """Redo one step with the blocks' own methods to learn which block fails at t."""
    plan = build_plan(wiring, h, substeps)
    _, values, inputs = initial_buffers(wiring.blocks)
    i = -1
    try:
        for i, out, src in evaluation_steps(wiring, plan):
            evaluate_step(i, out, src, FLOAT_MATH, t, x, values, inputs)
        for i, step in plan.steppers:
            step(t, x[i], [values[b][p][e] for b, p, e in plan.sources[i]])
    except SimulationError as error:
        return error
    except Exception as error:          # whatever a block raised: its type and message
        return SimulationError(f"{type(error).__name__}: {error}", block=wiring.names[i], time=t)
    return None
