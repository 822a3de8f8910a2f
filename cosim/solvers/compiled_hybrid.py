"""Hybrid diagrams on the compiled engine: the hybrid master in C, the exported FMUs' own.

The whole diagram becomes one group model with its hybrid part (``GroupModel.hybrid``),
written by the FMU exporter's emitter (``cosim.codegen.hybrid_emitter``) and compiled with
the hybrid master in C (``runtime/cosim_hybrid.c``: segments cut at grid points, sample
instants and time events, zero crossings located by the Illinois search of
``cosim.solvers.events.locate_crossing`` to ``event_tolerance``, events, Resets, the event
iteration, held outputs and updates in Simulink's order, stop, chattering and Zeno). There is
one definition of that master in C: an FMU's doStep and this engine's loop both run it. A
small C loop (``LOOP_SOURCE``) drives it point by point to t_end and records what the Python
master records (``cosim.solvers.hybrid``): the first row, the row just before each event and
the one after it (two rows with the same time), the grid rows every ``record_every``, and
every event (time, block, kind, function) for events.csv.

Everything that is a value and not a structure is given at run time, so one library serves
every value (one compile per structure, as on the compiled non-hybrid loop): the tunable
parameters, the initial discrete states, the step, the sample periods and offsets, the
time-event tables (``cosim.codegen.hybrid_schedule.time_event_table``, tabulated from
t_start to t_end) and the event settings. What it does not run (FMUs in a hybrid diagram,
continuous blocks sampled by their entry's ``sample_time``, blocks that do not trace) is
refused before any work by ``cosim.solvers.hybrid_rules``.
"""
from __future__ import annotations

import ctypes
import time as clock
from dataclasses import replace

import numpy as np

from cosim.codegen.group_model import GroupModel, group_model
from cosim.codegen.hybrid_schedule import HybridSchedule, hybrid_schedule
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DivergenceError, ExportError, SimulationError
from cosim.core.hybrid import TIME_EVENT
from cosim.solvers.compiled import (
    _ended,
    _signals,
    build_library,
    parameter_vector,
    signals_held,
    with_derived_parameters,
    without_parameter_values,
)
from cosim.solvers.raw import Progress, RawRun, divergence_message

#: what the C loop returns (``cosim_hybrid_run``)
OK, FAILED, STOPPED, DIVERGED, NO_MEMORY = 0, 1, 2, 3, 4

