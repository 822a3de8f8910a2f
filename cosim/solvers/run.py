"""Running a diagram: which engine, then the solver, then the results and their summary.

Two solvers: ``cosim`` (the fixed-step co-simulation master) and ``monolithic`` (scipy,
the whole diagram as one ODE: the reference). The master runs on one of three engines,
which compute the same numbers and differ only in speed:

- ``generated``: the time loop written as one Python function from the traced equations
  (``cosim.solvers.generated``);
- ``interpreted``: each block's methods called at each step (``cosim.solvers.interpreted``);
  the one that runs blocks that cannot be traced (other than FMUs on the continuous
  coupling, which the generated loop calls), FMUs with event indicators, Gauss-Seidel;
- ``compiled``: the whole loop in generated C (``cosim.solvers.compiled``).

``simulation.engine`` unset means generated where every block traces or is an FMU block
the generated loop can call (``cosim.solvers.plan.called_block_problem``), else
interpreted.
``choose_engine`` says which will run and why (``cosim validate`` prints it, the summary
records it); a choice that cannot be honoured is a DiagramError before any work starts.
Each engine's module is imported only when it runs (scipy, ctypes, the C toolchain).
"""
from __future__ import annotations

import contextlib
import importlib
import logging
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from cosim.codegen.contract import (
    FeedthroughMismatch,
    check_hybrid_feedthrough,
    check_traced_blocks,
    trace_blocks,
)
from cosim.codegen.symbolic import TracedBlock
from cosim.core.diagram import Diagram, Wiring, resolve_output
from cosim.core.errors import (
    DiagramError,
    EngineCannotRun,
    FmuError,
    ResultSizeError,
    SimulationStopped,
    StoppedInsideStep,
    Terminated,
)
from cosim.core.methods import RK4
from cosim.output.metrics import compute_metrics
from cosim.output.results import Results, assemble, signal_units
from cosim.solvers.error_estimate import estimate_error
from cosim.solvers.held_sources import mark_held_inputs
from cosim.solvers.hybrid_rules import hybrid_engine
from cosim.solvers.initial_values import propagate_initial_inputs
from cosim.solvers.raw import Progress, RawRun, ended_by

LOG = logging.getLogger(__name__)

#: every way of running a diagram, one signature:
#: (diagram, wiring, recorded signals, progress) -> RawRun
RUNNERS: dict[str, tuple[str, str]] = {
    "generated": ("cosim.solvers.generated", "simulate_generated"),
    "interpreted": ("cosim.solvers.interpreted", "simulate_interpreted"),
    "compiled": ("cosim.solvers.compiled", "simulate_compiled"),
    "monolithic": ("cosim.solvers.monolithic", "simulate_monolithic"),
}

#: an engine whose hybrid runs are a module of their own (which imports the engine's
#: module, so the engine's cannot import it): the compiled one (the hybrid master in C)
HYBRID_RUNNERS: dict[str, tuple[str, str]] = {
    "compiled": ("cosim.solvers.compiled_hybrid", "simulate_compiled_hybrid"),
}

@dataclass(frozen=True)
class EngineChoice:
    """Which engine runs a diagram, and why (for messages and the summary)."""

    engine: str
    reason: str


