"""Ensembles in C: many cases of one diagram structure advanced together in one loop.

The diagram is compiled once (``cosim.solvers.compiled``: the same model, the same
functions, the same flags), with a second loop beside the single run's: at each
communication step it goes over the cases of the batch, each with its own parameter
vector (the tunable parameters, then the values derived from them), its own state and its
own status. A case whose state leaves the divergence bound (or becomes NaN) stops there
alone; the others go on. Each case does exactly the single run's operations in the same
order, so its numbers are the single run's bit for bit.

Only the columns asked for are recorded (``columns``: all the recorded signals' elements
for full results, or just those the metrics read), so a large ensemble keeps a few
signals per case rather than every output.
"""
from __future__ import annotations

import ctypes
import time as clock
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from cosim.codegen.c_emitter import _function, emit_assignments
from cosim.codegen.group_model import GroupModel, group_model
from cosim.codegen.symbolic import Expr, Symbol, constant, substitute, symbols_in
from cosim.core.methods import METHODS
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import ExportError
from cosim.solvers.compiled import (
    LOOP_SOURCE,
    _step_from_outputs,
    build_library,
    parameter_vector,
    signals_held,
    with_derived_parameters,
    without_parameter_values,
)

BATCH_COMMON = r"""
/* what the batch loop keeps of each case: the output columns asked for at every step
   (records), and the metrics' accumulators over their windows' recorded steps, in
   numpy's order (a sum from the first sample on, in time order; max and min keeping a
   NaN), so that the metrics are those of cosim.output.metrics on the recorded rows */
typedef struct {
    long n_steps, n_columns, n_elements;
    const long *columns;
    double *records;
    const signed char *windows;          /* [metric][step]: the step counts for it */
    const long *element_column;
    const long *element_metric;
    const long *element_op;              /* METRIC_OPS' order */
    double *acc;                         /* [case][element] */
    long *count;
} batch_out_t;

static void batch_record(const batch_out_t *o, long c, long k, const double *y) {
    if (o->n_columns > 0) {
        double *row = o->records + (c * (o->n_steps + 1) + k) * o->n_columns;
        for (long j = 0; j < o->n_columns; j++) row[j] = y[o->columns[j]];
    }
    for (long e = 0; e < o->n_elements; e++) {
        if (!o->windows[o->element_metric[e] * (o->n_steps + 1) + k]) continue;
        double v = y[o->element_column[e]];
        double *a = o->acc + c * o->n_elements + e;
        long *n = o->count + c * o->n_elements + e;
        switch (o->element_op[e]) {
        case 0: v = fabs(v); /* max_abs: the max of |v| */
                if (*n == 0 || (*a == *a && (v != v || v > *a))) *a = v; break;
        case 1: v = v * v;   /* rms: the sum of v*v */
                if (*n == 0) *a = v; else *a += v; break;
        case 2: if (*n == 0) *a = v; else *a += v; break;          /* mean */
        case 3: v = fabs(v); if (*n == 0) *a = v; else *a += v; break;   /* mean_abs */
        case 4: if (*n == 0 || (*a == *a && (v != v || v > *a))) *a = v; break;  /* max */
        case 5: if (*n == 0 || (*a == *a && (v != v || v < *a))) *a = v; break;  /* min */
        default: *a = v; break;                                    /* final */
        }
        (*n)++;
    }
}
"""

#: the metric operations the batch loop accumulates, in its codes' order
METRIC_OPS = ("max_abs", "rms", "mean", "mean_abs", "max", "min", "final")


class BatchOut(ctypes.Structure):
    """``batch_out_t``: what the batch loop records and accumulates."""

    _fields_ = [("n_steps", ctypes.c_long), ("n_columns", ctypes.c_long),
                ("n_elements", ctypes.c_long), ("columns", ctypes.c_void_p),
                ("records", ctypes.c_void_p), ("windows", ctypes.c_void_p),
                ("element_column", ctypes.c_void_p), ("element_metric", ctypes.c_void_p),
                ("element_op", ctypes.c_void_p), ("acc", ctypes.c_void_p),
                ("count", ctypes.c_void_p)]