LOOP_SOURCE = r"""/* cosim compiled run of a hybrid diagram: the hybrid master (cosim_hybrid.c) driven
 * point by point to the grid's end, its rows and events recorded (cosim.solvers.
 * compiled_hybrid). */
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "cosim_runtime.h"
#include "model.h"

typedef struct {                 /* what Python reads back (CHybridResult) */
    long n_rows, n_events;
    double *rows;                /* per row: time, then the MODEL_NY outputs */
    double *event_times;
    int *event_ids;
    int status, block, bad_state, stop_event;
    double time;
    char message[512];
    char what[256];
    char stop_reason[256];
} Result;

typedef struct {
    CosimData d;
    CosimHybridSettings settings;
    CosimHybridRecorder recorder;
    Result *result;
    long n_steps, every, row_capacity, event_capacity;
    int out_of_memory;
} Run;

static int grow(void **buffer, long *capacity, long used, size_t item) {
    if (used < *capacity) return 0;
    long wanted = *capacity ? 2 * *capacity : 1024;
    void *bigger = realloc(*buffer, (size_t)wanted * item);
    if (!bigger) return 1;
    *buffer = bigger;
    *capacity = wanted;
    return 0;
}

static void on_row(void *context, double t, int kind, int event) {
    Run *r = (Run *)context;
    const CosimHybrid *h = &r->d.hy;
    Result *out = r->result;
    if (kind == COSIM_ROW_POINT && !event) {      /* a plain point: on the record grid? */
        const long k = h->k + 1;
        if (!h->on_grid || (k % r->every != 0 && k != r->n_steps)) return;
    }
    if (grow((void **)&out->rows, &r->row_capacity, out->n_rows,
             sizeof(double) * (MODEL_NY + 1))) { r->out_of_memory = 1; return; }
    double *row = out->rows + out->n_rows * (MODEL_NY + 1);
    row[0] = t;
    model_h_outputs(r->d.p, t, r->d.x, r->d.u, h->d, h->yh, row + 1);
    out->n_rows++;
}

static void on_event(void *context, double t, int e) {
    Run *r = (Run *)context;
    Result *out = r->result;
    long capacity = r->event_capacity;
    if (grow((void **)&out->event_times, &capacity, out->n_events, sizeof(double))
        || grow((void **)&out->event_ids, &r->event_capacity, out->n_events, sizeof(int))) {
        r->out_of_memory = 1;
        return;
    }
    out->event_times[out->n_events] = t;
    out->event_ids[out->n_events++] = e;
}

__attribute__((visibility("default")))
int cosim_hybrid_run(const double *p, const double *d0, double t_start, double step,
                     long n_steps, long every, double bound, double event_tolerance,
                     double min_event_interval, int max_event_iterations,
                     const double *clock_period, const double *clock_offset,
                     const int *timed_first, const int *timed_count, const double *timed_times,
                     double *x, Result *out) {
    Run *r = calloc(1, sizeof *r);
    memset(out, 0, sizeof *out);
    out->block = out->bad_state = out->stop_event = -1;
    if (!r) return out->status = 4;
    r->result = out;
    r->n_steps = n_steps;
    r->every = every;
    r->settings = (CosimHybridSettings){step, event_tolerance, min_event_interval,
                                        max_event_iterations, clock_period, clock_offset,
                                        timed_first, timed_count, timed_times};
    r->recorder = (CosimHybridRecorder){r, on_row, on_event};
    CosimData *d = &r->d;
    cosim_data_init(d, t_start);
    for (int i = 0; i < MODEL_NP; i++) d->p[i] = p[i];
    for (int i = 0; i < MODEL_ND; i++) d->hy.d[i] = d0[i];
    d->hy.settings = &r->settings;
    d->hy.recorder = &r->recorder;
    model_initial_state(d->p, d->x);
    d->initialized = 1;
    int status = 0;
    cosim_hybrid_begin(d, out->message, sizeof out->message);
    while (!r->out_of_memory && !d->hy.stopped && d->hy.k < n_steps) {
        const long k = d->hy.k;
        if (cosim_hybrid_advance(d, out->message, sizeof out->message)) { status = 1; break; }
        if (d->hy.k == k) continue;               /* not a grid point: no divergence check */
        for (int i = 0; i < MODEL_NX; i++)
            if (!(d->x[i] > -bound && d->x[i] < bound)) { out->bad_state = i; break; }
        if (out->bad_state >= 0) { status = 3; out->time = d->time; break; }
    }
    if (r->out_of_memory) status = 4;
    else if (status == 0 && d->hy.stopped) status = 2;
    if (status == 1) {
        out->block = d->hy.error_block;
        out->time = d->hy.error_time;
        memcpy(out->what, d->hy.error_what, sizeof out->what);
    }
    out->stop_event = d->hy.stopped ? d->hy.stop_event : -1;
    memcpy(out->stop_reason, d->hy.stop_reason, sizeof out->stop_reason);
    for (int i = 0; i < MODEL_NX; i++) x[i] = d->x[i];
    free(r);
    return out->status = status;
}

__attribute__((visibility("default")))
void cosim_hybrid_result_free(Result *out) {
    free(out->rows);
    free(out->event_times);
    free(out->event_ids);
    out->rows = NULL;
    out->event_times = NULL;
    out->event_ids = NULL;
}
"""


class CHybridResult(ctypes.Structure):
    """The C loop's ``Result``: rows, events and how the run ended."""

    _fields_ = [("n_rows", ctypes.c_long), ("n_events", ctypes.c_long),
                ("rows", ctypes.POINTER(ctypes.c_double)),
                ("event_times", ctypes.POINTER(ctypes.c_double)),
                ("event_ids", ctypes.POINTER(ctypes.c_int)),
                ("status", ctypes.c_int), ("block", ctypes.c_int),
                ("bad_state", ctypes.c_int), ("stop_event", ctypes.c_int),
                ("time", ctypes.c_double), ("message", ctypes.c_char * 512),
                ("what", ctypes.c_char * 256), ("stop_reason", ctypes.c_char * 256)]


