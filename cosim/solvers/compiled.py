"""Compiled runs: the whole diagram's time loop in generated C.

The diagram becomes one group model (``cosim.codegen.group_model``, the same generator as FMU
export), so its C code evaluates the outputs and advances the state as the master does:
the whole state by RK4 with the outputs re-evaluated at every stage (continuous coupling),
or each stateful block on its own with RK4 substeps and exact zero-order holds (Jacobi). A small C
loop around it runs every communication step and records every output into an array that
Python reads back. The shared library is cached under ``~/.cache/cosim/compiled`` (or
``$COSIM_CACHE``) by a hash of its sources, so a second run does not recompile.
FMI 2 FMUs (co-simulation, and model exchange without events) are called from the C loop
(``cosim.solvers.compiled_fmus``); other blocks that cannot be generated cannot run compiled:
the error says which block.
"""
from __future__ import annotations

import contextlib
import ctypes
import hashlib
import logging
import os
import signal
import time as clock
from dataclasses import replace
from pathlib import Path
from typing import Iterator

import numpy as np

from cosim.codegen.c_chunks import PART_BEGIN, split_parts
from cosim.codegen.c_emitter import (
    MODEL_FUNCTIONS,
    block_derivatives_function,
    model_header,
    model_outputs_and_derivatives_function,
    model_source,
    outputs_and_derivatives_function,
    step_from_outputs_function,
)
from cosim.codegen.c_runtime import HYBRID_FILES, hybrid_runtime_sources, runtime_sources
from cosim.codegen.hybrid_emitter import hybrid_header, hybrid_source
from cosim.codegen.hybrid_schedule import HybridSchedule
from cosim.codegen.group_model import GroupModel, ParamSlot, group_model
from cosim.codegen.parameter_slots import parameter_rewriter
from cosim.codegen.symbolic import Expr, Symbol, constant
from cosim.codegen.toolchain import CFLAGS, compile_shared_library
from cosim.core.archives import private_folder
from cosim.core.cache import cache_root, install_library, trusted
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DivergenceError, ExportError, SimulationError
from cosim.core.methods import METHODS
from cosim.solvers.continuous import locate_step_failure
from cosim.solvers.raw import (
    Progress,
    RawRun,
    divergence_message,
    ended_by,
    recorded_steps,
)

LOG = logging.getLogger(__name__)

LOOP_SOURCE = r"""/* cosim compiled run: the master's loop around the generated model. */
#include <string.h>
#include <math.h>
#include "cosim_runtime.h"
#include "model.h"

STEP_FROM_OUTPUTS

__attribute__((visibility("default")))
long cosim_run_loop(const double *restrict p, double t_start, double h, long n_steps,
                    double bound, double *x, double *x_before, double *records,
                    int *bad_state) {
    double y[MODEL_ARRAY(MODEL_NY)];
    double u[MODEL_ARRAY(MODEL_NU)] = {0};
    double zoh[MODEL_ARRAY(MODEL_NZOH)];
    double dx[MODEL_ARRAY(MODEL_NX)];          /* dx/dt at t_k (continuous coupling) */
    (void)dx;
    model_zoh_default(zoh);
    *bad_state = -1;
    for (long k = 0; k <= n_steps; k++) {
        double t = t_start + (double)k * h;
        LOOP_OUTPUTS(t, x, u, y, dx);
        memcpy(records + k * MODEL_NY, y, sizeof(double) * MODEL_NY);
        if (k == n_steps) return k;
        memcpy(x_before, x, sizeof(double) * MODEL_ARRAY(MODEL_NX));
        LOOP_STEP(t, h, x, u, y, dx, zoh);
        for (int i = 0; i < MODEL_NX; i++) {
            if (!(x[i] > -bound && x[i] < bound)) { *bad_state = i; return k; }
        }
    }
    return n_steps;
}

__attribute__((visibility("default")))
void cosim_initial_state(const double *p, double *x) { model_initial_state(p, x); }
"""