def choose_engine(diagram: Diagram, wiring: Wiring,
                  traced: list[TracedBlock | str] | None = None) -> EngineChoice:
    """The engine ``diagram`` runs on; DiagramError if the one asked for cannot run it.

    ``traced`` is ``trace_blocks(wiring)`` when the caller has it already."""
    settings = diagram.settings
    hybrid = hybrid_engine(diagram, wiring, traced)
    if hybrid is not None:
        if settings.implicit_method is not None:
            raise DiagramError(f"simulation: method: {settings.method} is not available for "
                               f"diagrams with hybrid blocks (events, discrete states): their "
                               f"master integrates by RK4", file=diagram.file)
        return EngineChoice(*hybrid)
    if settings.solver == "monolithic":
        return EngineChoice("monolithic", f"solver monolithic: scipy {settings.method} with "
                                          f"the blocks' own methods as right-hand side")
    asked = settings.engine
    if asked == "interpreted":
        return EngineChoice("interpreted", "asked for by simulation.engine")
    if settings.implicit_method is not None:
        return EngineChoice("interpreted", f"method {settings.method} (scipy's implicit "
                                           f"integration) runs on the interpreted engine")
    if wiring.loops:
        return _engine_for_loops(diagram, wiring)
    if asked is None and settings.coupling == "gauss-seidel":
        return EngineChoice("interpreted", "gauss-seidel coupling runs on the interpreted engine")
    if asked is None and settings.step_control is not None:
        return EngineChoice("interpreted", "step control runs on the interpreted engine")
    traced = trace_blocks(wiring) if traced is None else traced
    called = [i for i, item in enumerate(traced) if isinstance(item, str)]
    untraceable = _untraceable(diagram, wiring, traced, called)
    if untraceable is not None:
        if asked is None:
            return EngineChoice("interpreted", untraceable)
        raise DiagramError(f"simulation: engine: {asked} needs every block's equations, but "
                           f"{untraceable} (use engine: interpreted, or leave engine unset)",
                           file=diagram.file)
    if called and asked == "compiled":
        _check_compiled_fmus(diagram, wiring, called)
    sampled = next((name for name in wiring.names if diagram.options_of(name).sampled), None)
    if sampled is not None and asked == "compiled":
        raise DiagramError(f"simulation: engine: compiled does not run sampled blocks yet "
                           f"(block '{sampled}' has a sample_time; use engine: generated or "
                           f"interpreted, or leave engine unset)", file=diagram.file)
    split = _split_evaluation(wiring)
    if split is not None and asked in (None, "generated"):
        if asked is None:
            return EngineChoice("interpreted", split)
        raise DiagramError(f"simulation: engine: generated cannot run this diagram: {split} "
                           f"(use engine: compiled or interpreted, or leave engine unset)",
                           file=diagram.file)
    if asked is None:
        if called:
            return EngineChoice("generated", f"every other block's equations trace; the FMU "
                                             f"block(s) {_quoted(wiring, called)} are called "
                                             f"from the generated loop")
        return EngineChoice("generated", "every block's equations trace")
    return EngineChoice(asked, "asked for by simulation.engine")


def _untraceable(diagram: Diagram, wiring: Wiring, traced: list, called: list[int]) -> str | None:
    """Why a block whose equations do not trace keeps the diagram off the generated loop
    (its tracing error, or why the loop cannot call it), or None."""
    from cosim.solvers.plan import called_block_problem  # the engines' module: when needed
    for i in called:
        block = wiring.blocks[i]
        if not (block.self_stepping or block.joins_continuous_system):
            return traced[i]
        problem = called_block_problem(diagram, wiring, i)
        if problem is not None:
            return problem
    return None


def _check_compiled_fmus(diagram: Diagram, wiring: Wiring, called: list[int]) -> None:
    """DiagramError if the compiled loop cannot call one of the FMU blocks ``called``."""
    from cosim.solvers.compiled_fmus import compiled_fmu_problem  # when needed
    for i in called:
        problem = compiled_fmu_problem(diagram, wiring, i)
        if problem is not None:
            raise DiagramError(f"simulation: engine: compiled cannot run this diagram: "
                               f"{problem} (use engine: interpreted or generated, or leave "
                               f"engine unset)", file=diagram.file)


def _quoted(wiring: Wiring, indices: list[int]) -> str:
    return ", ".join(f"'{wiring.names[i]}'" for i in indices)


def _engine_for_loops(diagram: Diagram, wiring: Wiring) -> EngineChoice:
    """Algebraic loops are solved by the interpreted engine only (``cosim.solvers.algebraic``);
    asking for another is a DiagramError."""
    loops = "; ".join(loop.description for loop in wiring.loops)
    asked = diagram.settings.engine
    if asked is not None:
        raise DiagramError(f"simulation: engine: {asked} does not solve algebraic loops, but "
                           f"the diagram has one ({loops}; use engine: interpreted, or leave "
                           f"engine unset)", file=diagram.file)
    return EngineChoice("interpreted", f"the interpreted engine solves the algebraic "
                                       f"{loops} by Newton iteration")