BATCH_LOOP = r"""
__attribute__((visibility("default")))
long cosim_run_batch(const double *restrict P, long n_p, long n_cases, double t_start,
                     double h, long n_steps, double bound, double *X, double *X_before,
                     const batch_out_t *out, int *bad_state, long *last) {
    double y[MODEL_ARRAY(MODEL_NY)];
    double u[MODEL_ARRAY(MODEL_NU)] = {0};
    double zoh[MODEL_ARRAY(MODEL_NZOH)];
    double dx[MODEL_ARRAY(MODEL_NX)];
    const long n_x = MODEL_ARRAY(MODEL_NX);
    long running = n_cases;
    (void)dx;
    model_zoh_default(zoh);
    for (long c = 0; c < n_cases; c++) { bad_state[c] = -1; last[c] = -1; }
    for (long k = 0; k <= n_steps && running > 0; k++) {
        double t = t_start + (double)k * h;
        for (long c = 0; c < n_cases; c++) {
            if (last[c] >= 0) continue;
            const double *p = P + c * n_p;
            double *x = X + c * n_x;
            LOOP_OUTPUTS(t, x, u, y, dx);
            batch_record(out, c, k, y);
            if (k == n_steps) { last[c] = k; running--; continue; }
            memcpy(X_before + c * n_x, x, sizeof(double) * n_x);
            LOOP_STEP(t, h, x, u, y, dx, zoh);
            for (int i = 0; i < MODEL_NX; i++) {
                if (!(x[i] > -bound && x[i] < bound)) {
                    bad_state[c] = i; last[c] = k; running--; break;
                }
            }
        }
    }
    return n_cases - running;
}
"""


MEMO_LOOP = r"""
/* the values that depend on time alone, shared by the batch's cases: computed at the
   first case that needs them at a time t, kept for the few times of a step (its stages) */
#define MEMO_SLOTS 4
typedef struct { double t[MEMO_SLOTS]; double w[MEMO_SLOTS][NW]; int next; } memo_t;
static void memo_reset(memo_t *m) {
    for (int i = 0; i < MEMO_SLOTS; i++) m->t[i] = NAN;
    m->next = 0;
}
static const double *memo_at(memo_t *m, double t) {
    for (int i = 0; i < MEMO_SLOTS; i++) if (m->t[i] == t) return m->w[i];
    int i = m->next;
    m->next = (i + 1) % MEMO_SLOTS;
    m->t[i] = t;
    batch_time_values(t, m->w[i]);
    return m->w[i];
}
typedef struct { const double *p; memo_t *memo; } batch_context_t;
static void batch_system_derivatives(void *context, double t, const double *x,
                                     const double *u, double *dx) {
    const batch_context_t *c = (const batch_context_t *)context;
    batch_derivatives(c->p, t, x, u, dx, memo_at(c->memo, t));
}
#define BATCH_METHOD(f, context, t, h, x, u, work, dx) \
    cosim_METHOD(f, context, t, h, MODEL_SUBSTEPS, MODEL_NX, x, u, work, dx)

__attribute__((visibility("default")))
long cosim_run_batch(const double *restrict P, long n_p, long n_cases, double t_start,
                     double h, long n_steps, double bound, double *X, double *X_before,
                     const batch_out_t *out, int *bad_state, long *last) {
    double y[MODEL_ARRAY(MODEL_NY)];
    double u[MODEL_ARRAY(MODEL_NU)] = {0};
    double dx[MODEL_ARRAY(MODEL_NX)];
    double work[WORK * MODEL_ARRAY(MODEL_NX)];
    const long n_x = MODEL_ARRAY(MODEL_NX);
    long running = n_cases;
    static memo_t memo;
    memo_reset(&memo);
    for (long c = 0; c < n_cases; c++) { bad_state[c] = -1; last[c] = -1; }
    for (long k = 0; k <= n_steps && running > 0; k++) {
        double t = t_start + (double)k * h;
        for (long c = 0; c < n_cases; c++) {
            if (last[c] >= 0) continue;
            const double *p = P + c * n_p;
            double *x = X + c * n_x;
            batch_context_t context = {p, &memo};
            batch_outputs_and_derivatives(p, t, x, u, y, dx, memo_at(&memo, t));
            batch_record(out, c, k, y);
            if (k == n_steps) { last[c] = k; running--; continue; }
            memcpy(X_before + c * n_x, x, sizeof(double) * n_x);
            if (MODEL_NX > 0) BATCH_METHOD(batch_system_derivatives, (void *)&context, t, h,
                                           x, u, work, dx);
            for (int i = 0; i < MODEL_NX; i++) {
                if (!(x[i] > -bound && x[i] < bound)) {
                    bad_state[c] = i; last[c] = k; running--; break;
                }
            }
        }
    }
    return n_cases - running;
}
"""


