"""The C of the batch loop (``cosim.solvers.compiled_batch``): what it records and
accumulates per case (``BATCH_COMMON``), the loop over the cases inside each step
(``BATCH_LOOP``, the Jacobi coupling's), and on the continuous coupling the loop over
lanes of cases (``cosim.solvers.batch_lanes``) with the values of time alone shared by the
cases (``memo_loop_source``).
"""
from __future__ import annotations

from cosim.codegen.c_expressions import c_function, emit_assignments
from cosim.codegen.group_model import GroupModel
from cosim.codegen.symbolic import Expr, Symbol
from cosim.solvers.batch_lanes import lane_loop_source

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

/* case c's outputs at step k: output j is y[j * stride] (stride 1: one case's array;
   LANES: its lane of the lane vectors) */
static void batch_record(const batch_out_t *o, long c, long k, const double *y,
                         long stride) {
    if (o->n_columns > 0) {
        double *row = o->records + (c * (o->n_steps + 1) + k) * o->n_columns;
        for (long j = 0; j < o->n_columns; j++) row[j] = y[o->columns[j] * stride];
    }
    for (long e = 0; e < o->n_elements; e++) {
        if (!o->windows[o->element_metric[e] * (o->n_steps + 1) + k]) continue;
        double v = y[o->element_column[e] * stride];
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
            batch_record(out, c, k, y, 1);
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


MEMO = r"""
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
    """The batch loop of a continuous-coupling model: its lane copies of the outputs and
    derivatives (``cosim.solvers.batch_lanes``) reading the time-only values from the
    memo (``MEMO``)."""
    outputs, derivatives, hoisted = _time_only(model)
    nw = max(1, len(hoisted))
    values = c_function("static void batch_time_values(double t, double *w)",
                       emit_assignments(hoisted, [f"w[{k}]" for k in range(len(hoisted))]),
                       "t", "w")
    return lane_loop_source(model, outputs, derivatives,
                            "\n".join([values, MEMO.replace("NW", str(nw))]))