def _split_evaluation(wiring: Wiring) -> str | None:
    """Why the generated engine cannot order the outputs, or None: it evaluates each block
    once per step, so a block the schedule evaluates twice (a state output needed before
    its fed-through inputs are known) needs the interpreted or compiled engine."""
    seen: set[int] = set()
    for i in wiring.schedule:
        if i in seen:
            return (f"block '{wiring.names[i]}' is evaluated twice per step (per-output "
                    f"feedthrough), which the generated engine does not schedule")
        seen.add(i)
    return None


def check_before_run(diagram: Diagram,
                     wiring: Wiring) -> tuple[EngineChoice, list[FeedthroughMismatch]]:
    """What every run checks before any work, and ``cosim validate`` reports: the size of
    the results (ResultSizeError), each traceable block's equations against its
    declarations (BlockDefinitionError), then the engine choice (DiagramError if the one
    asked for cannot run). Returns the choice and
    the notes (inputs declared fed through but never read)."""
    check_result_size(diagram, wiring)
    traced = trace_blocks(wiring)
    notes = check_traced_blocks(traced, file=diagram.file)
    notes += check_hybrid_feedthrough(wiring, file=diagram.file)
    _check_step_control(diagram, wiring)
    return choose_engine(diagram, wiring, traced), notes


def _check_step_control(diagram: Diagram, wiring: Wiring) -> None:
    """Step control takes the continuous system's steps without the event integrator:
    a model-exchange FMU (whose events it would miss) is refused, before any work."""
    if diagram.settings.step_control is None:
        return
    for name, block in zip(wiring.names, wiring.blocks):
        if block.joins_continuous_system:
            raise DiagramError(f"simulation: step_control does not handle model-exchange "
                               f"FMUs yet (block '{name}': its events would be missed); use "
                               f"a fixed step, or the FMU's co-simulation interface",
                               file=diagram.file)


def run(diagram: Diagram, progress: Progress | None = None) -> Results:
    """Run ``diagram`` and return its results; a failure midway is a status, not a raise.

    Before any work: the settings and wiring are checked, every traceable block's equations
    against its declarations (``cosim.codegen.contract``), and the engine is chosen.

    ``results.summary["status"]`` is ``ok``, ``stopped`` (a block asked to end the run, as
    an FMU's terminate request: a normal end; ``stop_reason`` says who and when),
    ``diverged``, ``failed`` (a block raised: its exception's type and message, the block
    and the time) or ``interrupted`` (Ctrl-C, or SIGTERM under the command line); the results hold every communication point recorded
    before it stopped. Results beyond ``simulation.max_result_bytes`` are refused before
    any work (ResultSizeError).
    """
    wiring = diagram.check()
    choice, _ = check_before_run(diagram, wiring)
    LOG.info("%s: %d blocks, solver %s, coupling %s, engine %s (%s)",
             diagram.file or "diagram", len(wiring.blocks), diagram.settings.solver,
             diagram.settings.coupling, choice.engine, choice.reason)
    try:
        results = _run_checked(diagram, wiring, choice, progress)
    except EngineCannotRun as error:        # the default engine, stopped before its loop
        choice = EngineChoice("interpreted", f"{error} (the generated loop stopped "
                                             f"before its first step)")
        LOG.info("%s: engine interpreted (%s)", diagram.file or "diagram", choice.reason)
        results = _run_checked(diagram, wiring, choice, progress)
    if results.summary.get("engine") != choice.engine:     # made again (_again_interpreted)
        choice = EngineChoice(results.summary["engine"], results.summary["engine_reason"])
    settings = diagram.settings
    if settings.solver == "cosim" and settings.error_estimate != "none" \
            and results.status != "interrupted":          # stopped: no second run
        try:
            results.summary["error_estimate"] = estimate_error(
                diagram, wiring, results,
                lambda again: _run_again(again, choice))
        except KeyboardInterrupt as interrupt:            # Ctrl-C during the h/2 run
            _interrupted_estimate(results, interrupt)
    return results