def with_derived_parameters(model: GroupModel) -> GroupModel:
    """The model with every largest sub-expression made of parameters alone (``1/phi``,
    ``d0/phi``, ...) replaced by a parameter slot of its own, its value computed once here
    by the same constant folding that made such sub-expressions constants before
    parameters were run-time values (the same IEEE operations, so the same numbers); the
    loop then loads them instead of computing them at every stage."""
    count = len(model.params)
    parameters = {Symbol("p", (k,)): constant(slot.value) for k, slot in enumerate(model.params)}
    slots: list[ParamSlot] = []

    def new_slot(e: Expr, value: float) -> Expr:
        slots.append(ParamSlot(name=f"(derived {len(slots)})", block="", param="",
                               index=None, value=value, derived=e))
        return Expr("sym", value=Symbol("p", (count + len(slots) - 1,)))

    rewrite = parameter_rewriter(parameters, new_slot, lone_parameters=False)
    outputs = [rewrite(e) for e in model.output_exprs]
    derivatives = [rewrite(e) for e in model.derivative_exprs]
    steppers = [replace(s, input_exprs=[rewrite(e) for e in s.input_exprs],
                        derivatives=[rewrite(e) for e in s.derivatives])
                for s in model.steppers]
    return replace(model, output_exprs=outputs, derivative_exprs=derivatives,
                   steppers=steppers, params=list(model.params) + slots)


def without_parameter_values(model: GroupModel) -> GroupModel:
    """The model with its parameters' values left out of its source (zeros in
    ``model_parameter_start``): the compiled loop is given them at run time
    (``cosim_run_loop(p, ...)``), so the library, cached by a hash of its sources, serves
    every value of the tunable parameters; structural ones shape the expressions and still
    make a library of their own, as do numbers computed from parameters in Python (the
    exact ZOH matrices of linear blocks on the Jacobi coupling)."""
    return replace(model, params=[replace(slot, value=0.0) for slot in model.params])


def parameter_vector(model: GroupModel) -> np.ndarray:
    """The values of the model's parameters, in its order (the loop's ``p``)."""
    return np.array([float(slot.value) for slot in model.params] or [0.0])


def step_from_outputs_source(model: GroupModel) -> str:
    """What the loop calls at each communication point (``LOOP_OUTPUTS``) and to step
    (``LOOP_STEP``). Continuous coupling: the outputs and dx/dt in one pass, dx/dt then the
    method's first stage (one evaluation a step fewer than model_outputs + model_step).
    Jacobi: the one-step advance reading held inputs from the outputs, with the block
    derivative functions it calls (static in loop.c; model.c keeps its own)."""
    if model.coupling == "continuous":
        return "\n".join([
            outputs_and_derivatives_function(model),
            "#define LOOP_OUTPUTS(t, x, u, y, dx) "
            "model_outputs_and_derivatives(p, t, x, u, y, dx)",
            "#define LOOP_STEP(t, h, x, u, y, dx, zoh) "
            "model_step_from_first(p, t, h, x, u, dx)"])
    parts = [block_derivatives_function(k, s) for k, s in enumerate(model.steppers)
             if s.method != "zoh"]
    return "\n".join(parts + [step_from_outputs_function(model),
                              "#define LOOP_OUTPUTS(t, x, u, y, dx) "
                              "model_outputs(p, t, x, u, y)",
                              "#define LOOP_STEP(t, h, x, u, y, dx, zoh) "
                              "model_step_from_outputs(p, t, h, x, u, y, zoh)"])


def cache_folder() -> Path:
    """Where compiled diagrams are kept: $COSIM_CACHE, else ~/.cache/cosim/compiled; made
    private (0700: no other user can plant a library there; docs/security.md)."""
    folder = cache_root()
    try:
        return private_folder(folder)
    except OSError as error:
        raise ExportError(f"the compiled engine's cache {folder}: {error}") from None