def _time_only(model: GroupModel) -> tuple[list[Expr], list[Expr], list[Expr]]:
    """The model's outputs and derivatives with every largest sub-expression of time
    alone (``sin(2 t)``, ...) replaced by ``w[k]``, and those sub-expressions: the
    batch's cases share them (computed once per time, the same operations)."""
    kinds: dict[tuple, bool] = {}

    def of_time(e: Expr) -> bool:
        found = kinds.get(e.key)
        if found is None:
            if e.op == "const":
                found = True
            elif e.op == "sym":
                found = e.value.kind == "time"
            else:
                found = all(of_time(a) for a in e.args)
            kinds[e.key] = found
        return found

    shared: dict[tuple, int] = {}
    hoisted: list[Expr] = []
    memo: dict[int, Expr] = {}

    def rewrite(e: Expr) -> Expr:
        done = memo.get(id(e))
        if done is not None:
            return done
        if e.op in ("const", "sym"):
            result = e
        elif of_time(e):
            if e.key not in shared:
                shared[e.key] = len(hoisted)
                hoisted.append(e)
            result = Expr("sym", value=Symbol("w", (shared[e.key],)))
        else:
            result = Expr(e.op, tuple(rewrite(a) for a in e.args), e.value)
        memo[id(e)] = result
        return result

    return ([rewrite(e) for e in model.output_exprs],
            [rewrite(e) for e in model.derivative_exprs], hoisted)


def memo_loop_source(model: GroupModel) -> str:
    """The batch loop of a continuous-coupling model: its own copies of the outputs and
    derivatives reading the time-only values from the memo (``MEMO_LOOP``)."""
    outputs, derivatives, hoisted = _time_only(model)
    n_y, n_x = len(model.outputs), len(model.states)
    nw = max(1, len(hoisted))
    values = _function("static void batch_time_values(double t, double *w)",
                       emit_assignments(hoisted, [f"w[{k}]" for k in range(len(hoisted))]),
                       "t", "w")
    both = _function("static void batch_outputs_and_derivatives(const double *p, double t, "
                     "const double *x, const double *u, double *y, double *dx, "
                     "const double *w)",
                     emit_assignments(outputs + derivatives,
                                      [f"y[{k}]" for k in range(n_y)]
                                      + [f"dx[{k}]" for k in range(n_x)]),
                     "p", "t", "x", "u", "y", "dx", "w")
    rates = _function("static void batch_derivatives(const double *p, double t, "
                      "const double *x, const double *u, double *dx, const double *w)",
                      emit_assignments(derivatives, [f"dx[{k}]" for k in range(n_x)]),
                      "p", "t", "x", "u", "dx", "w")
    work = len(METHODS[model.method].stages) + 1
    loop = MEMO_LOOP.replace("NW", str(nw)).replace("cosim_METHOD", f"cosim_{model.method}") \
        .replace("WORK", str(work))
    return "\n".join([values, both, rates, loop])


@dataclass
class BatchModel:
    """A diagram compiled for batches: its model (parameters with their derived slots),
    the library's batch loop, and where each block's tunable parameters go in ``p``."""

    model: GroupModel
    base: np.ndarray                         # the base diagram's parameter vector
    library: ctypes.CDLL
    slots: dict[tuple[str, str], list[tuple[int, int | None]]]   # (block, param) -> slots
    n_base: int                              # slots before the derived ones
    reads: list[set[int]]                    # the slots each derived one is computed from

    def vector(self, tunable: Mapping[str, Mapping[str, object]]) -> np.ndarray:
        """The parameter vector of a case whose blocks' tunable parameters are
        ``tunable[block][param]`` (the others as in the base diagram); the derived slots
        computed by the same folding as a single run's (the same numbers)."""
        p = self.base.copy()
        changed = set()
        for block, values in tunable.items():
            for name, value in values.items():
                for k, e in self.slots.get((block, name), ()):
                    p[k] = float(value[e] if e is not None else value)
                    changed.add(k)
        derived = [k for k in range(self.n_base, len(self.model.params))
                   if self.reads[k - self.n_base] & changed]    # the others: as the base's
        if derived:
            mapping = {Symbol("p", (k,)): constant(float(p[k])) for k in range(self.n_base)}
            memo: dict = {}
            for k in derived:
                p[k] = float(substitute(self.model.params[k].derived, mapping, memo).value)
        return p

    def initial_state(self, p: np.ndarray) -> np.ndarray:
        """A case's initial state from its parameter vector."""
        x = np.zeros(max(len(self.model.states), 1))
        pointer = ctypes.POINTER(ctypes.c_double)
        self.library.cosim_initial_state(p.ctypes.data_as(pointer), x.ctypes.data_as(pointer))
        return x