def _run_again(diagram: Diagram, choice: EngineChoice) -> Results:
    """The error estimate's run; an interrupt in it is raised again (the estimate stops).
    Its own wiring: the other run's blocks may differ (a delay's history_step follows the
    step, cosim.solvers.error_estimate._with_step)."""
    with _fmu_messages_demoted():
        results = _run_checked(diagram, diagram.check(), choice, None, metrics=False)
    if results.status == "interrupted":
        raise Terminated() if results.summary["signal"] == "SIGTERM" else KeyboardInterrupt()
    return results


def _again_interpreted(diagram: Diagram, wiring: Wiring, stop: StoppedInsideStep,
                       choice: EngineChoice) -> EngineChoice:
    """A co-simulation FMU terminated inside a step of the generated or compiled loop,
    which end at the point before: the blocks started again, the run made again by the
    interpreted engine, which takes the others to the FMU's last time and ends there."""
    reason = (f"block '{stop.block}' terminated inside the step from {stop.start:.6g} s, "
              f"at {stop.at:.6g} s: the interpreted engine runs the last, shorter step "
              f"the {choice.engine} loop does not (the run made again)")
    LOG.info("%s: engine interpreted (%s)", diagram.file or "diagram", reason)
    for block in wiring.blocks:
        _start(block, diagram)                     # FmuBlock.start stops the instance first
    return EngineChoice("interpreted", reason)


#: the loggers of the FMUs' own messages (cosim.fmi's instance and block)
FMU_LOGGERS = ("cosim.fmi", "cosim.fmu")


class _Demoted(logging.Filter):
    """A record of a second run (the error estimate's, or the run made again), at DEBUG:
    the first run said it already."""

    def __init__(self, label: str):
        super().__init__()
        self.label = label

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno > logging.DEBUG:
            record.msg = f"({self.label}) {record.msg}"
            record.levelno, record.levelname = logging.DEBUG, "DEBUG"
        return True


@contextlib.contextmanager
def _fmu_messages_demoted(label: str = "the error estimate's run") -> Iterator[None]:
    """The FMUs' messages (an FMU's own log lines, its warnings) during a second run (the
    error estimate's, ``label``) logged at DEBUG: the same FMU says the same things again
    in that run (a terminate request's discard line was printed twice); run.log keeps them
    at DEBUG, marked with ``label``."""
    demoted = _Demoted(label)
    loggers = [logging.getLogger(name) for name in FMU_LOGGERS]
    for logger in loggers:
        logger.addFilter(demoted)
    try:
        yield
    finally:
        for logger in loggers:
            logger.removeFilter(demoted)


def _interrupted_estimate(results: Results, interrupt: KeyboardInterrupt) -> None:
    """The run is complete, but the user stopped the error estimate's run: say so."""
    _, error = ended_by(interrupt, None, results.summary["t_end"])
    results.summary.update(status="interrupted", signal=error.signal_name,
                           message=f"{error.message} during the error estimate (the run's "
                                   f"results are complete)")
    results.summary["error_estimate"] = {"reliable": False, "max_abs_error": None,
                                         "why": "interrupted"}


def _run_checked(diagram: Diagram, wiring: Wiring, choice: EngineChoice,
                 progress: Progress | None, metrics: bool = True) -> Results:
    """One run of a checked diagram: start the blocks, solve, stop them, the results."""
    names = diagram.signal_names()
    recorded = recorded_outputs(diagram, wiring, names)
    mark_held_inputs(diagram, wiring)       # inputs fed by piecewise-constant sources
    try:
        for block in wiring.blocks:         # declared on Block: FMUs instantiate here
            _start(block, diagram)
        raw = _initial_values(diagram, wiring) or _solve(diagram, wiring, recorded, choice,
                                                         progress)
        if isinstance(raw.error, StoppedInsideStep) and choice.engine != "interpreted":
            choice = _again_interpreted(diagram, wiring, raw.error, choice)
            with _fmu_messages_demoted("the run made again"):
                raw = _initial_values(diagram, wiring) or _solve(diagram, wiring, recorded,
                                                                 choice, progress)
    except KeyboardInterrupt as interrupt:  # before the loop started, or in an engine's set-up
        raw = RawRun(time=[], records=[])
        raw.status, raw.error = ended_by(interrupt, None, diagram.settings.t_start)
        raw.message = str(raw.error)
    finally:
        for block in wiring.blocks:
            block.stop()
    results = results_of_run(diagram, wiring, raw, names, recorded, choice, metrics)
    LOG.info("%s at t = %g s after %d steps of %g s, %.3f s wall%s", results.summary["status"],
             results.summary["t_end"], results.summary["steps"], diagram.settings.step,
             raw.wall_time_s, f": {raw.message}" if raw.error is not None else "")
    return results