#: from this many blocks a compiled run's library is built at -O1: GCC's time at -O2 grows
#: faster than the model (one function holds the whole diagram), measured with
#: benchmarks/bench_chain.py --compile (docs/performance.md)
LARGE_MODEL_BLOCKS = 300


def optimisation(model: GroupModel) -> str:
    """The -O level of a compiled run's library: -O2, or -O1 for a large model."""
    return "-O1" if len(model.names) >= LARGE_MODEL_BLOCKS else "-O2"


def build_library(model: GroupModel, loop: str | None = None,
                  schedule: HybridSchedule | None = None) -> Path:
    """Compile the model and the loop (by default the native one) into a shared library,
    or reuse the cached one. The native loop has its own step: model.c then holds only
    what it calls (the initial state and the derivatives; on the Jacobi coupling the
    outputs and the ZOH matrices). A hybrid model (``model.hybrid``) is compiled with its
    ``schedule`` and the hybrid master in C (``cosim_hybrid.c``, the FMUs' own;
    ``cosim.solvers.compiled_hybrid``). A model of ``LARGE_MODEL_BLOCKS`` blocks or more is
    compiled at -O1 (``optimisation``)."""
    functions = MODEL_FUNCTIONS if loop is not None else \
        (("derivatives",) if model.coupling == "continuous" else ("outputs", "zoh"))
    if model.hybrid is not None:
        header = model_header(model, "cosim_compiled", "compiled",
                              hybrid_header(model, schedule))
        source = model_source(model, hybrid=hybrid_source(model, schedule))
    else:
        header, source = model_header(model, "cosim_compiled", "compiled"), \
            model_source(model, functions)
    sources = {
        "model.h": header,
        "model.c": source,
        "loop.c": loop if loop is not None
        else LOOP_SOURCE.replace("STEP_FROM_OUTPUTS", step_from_outputs_source(model)),
        **runtime_sources(),
    }
    if model.hybrid is not None:
        sources.update(hybrid_runtime_sources())
    sources.update(_parts_in_own_files(sources))
    digest = hashlib.sha256()
    for name in sorted(sources):
        digest.update(name.encode() + b"\0" + sources[name].encode() + b"\0")
    level = optimisation(model)
    digest.update(" ".join(CFLAGS).encode() + level.encode())
    folder = cache_folder() / digest.hexdigest()[:24]
    library = folder / "diagram.so"
    if library.exists() and trusted(library):
        return library
    if library.exists():
        LOG.warning("%s: its content hash is not the one recorded when it was compiled; "
                    "compiling it again", library)
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    with _locked(folder / ".lock"):   # one compile when a sweep's workers start together
        if library.exists() and trusted(library):
            return library
        for name, text in sources.items():
            (folder / name).write_text(text)
        partial = folder / f"diagram.{os.getpid()}.so"
        compile_shared_library([folder / "model.c", folder / "cosim_runtime.c",
                                folder / "loop.c"]
                               + ([folder / name for name in HYBRID_FILES]
                                  if model.hybrid is not None else [])
                               + [folder / name for name in sorted(sources)
                                  if name.startswith(PART_FILE)], partial, [folder], level)
        install_library(partial, library)      # atomic: a concurrent run sees all or nothing
    return library


#: the translation units holding a large model's part functions: part_<k>.c
PART_FILE = "part_"
#: part functions (``cosim.codegen.c_chunks.CHUNK`` statements each) a translation unit
PARTS_PER_FILE = 32