def batch_model(diagram: Diagram, wiring: Wiring) -> BatchModel:
    """Compile (or find in the cache) the diagram's model with its batch loop; raises
    ExportError if a block cannot be generated."""
    settings = diagram.settings
    step = 1.0 if settings.coupling == "continuous" else settings.step
    try:
        model = group_model(wiring, range(len(wiring.blocks)), step, settings.substeps)
    except ExportError as error:
        raise ExportError(error.message.replace("cannot export", "cannot run compiled", 1)
                          + " (use engine: generated)") from None
    n_base = len(model.params)
    model = with_derived_parameters(replace(model, coupling=settings.coupling))
    batch_loop = BATCH_COMMON + (memo_loop_source(model) if model.coupling == "continuous"
                                 else BATCH_LOOP)
    loop = LOOP_SOURCE.replace("STEP_FROM_OUTPUTS", _step_from_outputs(model)) + batch_loop
    library = ctypes.CDLL(str(build_library(without_parameter_values(model), loop)))
    slots: dict[tuple[str, str], list[tuple[int, int | None]]] = {}
    for k, slot in enumerate(model.params[:n_base]):
        slots.setdefault((slot.block, slot.param), []).append((k, slot.index))
    pointer, longs = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_long)
    run = library.cosim_run_batch
    run.restype = ctypes.c_long
    run.argtypes = [pointer, ctypes.c_long, ctypes.c_long, ctypes.c_double, ctypes.c_double,
                    ctypes.c_long, ctypes.c_double, pointer, pointer, ctypes.POINTER(BatchOut),
                    ctypes.POINTER(ctypes.c_int), longs]
    reads = [{symbol.index[0] for symbol in symbols_in([slot.derived]) if symbol.kind == "p"}
             for slot in model.params[n_base:]]
    return BatchModel(model, parameter_vector(model), library, slots, n_base, reads)


@dataclass
class BatchRun:
    """What the batch loop hands back for one case: its records (steps x columns, up to
    ``last``), its metrics' accumulators and sample counts (one per metric element), its
    end state, the state before its last step, and which state element left the bound
    (-1: none)."""

    records: np.ndarray
    acc: np.ndarray
    count: np.ndarray
    last: int
    bad_state: int
    x: np.ndarray
    x_before: np.ndarray
    wall_time_s: float


@dataclass
class MetricElements:
    """The metric elements the loop accumulates: each one's output column, metric (its
    row of ``windows``) and operation (METRIC_OPS); ``windows[m, k]``: step k is a
    recorded row inside metric m's window."""

    columns: list[int]
    metrics: list[int]
    ops: list[int]
    windows: np.ndarray


def run_batch_loop(compiled: BatchModel, diagram: Diagram, vectors: Sequence[np.ndarray],
                   columns: Sequence[int], metrics: MetricElements | None = None
                   ) -> tuple[list[BatchRun], list[BaseException]]:
    """Advance every case (one parameter vector each) over the whole run in one C loop,
    recording the model outputs ``columns`` at every step and accumulating ``metrics``;
    returns each case's ``BatchRun`` and a Ctrl-C or SIGTERM that came while C ran (the
    loop finishes)."""
    settings = diagram.settings
    n_cases, n_steps = len(vectors), settings.steps
    P = np.ascontiguousarray(np.stack(vectors))
    X = np.ascontiguousarray(np.stack([compiled.initial_state(p) for p in vectors]))
    X_before = np.zeros_like(X)
    records = np.zeros((n_cases, n_steps + 1, len(columns)) if columns else (1, 1, 1))
    cols = np.asarray(list(columns) or [0], dtype=np.int_)
    metrics = metrics or MetricElements([], [], [], np.zeros((1, n_steps + 1), np.int8))
    n_elements = len(metrics.columns)
    element = [np.asarray(v or [0], dtype=np.int_)
               for v in (metrics.columns, metrics.metrics, metrics.ops)]
    windows = np.ascontiguousarray(metrics.windows, dtype=np.int8)
    acc = np.zeros((n_cases, max(n_elements, 1)))
    count = np.zeros((n_cases, max(n_elements, 1)), dtype=np.int_)
    out = BatchOut(n_steps, len(columns), n_elements, cols.ctypes.data, records.ctypes.data,
                   windows.ctypes.data, element[0].ctypes.data, element[1].ctypes.data,
                   element[2].ctypes.data, acc.ctypes.data, count.ctypes.data)
    bad = np.full(n_cases, -1, dtype=np.intc)
    last = np.full(n_cases, -1, dtype=np.int_)
    pointer, longs = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_long)
    started = clock.perf_counter()
    with signals_held() as interrupt:
        compiled.library.cosim_run_batch(
            P.ctypes.data_as(pointer), P.shape[1], n_cases, settings.t_start, settings.step,
            n_steps, settings.divergence_bound, X.ctypes.data_as(pointer),
            X_before.ctypes.data_as(pointer), ctypes.byref(out),
            bad.ctypes.data_as(ctypes.POINTER(ctypes.c_int)), last.ctypes.data_as(longs))
    wall = (clock.perf_counter() - started) / max(n_cases, 1)
    runs = [BatchRun(records[c] if columns else records[0, :0], acc[c, :n_elements],
                     count[c, :n_elements], int(last[c]), int(bad[c]), X[c], X_before[c],
                     wall) for c in range(n_cases)]
    return runs, interrupt