def _initial_values(diagram: Diagram, wiring: Wiring) -> RawRun | None:
    """libcosim's initialization where a block asks for it
    (``cosim.solvers.initial_values``); a block failing there ends the run (no row)."""
    settings = diagram.settings
    try:
        if propagate_initial_inputs(wiring, settings.t_start, settings.step, settings.substeps):
            LOG.info("initial values passed along the connections (%d passes, libcosim's "
                     "initialization: output_dependencies none)", len(wiring.blocks))
    except Exception as error:          # a block raised: the run failed at t_start
        raw = RawRun(time=[], records=[])
        raw.stopped_by(error, lambda e: None, time=settings.t_start)
        raw.message = str(raw.error)
        return raw
    return None


def _start(block, diagram: Diagram) -> None:
    """``block.start``; an FmuError there (the FMU refused a start value while being
    initialised) gets the file and line of the block's entry."""
    try:
        block.start(diagram.settings.t_start, diagram.settings.step)
    except FmuError as error:
        raise error.located(diagram.file, block.source_line)


def result_bytes(diagram: Diagram, wiring: Wiring,
                 recorded: list[tuple[int, int, slice]]) -> tuple[int, int]:
    """The recorded results' size estimate: (bytes, columns), as points x (time and each
    recorded element) x 8 bytes."""
    columns = 1 + sum(len(range(*elements.indices(wiring.blocks[b].output_ports[p].size)))
                      for b, p, elements in recorded)
    return diagram.settings.recorded_points * columns * 8, columns


def check_result_size(diagram: Diagram, wiring: Wiring | None = None,
                      recorded: list[tuple[int, int, slice]] | None = None) -> None:
    """ResultSizeError, before any work, for results beyond ``simulation.max_result_bytes``."""
    settings = diagram.settings
    if wiring is None:
        wiring = diagram.check()
    if recorded is None:
        recorded = recorded_outputs(diagram, wiring, diagram.signal_names())
    size, columns = result_bytes(diagram, wiring, recorded)
    if size > settings.max_result_bytes:
        raise ResultSizeError(
            f"simulation: the results would take {_bytes(size)} ({settings.recorded_points} "
            f"points x {columns} columns x 8 bytes), more than max_result_bytes = "
            f"{_bytes(settings.max_result_bytes)}: record fewer signals ('record:'), record "
            f"every n-th point (simulation.record_every), shorten t_end, or raise "
            f"simulation.max_result_bytes", file=diagram.file)