def _parts_in_own_files(sources: dict[str, str]) -> dict[str, str]:
    """The part functions of model.c and loop.c moved into their own translation units
    (``sources`` edited in place), which the compiler's processes compile side by side;
    returns the new files, ``part_<k>.c``."""
    files: dict[str, str] = {}
    for name in ("model.c", "loop.c"):
        count = sources[name].count(PART_BEGIN)
        if not count:
            continue
        sources[name], units = split_parts(sources[name], -(-count // PARTS_PER_FILE))
        for unit in units:
            files[f"{PART_FILE}{len(files):03d}.c"] = unit
    return files


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` (flock: released however the process ends)."""
    import fcntl
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def simulate_compiled(diagram: Diagram, wiring: Wiring, recorded: list[tuple[int, int, slice]],
                      progress: Progress | None = None) -> RawRun:
    """Run the diagram's loop in C; raises ExportError if a block cannot be generated."""
    settings = diagram.settings        # continuous or Jacobi: Diagram.check refuses the rest
    called = [i for i, b in enumerate(wiring.blocks) if b.self_stepping
              or b.joins_continuous_system]
    if called:
        return simulate_compiled_fmus(diagram, wiring, recorded, called, progress)
    # the continuous step takes h at run time and uses no ZOH matrices, so its library is
    # built for a nominal step of 1 s and serves every h (the error estimate's h/2 too)
    step = 1.0 if settings.coupling == "continuous" else settings.step
    try:
        model = group_model(wiring, range(len(wiring.blocks)), step, settings.substeps)
    except ExportError as error:
        raise ExportError(error.message.replace("cannot export", "cannot run compiled", 1)
                          + " (use simulation.engine: generated or interpreted)") from None
    model = with_derived_parameters(replace(model, coupling=settings.coupling))
    parameters = parameter_vector(model)
    library = ctypes.CDLL(str(build_library(without_parameter_values(model))))
    run_loop = library.cosim_run_loop
    run_loop.restype = ctypes.c_long
    pointer = ctypes.POINTER(ctypes.c_double)
    run_loop.argtypes = [pointer, ctypes.c_double, ctypes.c_double, ctypes.c_long,
                         ctypes.c_double, pointer, pointer, pointer, ctypes.POINTER(ctypes.c_int)]
    n_steps, n_outputs = settings.steps, len(model.outputs)
    x = np.zeros(max(len(model.states), 1))
    x_before = np.zeros_like(x)
    library.cosim_initial_state(parameters.ctypes.data_as(pointer), x.ctypes.data_as(pointer))
    records = np.empty((n_steps + 1, max(n_outputs, 1)))
    bad_state = ctypes.c_int(-1)
    started = clock.perf_counter()
    last = None
    with signals_held() as interrupt:     # the C loop cannot be stopped: keep what it did
        last = run_loop(parameters.ctypes.data_as(pointer), settings.t_start, settings.step,
                        n_steps, settings.divergence_bound,
                        x.ctypes.data_as(pointer), x_before.ctypes.data_as(pointer),
                        records.ctypes.data_as(pointer),
                        ctypes.byref(bad_state))
    wall = clock.perf_counter() - started
    if last is None:                      # interrupted between the call's return and `last`
        if bad_state.value >= 0:
            raise interrupt[0]            # where it stopped is lost: nothing to keep
        last = n_steps
    steps = recorded_steps(last, n_steps, settings.record_every)
    rows = records[steps]
    run = RawRun(time=list(settings.t_start + settings.step * steps), records=[],
                 wall_time_s=wall)
    run.signals = _signals(rows, model, wiring, recorded)
    if bad_state.value >= 0:
        t = settings.t_start + last * settings.step
        # a block that fails (raises in Python) gives NaN in C: redo the step in Python to
        # name it; otherwise the state really diverged
        failure = locate_step_failure(diagram, wiring, state_per_block(x_before, model, wiring),
                                      last)
        if failure is not None:
            run.status, run.error = "failed", failure
        else:
            run.status = "diverged"
            run.error = DivergenceError(divergence_message(list(x), settings.divergence_bound),
                                        block=model.states[bad_state.value].block,
                                        time=t + settings.step)
    return _ended(run, interrupt, progress)


def simulate_compiled_fmus(diagram: Diagram, wiring: Wiring,
                           recorded: list[tuple[int, int, slice]], called: list[int],
                           progress: Progress | None = None) -> RawRun:
    """The compiled loop with co-simulation FMUs (``cosim.solvers.compiled_fmus``): the
    native blocks as one generated model, the FMUs' functions called from the C loop."""
    from cosim.solvers.compiled_fmus import DISCARD, CFmu, compiled_fmus, loop_source
    from cosim.solvers.generated import join_or_stop
    settings = diagram.settings
    stopped = join_or_stop(diagram, wiring, called, progress)
    if stopped is not None:
        return stopped
    natives = [i for i in range(len(wiring.blocks)) if i not in set(called)]
    model = with_derived_parameters(replace(group_model(wiring, natives, 1.0,
                                                        settings.substeps),
                                            coupling="continuous"))
    parameters = parameter_vector(model)
    model = without_parameter_values(model)          # given at run time, not in the source
    fmus = compiled_fmus(diagram, wiring, model, called)
    loop = loop_source(model, fmus, model_outputs_and_derivatives_function(model),
                       model.method, len(METHODS[model.method].stages))
    library = ctypes.CDLL(str(build_library(model, loop)))
    run_loop = library.cosim_run_fmu_loop
    run_loop.restype = ctypes.c_long
    pointer, ints = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
    run_loop.argtypes = [pointer, ctypes.c_double, ctypes.c_double, ctypes.c_long,
                         ctypes.c_double, pointer, pointer, pointer, ints,
                         ctypes.POINTER(CFmu), ints, pointer]
    table = (CFmu * len(fmus))(*[CFmu(*wiring.blocks[f.index].c_functions()) for f in fmus])
    n_steps, n_fy = settings.steps, max(1, sum(f.n_out for f in fmus))
    x = _initial_state(library, model, fmus, wiring, parameters)
    x_before = np.zeros_like(x)
    records = np.empty((n_steps + 1, len(model.outputs) + n_fy))
    bad_state, failed = ctypes.c_int(-1), (ctypes.c_int * 4)(-1, 0, 0, 0)
    failed_time = ctypes.c_double(0.0)
    started = clock.perf_counter()
    last = None
    with signals_held() as interrupt:
        last = run_loop(parameters.ctypes.data_as(pointer), settings.t_start, settings.step,
                        n_steps, settings.divergence_bound,
                        x.ctypes.data_as(pointer), x_before.ctypes.data_as(pointer),
                        records.ctypes.data_as(pointer), ctypes.byref(bad_state), table,
                        failed, ctypes.byref(failed_time))
    wall = clock.perf_counter() - started
    if last is None:
        raise interrupt[0]                # where it stopped is lost: nothing to keep
    t = settings.t_start + last * settings.step
    error = None
    if failed[0] >= 0:
        error, complete = _fmu_failure(wiring, fmus[failed[0]].index, failed[1], failed[2],
                                       failed_time.value, settings.step)
        if not complete:             # a discarded step: its point recorded, not kept
            failed[3] = failed[3] or failed[2] == DISCARD
    reached = last - 1 if failed[0] >= 0 and failed[3] else last   # no row at k
    steps = recorded_steps(reached, n_steps, settings.record_every) if reached >= 0 \
        else np.array([], dtype=int)
    run = RawRun(time=list(settings.t_start + settings.step * steps), records=[],
                 wall_time_s=wall)
    names = [slot.name for slot in model.outputs] + [
        f"{wiring.names[f.index]}.{port.name}[{e}]" for f in fmus
        for port in wiring.blocks[f.index].output_ports for e in range(port.size)]
    run.signals = _signals_by_name(records[steps], names, wiring, recorded)
    if failed[0] >= 0:
        run.status, run.error = "failed", error
    elif bad_state.value >= 0:
        run.status = "diverged"
        run.error = DivergenceError(divergence_message(list(x), settings.divergence_bound),
                                    block=_state_owner(bad_state.value, model, fmus, wiring),
                                    time=t + settings.step)
    return _ended(run, interrupt, progress)


def _ended(run: RawRun, interrupt: list[BaseException], progress: Progress | None) -> RawRun:
    """The C loop's run finished: a Ctrl-C or SIGTERM that came while C ran (if nothing
    else stopped it), the message, progress 1."""
    if interrupt and run.status == "ok":
        run.status, run.error = ended_by(interrupt[0], None, run.time[-1])
    run.message = str(run.error) if run.error is not None else ""
    if progress is not None:
        progress(1.0)
    return run


def _initial_state(library: ctypes.CDLL, model: GroupModel, fmus, wiring: Wiring,
                   parameters: np.ndarray) -> np.ndarray:
    """The loop's stacked initial state: the native blocks', then each joined FMU's."""
    n_native = len(model.states)
    x = np.zeros(max(n_native + sum(f.nx for f in fmus), 1))
    pointer = ctypes.POINTER(ctypes.c_double)
    library.cosim_initial_state(parameters.ctypes.data_as(pointer), x.ctypes.data_as(pointer))
    for f in fmus:
        if f.nx:
            x[n_native + f.x_offset:n_native + f.x_offset + f.nx] = \
                wiring.blocks[f.index].initial_state
    return x


def _state_owner(index: int, model: GroupModel, fmus, wiring: Wiring) -> str:
    """The block of the loop's stacked state element ``index``."""
    if index < len(model.states):
        return model.states[index].block
    offset = index - len(model.states)
    return next(wiring.names[f.index] for f in fmus
                if f.x_offset <= offset < f.x_offset + f.nx)


def _fmu_failure(wiring: Wiring, i: int, function: int, status: int, t: float,
                 h: float) -> tuple[SimulationError, bool]:
    """The SimulationError of what the C loop reported about FMU block i at t (s), and
    whether the step from t is complete (a doStep that asked to terminate at its end: the
    step's point is kept, as on the other engines)."""
    from cosim.solvers.compiled_fmus import DISCARD, EVENT_MODE, STEP
    from cosim.solvers.plan import fmu_event_refused
    if status == EVENT_MODE:
        return fmu_event_refused("compiled", wiring.names[i], t), False
    block = wiring.blocks[i]
    if function == STEP and status == DISCARD:
        return block.c_discarded_step(t, h)
    return block.c_failure(block.c_function_names[function], status, t, h), False


def _signals_by_name(rows: np.ndarray, names: list[str], wiring: Wiring,
                     recorded) -> list[np.ndarray]:
    """One array per recorded signal, picked from the columns named ``names``."""
    column = {name: k for k, name in enumerate(names)}
    arrays = []
    for b, p, elements in recorded:
        block = wiring.blocks[b]
        port = block.output_ports[p]
        indices = range(*elements.indices(port.size))
        arrays.append(rows[:, [column[f"{block.name}.{port.name}[{e}]"] for e in indices]])
    return arrays


@contextlib.contextmanager
def signals_held() -> Iterator[list[BaseException]]:
    """Hold SIGINT and SIGTERM in this thread while C code runs (Python cannot stop it
    there); a signal that came meanwhile is handled on leaving, and its KeyboardInterrupt
    put in the list yielded, instead of escaping and losing the loop's records."""
    caught: list[BaseException] = []
    held = {signal.SIGINT, signal.SIGTERM}
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield caught
    except KeyboardInterrupt as interrupt:  # the signal went to another thread, and Python
        caught.append(interrupt)            # raised it as soon as the C call returned
    finally:
        try:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)   # handled here
        except KeyboardInterrupt as interrupt:
            caught.append(interrupt)


def state_per_block(x: np.ndarray, model: GroupModel, wiring: Wiring) -> list[list[float]]:
    """The group state (in the model's state order) as each block's own state list."""
    index = {name: i for i, name in enumerate(wiring.names)}
    result = [[0.0] * block.state_size for block in wiring.blocks]
    for value, slot in zip(x, model.states):
        result[index[slot.block]][slot.index] = float(value)
    return result


def _signals(rows: np.ndarray, model: GroupModel, wiring: Wiring, recorded) -> list[np.ndarray]:
    """One array per recorded signal, picked from the model's output columns."""
    return _signals_by_name(rows, [slot.name for slot in model.outputs], wiring, recorded)