def structural_schedule(model: GroupModel, schedule: HybridSchedule) -> HybridSchedule:
    """The schedule the library is compiled with: the clocks and time-event blocks only
    (their values are given at run time), so its source depends on the structure alone."""
    return HybridSchedule({name: (0.0, 0.0) for name in schedule.periods},
                          {name: [] for name in model.hybrid.time_event_blocks})


def structural_model(model: GroupModel) -> GroupModel:
    """The model as compiled: parameters and initial discrete states left out of the
    source (given at run time)."""
    hybrid = replace(model.hybrid, discrete_start=[0.0] * len(model.hybrid.discrete_start))
    return replace(without_parameter_values(model), hybrid=hybrid)


def run_tables(model: GroupModel, schedule: HybridSchedule) -> dict[str, np.ndarray]:
    """The run-time values of the schedule, in the C tables' order."""
    periods = [schedule.periods[u.block] for u in model.hybrid.updates]
    times, first, count = [], [], []
    for name in model.hybrid.time_event_blocks:
        first.append(len(times))
        count.append(len(schedule.time_events[name]))
        times += schedule.time_events[name]
    doubles = lambda v: np.array(v or [0.0], dtype=float)   # noqa: E731
    ints = lambda v: np.array(v or [0], dtype=np.intc)      # noqa: E731
    return {"period": doubles([p for p, _ in periods]), "offset": doubles([o for _, o in periods]),
            "first": ints(first), "count": ints(count), "times": doubles(times),
            "d0": doubles(model.hybrid.discrete_start)}


def _event_names(model: GroupModel) -> list[tuple[str, str, str]]:
    """(block, kind, function) of each C event index: the crossings, then the time events."""
    hybrid = model.hybrid
    return ([(c.block, "zero_crossing", c.name) for c in hybrid.crossings]
            + [(b, "time", "next_time_event") for b in hybrid.time_event_blocks])


def _stop_reason(model: GroupModel, result: CHybridResult) -> str:
    """The Reset's own reason for stopping, else the master's words."""
    if 0 <= result.stop_event:
        names = _event_names(model)
        block, _, function = names[result.stop_event]
        event = TIME_EVENT if function == "next_time_event" else function
        reason = next((r.reason for r in model.hybrid.events
                       if r.block == block and r.event == event), "")
        if reason:
            return reason
    return result.stop_reason.decode(errors="replace")