def _bytes(size: float) -> str:
    """A size in bytes as a person reads it (1.2 GB)."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size:.0f} bytes"


def _solve(diagram: Diagram, wiring: Wiring, recorded, choice: EngineChoice,
           progress: Progress | None) -> RawRun:
    """Run the solver and engine chosen (its module is imported only now)."""
    module, function = RUNNERS[choice.engine]
    if choice.engine in HYBRID_RUNNERS and any(b.is_hybrid for b in wiring.blocks):
        module, function = HYBRID_RUNNERS[choice.engine]
    return getattr(importlib.import_module(module), function)(diagram, wiring, recorded,
                                                              progress)


#: each coupling in words, for the summary
COUPLING_WORDS = {
    "continuous": "continuous blocks solved together: their outputs re-evaluated at every "
                  "stage of the method; sampled blocks held between their instants; blocks "
                  "that step themselves fed extrapolated inputs",
    "jacobi": "held inputs (Jacobi): every block advanced on its own with its inputs held "
              "from the start of the step",
    "gauss-seidel": "held inputs (Gauss-Seidel): blocks advanced in evaluation order, each "
                    "with the new outputs of those advanced before it",
    "monolithic": "none: the whole diagram as one ODE for scipy",
}


def _method(settings) -> str:
    """How the states were integrated, in words, for the summary."""
    if settings.solver == "monolithic":
        return (f"scipy {settings.method}, rtol {settings.rtol:g}, atol {settings.atol:g}"
                + (f", max step {settings.max_step:g} s" if settings.max_step else ""))
    if settings.coupling == "continuous":
        return (f"{RK4.name} with {settings.substeps} substep(s) per communication step "
                f"over the continuous blocks' stacked state; sampled linear blocks by their "
                f"exact zero-order hold")
    return (f"{RK4.name} with {settings.substeps} substep(s) per communication step; "
            f"linear blocks by their exact zero-order hold")


def recorded_outputs(diagram: Diagram, wiring: Wiring, names: list[str]
                     ) -> list[tuple[int, int, slice]]:
    """Where each recorded signal ``names[i]`` is: (block index, output port index,
    its elements)."""
    index = {name: i for i, name in enumerate(wiring.names)}
    recorded = []
    for name in names:
        block, port, elements = resolve_output(diagram, name)
        recorded.append((index[block], wiring.blocks[index[block]].output_index(port), elements))
    return recorded


def results_of_run(diagram: Diagram, wiring: Wiring, raw: RawRun, names: list[str], recorded,
                   choice: EngineChoice, metrics: bool = True) -> Results:
    """The Results of one engine's raw run: its signals ``names`` (at ``recorded``), the
    summary (status, engine, coupling, timing) and, with ``metrics``, the metrics."""
    if raw.signals is not None:
        results = Results(time=np.asarray(raw.time, dtype=float),
                          signals=dict(zip(names, raw.signals)))
    else:
        results = assemble(names, raw.time, wiring, raw.records, recorded)
    settings = diagram.settings
    coupling = "monolithic" if settings.solver == "monolithic" else settings.coupling
    if isinstance(raw.error, SimulationStopped):     # a block asked to end: a normal end
        raw.status = "stopped"
    summary = {
        "status": raw.status,
        "solver": settings.solver,
        "engine": choice.engine,
        "engine_reason": choice.reason,
        "coupling": coupling,
        "coupling_means": COUPLING_WORDS[coupling],
        "method": _method(settings),
        "t_end": float(raw.time[-1]) if len(raw.time) else settings.t_start,
        "steps": int(round((raw.time[-1] - settings.t_start) / settings.step)) if len(raw.time)
                 else 0,                    # communication steps to the last recorded point
        "points": len(raw.time),            # rows of results.csv (0: stopped before t_start)
        "step": settings.step,
        "record_every": settings.record_every,
        "wall_time_s": round(raw.wall_time_s, 6),
    }
    if raw.step_control is not None:
        summary["step_control"] = raw.step_control
    if raw.events is not None:
        summary["events"] = len(raw.events)
        results.events = list(raw.events)
    if raw.stop_reason is not None:
        summary["stop_reason"] = raw.stop_reason
    if raw.status == "stopped":
        summary["message"] = raw.message
    if raw.error is not None:
        summary["message"] = raw.message
        summary["block"] = getattr(raw.error, "block", None)
        summary["failed_at"] = getattr(raw.error, "time", None)
        if raw.status == "interrupted":
            summary["signal"] = raw.error.signal_name
        if raw.status == "stopped":
            summary["stop_reason"] = raw.error.message
    summary["metrics"] = compute_metrics(diagram.metrics, results) \
        if raw.time and metrics else {}
    results.units = signal_units(diagram, names)
    summary["units"] = {"time": "s", **results.units}
    if diagram.aliases:
        results.aliases = dict(diagram.aliases)
        summary["aliases"] = results.aliases
    results.summary = summary
    return results