def simulate_compiled_hybrid(diagram: Diagram, wiring: Wiring,
                             recorded: list[tuple[int, int, slice]],
                             progress: Progress | None = None) -> RawRun:
    """Run a hybrid diagram in C (module docstring); a failure midway is a status (the rows
    and events up to it are kept), as on the other engines."""
    settings = diagram.settings
    try:       # a nominal step of 1 s: the step is given at run time, the library serves all
        model = group_model(wiring, range(len(wiring.blocks)), 1.0, settings.substeps)
    except ExportError as error:
        raise ExportError(error.message.replace("cannot export", "cannot run compiled", 1)
                          + " (use simulation.engine: generated or interpreted)") from None
    model = with_derived_parameters(model)
    try:
        schedule = hybrid_schedule(model, diagram)
    except ExportError as error:     # too many time events to tabulate before the run
        raise ExportError(error.message.replace("in an FMU", "for the compiled engine")
                          + " (use simulation.engine: generated or interpreted)",
                          file=error.file, line=error.line) from None
    parameters, tables = parameter_vector(model), run_tables(model, schedule)
    library = ctypes.CDLL(str(build_library(structural_model(model), LOOP_SOURCE,
                                            schedule=structural_schedule(model, schedule))))
    run_loop = library.cosim_hybrid_run
    run_loop.restype = ctypes.c_int
    doubles, ints = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
    run_loop.argtypes = [doubles, doubles, ctypes.c_double, ctypes.c_double, ctypes.c_long,
                         ctypes.c_long, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                         ctypes.c_int, doubles, doubles, ints, ints, doubles, doubles,
                         ctypes.POINTER(CHybridResult)]
    library.cosim_hybrid_result_free.argtypes = [ctypes.POINTER(CHybridResult)]
    x = np.zeros(max(len(model.states), 1))
    result = CHybridResult()
    started = clock.perf_counter()
    status = None
    with signals_held() as interrupt:     # the C loop cannot be stopped: keep what it did
        status = run_loop(parameters.ctypes.data_as(doubles), tables["d0"].ctypes.data_as(doubles),
                          settings.t_start, settings.step, settings.steps,
                          settings.record_every, settings.divergence_bound,
                          settings.event_tolerance, settings.min_event_interval,
                          settings.max_event_iterations,
                          tables["period"].ctypes.data_as(doubles),
                          tables["offset"].ctypes.data_as(doubles),
                          tables["first"].ctypes.data_as(ints),
                          tables["count"].ctypes.data_as(ints),
                          tables["times"].ctypes.data_as(doubles),
                          x.ctypes.data_as(doubles), ctypes.byref(result))
    wall = clock.perf_counter() - started
    try:
        run = _raw_run(model, wiring, recorded, result, wall)
    finally:
        library.cosim_hybrid_result_free(ctypes.byref(result))
    if status is None:                    # interrupted between the call's return and here
        raise interrupt[0]
    _ending(run, status, result, model, x, settings)
    if run.status == "diverged" and not np.all(np.isfinite(x)):
        named = _failure_named(diagram, wiring, recorded)
        if named is not None:
            return named
    run = _ended(run, interrupt, progress)
    if run.status == "stopped":
        run.message = run.stop_reason
    return run


def _failure_named(diagram: Diagram, wiring: Wiring, recorded) -> RawRun | None:
    """A state that became NaN or infinite in C may be a block failing (a division by
    zero, a domain error: Python raises where C goes on): the run again on the generated
    engine, which names the block and its exception, if it fails there (else None)."""
    from cosim.solvers.generated_hybrid import simulate_generated_hybrid
    again = simulate_generated_hybrid(diagram, wiring, recorded)
    return again if again.status == "failed" else None


def _raw_run(model: GroupModel, wiring: Wiring, recorded, result: CHybridResult,
             wall: float) -> RawRun:
    """The rows and events the C loop recorded, as a RawRun."""
    n_rows, width = result.n_rows, len(model.outputs) + 1
    rows = np.ctypeslib.as_array(result.rows, shape=(n_rows, width)).copy() if n_rows \
        else np.zeros((0, width))
    names = _event_names(model)
    events = []
    if result.n_events:
        times = np.ctypeslib.as_array(result.event_times, shape=(result.n_events,))
        ids = np.ctypeslib.as_array(result.event_ids, shape=(result.n_events,))
        events = [(float(t), *names[e]) for t, e in zip(times, ids)]
    run = RawRun(time=[float(t) for t in rows[:, 0]], records=[], wall_time_s=wall)
    run.signals = _signals(rows[:, 1:], model, wiring, recorded)
    run.events = events
    return run


def _ending(run: RawRun, status: int, result: CHybridResult, model: GroupModel,
            x: np.ndarray, settings) -> None:
    """How the run ended, as the Python master says it (status, error, stop reason)."""
    if status == FAILED:
        block = model.names[result.block] if result.block >= 0 else None
        run.status = "failed"
        run.error = SimulationError(result.what.decode(errors="replace"), block=block,
                                    time=result.time)
    elif status == DIVERGED:
        owner = model.states[result.bad_state].block
        state = [float(x[k]) for k, slot in enumerate(model.states) if slot.block == owner]
        run.status = "diverged"
        run.error = DivergenceError(divergence_message(state, settings.divergence_bound),
                                    block=owner, time=result.time)
    elif status == NO_MEMORY:
        run.status = "failed"
        run.error = SimulationError("out of memory for the compiled run's results",
                                    time=run.time[-1] if run.time else settings.t_start)
    elif status == STOPPED:
        run.status = "stopped"
        run.stop_reason = _stop_reason(model, result)
