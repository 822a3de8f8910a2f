/* cosim runtime for hybrid models: the hybrid master of cosim.solvers.hybrid, in C, for
 * the FMUs of blocks with discrete states, sample instants, time events and zero
 * crossings. Part of cosim; no FMI types.
 *
 * Co-Simulation: cosim_hybrid_do_step(t, H) goes from point to point as the master does:
 * a segment ends at the next of the grid point t0 + k MODEL_STEP, a discrete block's
 * sample instant, a time event, or t + H; RK4 with MODEL_SUBSTEPS steps over it (the
 * whole state, outputs inside the group evaluated at every stage); the zero crossings at
 * its end compared with their sides; a crossing located by the Illinois search of
 * cosim.solvers.events.locate_crossing (bracket max(MODEL_EVENT_TOLERANCE, 4 ulp)). At a
 * point: the events (time events, then crossings; on_event of each from the values before
 * any reset; the resets; the outputs again; the event iteration), the held outputs of the
 * blocks at their instants, then their updates. With H a multiple of MODEL_STEP the FMU
 * takes the master's steps and gives its numbers.
 *
 * Model Exchange: the event indicators are the zero-crossing functions; the next time
 * event the next sample instant or time event; event mode (cosim_hybrid_event) does what
 * the master does at a point, without integrating.
 *
 * The compiled engine (cosim.solvers.compiled_hybrid) runs the same master on a whole
 * diagram: cosim_hybrid_advance point by point, its step, event settings and tables given
 * at run time (h->settings; an FMU's are its model.h defines and model.c tables) and a
 * recorder called where the Python master records a row or an event (h->recorder, NULL in
 * an FMU). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cosim_runtime.h"

#if MODEL_HYBRID

#define NZ MODEL_ARRAY(MODEL_NZ)
#define NX MODEL_ARRAY(MODEL_NX)
#define ND MODEL_ARRAY(MODEL_ND)
#define NCLOCK MODEL_ARRAY(MODEL_NCLOCK)
#define MAX_EVENTS_PER_STEP 10000
#define MAX_LOCATE_ITERATIONS 200
#define COINCIDENT 1e-12

/* as cosim.solvers.discrete.coincident: an infinite time (no next event) is no instant */
static int coincident(double a, double b) {
    if (a == b) return 1;
    const double scale = COINCIDENT * fmax(1.0, fmax(fabs(a), fabs(b)));
    return fabs(a - b) <= scale && scale < INFINITY;
}

static double ulp(double b) {
    const double a = fabs(b);
    return nextafter(a, INFINITY) - a;
}

/* the model's own settings and tables (a compiled run gives its own: CosimHybridSettings) */
static const CosimHybridSettings model_settings = {
    MODEL_STEP, MODEL_EVENT_TOLERANCE, MODEL_MIN_EVENT_INTERVAL, MODEL_MAX_EVENT_ITERATIONS,
    model_clock_period, model_clock_offset, model_timed_first, model_timed_count,
    model_timed_times};

static int fail_at(CosimHybrid *h, char *msg, size_t size, const char *what, int block,
                   double t) {
    h->error_block = block;
    h->error_time = t;
    snprintf(h->error_what, sizeof h->error_what, "%s", what);
    snprintf(msg, size, "block '%s' at t = %.12g s: %s", model_block_names[block], t, what);
    return 1;
}

static void record_row(const CosimHybrid *h, double t, int kind, int event) {
    if (h->recorder) h->recorder->row(h->recorder->context, t, kind, event);
}

/* -- evaluating ------------------------------------------------------------------------ */
typedef struct { const double *p; const double *d; const double *yh; } Context;

static void system_derivatives(void *context, double t, const double *x, const double *u,
                               double *dx) {
    const Context *c = (const Context *)context;
    model_h_derivatives(c->p, t, x, u, c->d, c->yh, dx);
}

/* the state after h (s) from (t, x0): RK4 with MODEL_SUBSTEPS steps (the master's
 * integrate_from) */
static void integrate(const CosimData *d, double t, const double *x0, double h, double *x) {
    Context context = {d->p, d->hy.d, d->hy.yh};
    double work[5 * NX];
    for (int i = 0; i < MODEL_NX; i++) x[i] = x0[i];
    if (MODEL_NX > 0)
        cosim_rk4(system_derivatives, &context, t, h, MODEL_SUBSTEPS, MODEL_NX, x, d->u, work,
                  NULL);
}

static void crossings_at(const CosimData *d, double t, const double *x, double *z) {
    model_h_crossings(d->p, t, x, d->u, d->hy.d, d->hy.yh, z);
}

static double clock_next(const CosimHybrid *h, int c) {
    const CosimHybridSettings *s = h->settings;
    return h->t0 + s->clock_offset[c] + (double)h->clock_j[c] * s->clock_period[c];
}

static double timed_next(const CosimHybrid *h, int k) {
    const CosimHybridSettings *s = h->settings;
    return h->timed_pos[k] < s->timed_count[k]
        ? s->timed_times[s->timed_first[k] + h->timed_pos[k]] : INFINITY;
}

/* -- crossings' sides (cosim.solvers.crossings) ------------------------------------------ */
static int fires(int side, double z, int direction) {
    if (side < 0 && z >= 0.0) return direction != -1;
    if (side > 0 && z <= 0.0) return direction != 1;
    return 0;
}

static int fired(const CosimHybrid *h, const double *z, int *which) {
    int n = 0;
    for (int j = 0; j < MODEL_NZ; j++) {
        int f = !(z[j] == 0.0 && h->zero[j]) && fires(h->side[j], z[j],
                                                        model_crossing_direction[j]);
        if (which) which[j] = f;
        n += f;
    }
    return n;
}

static void accept(CosimHybrid *h, const double *z) {
    for (int j = 0; j < MODEL_NZ; j++) {
        if (z[j] > 0.0) { h->side[j] = 1; h->zero[j] = 0; }
        else if (z[j] < 0.0) { h->side[j] = -1; h->zero[j] = 0; }
        else if (h->side[j] != 0 && !h->zero[j]) { h->side[j] = -h->side[j]; h->zero[j] = 1; }
    }
}

/* after the resets: the crossings that fire again (which[j]); a value the event put at
 * exactly 0 (it was at_event[j] != 0 before) fires nothing and takes the side it had
 * before the event, noted in at_zero; one that was already 0 at the event keeps the side
 * accept gave it (as cosim.solvers.crossings.Crossings.settle) */
static int settle(CosimHybrid *h, const int *before, const double *at_event, const double *z,
                  int *which) {
    int n = 0;
    for (int j = 0; j < MODEL_NZ; j++) {
        which[j] = 0;
        if (z[j] == 0.0) {
            if (before[j] != 0 && at_event[j] != 0.0) { h->side[j] = before[j]; h->at_zero = 1; }
            h->zero[j] = 1;
            continue;
        }
        if (fires(h->side[j], z[j], model_crossing_direction[j])) { which[j] = 1; n++; }
        h->side[j] = z[j] > 0.0 ? 1 : -1;
        h->zero[j] = 0;
    }
    return n;
}

/* -- the Illinois search (cosim.solvers.events.locate_crossing) ------------------------- */
static int earliest(const double *za, const double *zb, const int *changed) {
    int best = -1;
    double key = 0.0;
    for (int j = 0; j < MODEL_NZ; j++) {
        if (!changed[j]) continue;
        double k = za[j] != zb[j] ? za[j] / (za[j] - zb[j]) : 0.0;
        if (best < 0 || k < key) { best = j; key = k; }
    }
    return best;
}

/* the earliest crossing event in (t, t1]: b just after it, x and z there */
static double locate(CosimData *d, double t, const double *x0, const double *z0, double t1,
                     double *x1, double *z1) {
    CosimHybrid *h = &d->hy;
    double a = t, b = t1, za[NZ], zb[NZ], zt[NZ], xt[NX], xb[NX];
    int changed[NZ], kept = 0;
    for (int j = 0; j < MODEL_NZ; j++) { za[j] = z0[j]; zb[j] = z1[j]; }
    for (int i = 0; i < MODEL_NX; i++) xb[i] = x1[i];
    fired(h, zb, changed);
    int i = earliest(za, zb, changed);
    double fa = za[i], fb = zb[i];
    for (int iteration = 0; iteration < MAX_LOCATE_ITERATIONS; iteration++) {
        if (b - a <= fmax(h->settings->event_tolerance, 4.0 * ulp(b))) break;
        double tau = fb != fa ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b);
        if (!(a < tau && tau < b)) tau = 0.5 * (a + b);
        integrate(d, t, x0, tau - t, xt);
        crossings_at(d, tau, xt, zt);
        if (fired(h, zt, changed)) {
            b = tau;
            for (int j = 0; j < MODEL_NZ; j++) zb[j] = zt[j];
            for (int k = 0; k < MODEL_NX; k++) xb[k] = xt[k];
            int first = earliest(za, zb, changed);
            if (first != i) { i = first; fa = za[first]; }
            else if (kept == 1) fa *= 0.5;
            fb = zb[i];
            kept = 1;
        } else {
            a = tau;
            for (int j = 0; j < MODEL_NZ; j++) za[j] = zt[j];
            fa = za[i];
            if (kept == -1) fb *= 0.5;
            kept = -1;
        }
    }
    for (int k = 0; k < MODEL_NX; k++) x1[k] = xb[k];
    for (int j = 0; j < MODEL_NZ; j++) z1[j] = zb[j];
    return b;
}

/* -- events ------------------------------------------------------------------------------ */
static int count_events(CosimData *d, double t, const int *pending, char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    const double window = h->settings->min_event_interval * fmax(1.0, fabs(t));
    char what[256];
    for (int e = 0; e < MODEL_NEVENTS; e++) {
        if (!pending[e]) continue;
        int block = model_event_block[e];
        if (++h->events_in_step > MAX_EVENTS_PER_STEP) {
            snprintf(what, sizeof what, "more than %d events within one communication step "
                     "(chattering)", MAX_EVENTS_PER_STEP);
            return fail_at(h, msg, size, what, block, t);
        }
        if (e >= MODEL_NZ) continue;                    /* a time event */
        if (h->has_last[block] && 0.0 < t - h->last_event[block]
                && t - h->last_event[block] <= window) {
            snprintf(what, sizeof what, "crossing '%s' fired %.3g s after the block's previous "
                     "event, closer than min_event_interval x max(1, |t|) = %.3g s (chattering "
                     "or Zeno)", model_event_names[e], t - h->last_event[block], window);
            return fail_at(h, msg, size, what, block, t);
        }
        h->last_event[block] = t;
        h->has_last[block] = 1;
    }
    return 0;
}

/* the held outputs of the blocks at their instants (now), or of every block */
static void evaluate_held(CosimData *d, double t, const int *now) {
    model_h_held(now, d->p, t, d->x, d->u, d->hy.d, d->hy.yh);
}

/* the event iteration did not settle: the blocks whose crossings keep firing, by name
 * (the Python master's message) */
static int unsettled(CosimHybrid *h, const int *pending, double t, char *msg, size_t size) {
    char what[256], names[160] = "";
    int first = -1, listed[MODEL_ARRAY(MODEL_NBLOCKS)];
    for (int b = 0; b < MODEL_NBLOCKS; b++) listed[b] = 0;
    for (int e = 0; e < MODEL_NZ; e++)
        if (pending[e]) listed[model_event_block[e]] = 1;
    for (;;) {                          /* the listed blocks in the order of their names */
        int next = -1;
        for (int b = 0; b < MODEL_NBLOCKS; b++)
            if (listed[b] == 1 && (next < 0
                                   || strcmp(model_block_names[b], model_block_names[next]) < 0))
                next = b;
        if (next < 0) break;
        listed[next] = 2;
        if (first < 0) first = next;
        size_t used = strlen(names);
        snprintf(names + used, sizeof names - used, "%s%s", used ? ", " : "",
                 model_block_names[next]);
    }
    snprintf(what, sizeof what, "the event iteration did not settle after "
             "max_event_iterations = %d iterations at one instant (crossings of block(s) %s "
             "keep firing)", h->settings->max_event_iterations, names);
    return fail_at(h, msg, size, what, first < 0 ? 0 : first, t);
}

/* the events at t: time events first, then crossings (pending[e]); resets, held outputs
 * again, and the event iteration until no crossing fires */
static int handle_events(CosimData *d, double t, const double *z, int *pending,
                         const int *instants, char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    int before[NZ], again[NZ], now[NCLOCK];
    double zn[NZ], xn[NX], dn[ND];
    for (int j = 0; j < MODEL_NZ; j++) before[j] = h->side[j];
    accept(h, z);
    for (int iteration = 0; iteration < h->settings->max_event_iterations; iteration++) {
        if (count_events(d, t, pending, msg, size)) return 1;
        int changed[MODEL_ARRAY(MODEL_NBLOCKS)];
        for (int b = 0; b < MODEL_NBLOCKS; b++) changed[b] = 0;
        for (int i = 0; i < MODEL_NX; i++) xn[i] = d->x[i];
        for (int i = 0; i < MODEL_ND; i++) dn[i] = h->d[i];
        /* every on_event from the values before any reset, applied in order */
        for (int k = 0; k < MODEL_NEVENTS; k++) {
            int e = k < MODEL_NEVENTS - MODEL_NZ ? MODEL_NZ + k : k - (MODEL_NEVENTS - MODEL_NZ);
            if (!pending[e]) continue;
            if (h->recorder) h->recorder->event(h->recorder->context, t, e);
            int set = 0;
            int stop = model_h_event(e, d->p, t, d->x, d->u, h->d, h->yh, xn, dn, &set);
            if (set) changed[model_event_block[e]] = 1;
            if (stop && !h->stopped) {
                h->stopped = 1;
                h->stop_event = e;
                snprintf(h->stop_reason, sizeof h->stop_reason, "block '%s' asked to stop at "
                         "its event '%s' at t = %.12g s", model_block_names[model_event_block[e]],
                         model_event_names[e], t);
            }
        }
        for (int i = 0; i < MODEL_NX; i++) d->x[i] = xn[i];
        for (int i = 0; i < MODEL_ND; i++) h->d[i] = dn[i];
        for (int c = 0; c < MODEL_NCLOCK; c++)
            now[c] = instants[c] || changed[model_clock_block[c]];
        evaluate_held(d, t, now);
        if (MODEL_NZ == 0) return 0;
        crossings_at(d, t, d->x, zn);
        if (!settle(h, before, z, zn, again)) return 0;
        for (int e = 0; e < MODEL_NEVENTS; e++) pending[e] = e < MODEL_NZ ? again[e] : 0;
    }
    return unsettled(h, pending, t, msg, size);
}

/* the time events of history blocks (Block.history_events) at t, after the other events:
 * their Resets applied, recorded as no event (cosim.solvers.hybrid._store_history) */
static void store_history(CosimData *d, double t, const int *timed, const int *instants) {
    CosimHybrid *h = &d->hy;
    int changed[MODEL_ARRAY(MODEL_NBLOCKS)], now[NCLOCK];
    double xn[NX], dn[ND];
    for (int b = 0; b < MODEL_NBLOCKS; b++) changed[b] = 0;
    for (int i = 0; i < MODEL_NX; i++) xn[i] = d->x[i];
    for (int i = 0; i < MODEL_ND; i++) dn[i] = h->d[i];
    for (int k = 0; k < MODEL_NTIMED; k++) {
        if (!(timed[k] && model_timed_quiet[k])) continue;
        int set = 0;
        model_h_event(MODEL_NZ + k, d->p, t, d->x, d->u, h->d, h->yh, xn, dn, &set);
        if (set) changed[model_event_block[MODEL_NZ + k]] = 1;
    }
    for (int i = 0; i < MODEL_NX; i++) d->x[i] = xn[i];
    for (int i = 0; i < MODEL_ND; i++) h->d[i] = dn[i];
    for (int c = 0; c < MODEL_NCLOCK; c++)
        now[c] = instants[c] || changed[model_clock_block[c]];
    evaluate_held(d, t, now);
}

static void instants_at(const CosimHybrid *h, double t, int *instants, int *any) {
    *any = 0;
    for (int c = 0; c < MODEL_NCLOCK; c++) {
        instants[c] = coincident(clock_next(h, c), t);
        *any |= instants[c];
    }
}

/* the second half of a point: the held outputs of the blocks at their instants (and the
 * crossings they fire), then their updates */
static int instants_tail(CosimData *d, double t, double *z, const int *instants, int any_now,
                         int event, int history, int watch, const int *timed, char *msg,
                         size_t size) {
    CosimHybrid *h = &d->hy;
    int pending[MODEL_ARRAY(MODEL_NEVENTS)];
    if (event || any_now || history) {
        evaluate_held(d, t, instants);
        if (any_now && MODEL_NZ > 0) {          /* outputs that jumped may fire crossings */
            int again[NZ];
            crossings_at(d, t, d->x, z);
            if (fired(h, z, again)) {
                record_row(h, t, COSIM_ROW_BEFORE_EVENT, 1);
                for (int e = 0; e < MODEL_NEVENTS; e++) pending[e] = e < MODEL_NZ ? again[e] : 0;
                if (handle_events(d, t, z, pending, instants, msg, size)) return 1;
                evaluate_held(d, t, instants);
                event = 1;
            }
        }
        if (watch) {                    /* the inputs after them (jumps), then the samples */
            cosim_hybrid_watch(d, t, 1);
            if (history) store_history(d, t, timed, instants);
        }
    }
    record_row(h, t, COSIM_ROW_POINT, event);
    if (!h->stopped) {                           /* the updates, after the outputs */
        double dn[ND];
        for (int i = 0; i < MODEL_ND; i++) dn[i] = h->d[i];
        for (int c = 0; c < MODEL_NCLOCK; c++)
            if (instants[c]) {
                model_h_update(c, d->p, t, d->x, d->u, h->d, h->yh, dn);
                h->clock_j[c]++;
            }
        for (int i = 0; i < MODEL_ND; i++) h->d[i] = dn[i];
    }
    if (!(event || any_now || history)) {
        for (int j = 0; j < MODEL_NZ; j++) h->z[j] = z[j];
    } else if (MODEL_NZ > 0) {
        crossings_at(d, t, d->x, h->z);
        accept(h, h->z);
    }
    return 0;
}

/* what happens at the point t (cosim.solvers.hybrid.HybridMaster._point): z the crossings
 * there, which[j] those that fired. With ``defer`` (the end of a doStep), sample instants
 * there wait for the importer's inputs at t: their half of the point runs at the next
 * output read or doStep (cosim_hybrid_flush), so a discrete block reads u(t_k) as on the
 * master */
static int at_point(CosimData *d, double t, double *z, const int *which, int defer,
                    char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    int pending[MODEL_ARRAY(MODEL_NEVENTS)], instants[NCLOCK], timed[MODEL_ARRAY(MODEL_NTIMED)];
    int event = 0, history = 0, any_now = 0;
    for (int e = 0; e < MODEL_NEVENTS; e++) pending[e] = 0;
    for (int j = 0; j < MODEL_NZ; j++) { pending[j] = which[j]; event |= which[j]; }
    for (int k = 0; k < MODEL_NTIMED; k++) {
        timed[k] = coincident(timed_next(h, k), t);
        const int quiet = timed[k] && model_timed_quiet[k];
        pending[MODEL_NZ + k] = timed[k] && !quiet;
        event |= pending[MODEL_NZ + k];
        history |= quiet;
    }
    instants_at(h, t, instants, &any_now);
    const int watch = MODEL_NWATCH > 0 && (event || any_now);
    if (event) record_row(h, t, COSIM_ROW_BEFORE_EVENT, 1);
    if (watch) cosim_hybrid_watch(d, t, 0);     /* the inputs before the point's events */
    if (event) {
        if (handle_events(d, t, z, pending, instants, msg, size)) return 1;
    } else {
        accept(h, z);
    }
    if (history && !watch) store_history(d, t, timed, instants);
    for (int k = 0; k < MODEL_NTIMED; k++)
        if (timed[k]) h->timed_pos[k]++;
    if (defer && any_now) {
        h->deferred = 1;
        h->deferred_watch = watch;
        h->deferred_history = history && watch;
        for (int k = 0; k < MODEL_NTIMED; k++) h->deferred_timed[k] = timed[k];
        return 0;
    }
    return instants_tail(d, t, z, instants, any_now, event, history, watch, timed, msg, size);
}

int cosim_hybrid_flush(CosimData *d, char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    int instants[NCLOCK], any_now;
    double z[NZ];
    if (!h->deferred) return 0;
    h->deferred = 0;
    instants_at(h, d->time, instants, &any_now);
    crossings_at(d, d->time, d->x, z);
    return instants_tail(d, d->time, z, instants, any_now, 0, h->deferred_history,
                         h->deferred_watch, h->deferred_timed, msg, size);
}

/* -- the run ----------------------------------------------------------------------------- */
void cosim_hybrid_init(CosimData *d) {
    CosimHybrid *h = &d->hy;
    memset(h, 0, sizeof *h);
    for (int i = 0; i < MODEL_ND; i++) h->d[i] = model_discrete_start[i];
    h->settings = &model_settings;
}

void cosim_hybrid_rebind(CosimData *d) {
    d->hy.settings = &model_settings;
    d->hy.recorder = NULL;
}

int cosim_hybrid_begin(CosimData *d, char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    const double t = d->time;
    int every[NCLOCK];
    (void)msg; (void)size;
    h->t0 = t;
    h->k = 0;
    for (int k = 0; k < MODEL_NTIMED; k++) {      /* the first time event after t */
        h->timed_pos[k] = 0;
        while (h->timed_pos[k] < h->settings->timed_count[k]
               && (timed_next(h, k) <= t || coincident(timed_next(h, k), t)))
            h->timed_pos[k]++;
    }
    for (int c = 0; c < MODEL_NCLOCK; c++) every[c] = 1;
    evaluate_held(d, t, every);
    {                            /* the history blocks' first sample: u(t_start) itself */
        int quiet[MODEL_ARRAY(MODEL_NTIMED)], history = 0;
        for (int k = 0; k < MODEL_NTIMED; k++) {
            quiet[k] = model_timed_quiet[k];
            history |= quiet[k];
        }
        if (history) store_history(d, t, quiet, every);
    }
    crossings_at(d, t, d->x, h->z);
    for (int j = 0; j < MODEL_NZ; j++) {
        h->side[j] = h->z[j] > 0.0 ? 1 : h->z[j] < 0.0 ? -1 : 0;
        h->zero[j] = 0;
    }
    record_row(h, t, COSIM_ROW_START, 0);
    double dn[ND];
    for (int i = 0; i < MODEL_ND; i++) dn[i] = h->d[i];
    for (int c = 0; c < MODEL_NCLOCK; c++)
        if (coincident(clock_next(h, c), t)) {
            model_h_update(c, d->p, t, d->x, d->u, h->d, h->yh, dn);
            h->clock_j[c]++;
        }
    for (int i = 0; i < MODEL_ND; i++) h->d[i] = dn[i];
    return 0;
}

void cosim_hybrid_outputs(const CosimData *d, double *y) {
    model_h_outputs(d->p, d->time, d->x, d->u, d->hy.d, d->hy.yh, y);
}

void cosim_hybrid_derivatives(const CosimData *d, double *dx) {
    model_h_derivatives(d->p, d->time, d->x, d->u, d->hy.d, d->hy.yh, dx);
}

void cosim_hybrid_indicators(const CosimData *d, double *z) {
    crossings_at(d, d->time, d->x, z);
}

double cosim_hybrid_next_time(const CosimData *d) {
    double next = INFINITY;
    for (int c = 0; c < MODEL_NCLOCK; c++) next = fmin(next, clock_next(&d->hy, c));
    for (int k = 0; k < MODEL_NTIMED; k++) next = fmin(next, timed_next(&d->hy, k));
    return next;
}

/* one segment from d->time to at most t_end and its point; 0 ok */
static int advance(CosimData *d, double t_end, char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    const double t = d->time;
    const double grid = h->t0 + (double)(h->k + 1) * h->settings->step;
    double target = fmin(grid, cosim_hybrid_next_time(d));
    int at_grid = coincident(target, grid);
    if (at_grid) target = grid;
    if (!at_grid && t_end < target && !coincident(t_end, target)) target = t_end;
    if (h->at_zero) {                    /* a reset left a crossing at 0: probe it */
        double probe = t + h->settings->min_event_interval * fmax(1.0, fabs(t));
        if (probe < target) { target = probe; at_grid = 0; }
        h->at_zero = 0;
    }
    double x0[NX], x[NX], z[NZ];
    int which[NZ];
    for (int i = 0; i < MODEL_NX; i++) x0[i] = d->x[i];
    integrate(d, t, x0, target - t, x);
    crossings_at(d, target, x, z);
    for (int j = 0; j < MODEL_NZ; j++) which[j] = 0;
    if (MODEL_NZ > 0 && fired(h, z, NULL)) {
        target = locate(d, t, x0, h->z, target, x, z);
        at_grid = target == grid;        /* located at the grid point itself: one point */
        crossings_at(d, target, x, z);
        fired(h, z, which);
    }
    for (int i = 0; i < MODEL_NX; i++) d->x[i] = x[i];
    d->time = target;
    h->on_grid = at_grid;
    if (at_point(d, target, z, which, coincident(target, t_end), msg, size)) return 1;
    if (at_grid) {
        h->k++;
        h->events_in_step = 0;
    }
    return 0;
}

int cosim_hybrid_advance(CosimData *d, char *msg, size_t size) {
    return advance(d, INFINITY, msg, size);
}

int cosim_hybrid_do_step(CosimData *d, double t, double H, char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    const double t_end = t + H;
    if (h->stopped) {
        snprintf(msg, size, "the simulation was asked to stop: %s", h->stop_reason);
        return 1;
    }
    if (h->failed) {
        snprintf(msg, size, "%s", h->error);
        return 1;
    }
    if (cosim_hybrid_flush(d, msg, size)) return 1;     /* the last point's instants */
    while (!h->stopped && d->time < t_end && !coincident(d->time, t_end)) {
        if (advance(d, t_end, msg, size)) return 1;
        for (int i = 0; i < MODEL_NX; i++)
            if (!isfinite(d->x[i]))
                return fail_at(h, msg, size, "a state became non-finite", 0, d->time);
    }
    return 0;
}

int cosim_hybrid_event(CosimData *d, int *x_changed, char *msg, size_t size) {
    CosimHybrid *h = &d->hy;
    double z[NZ], x_before[NX];
    int which[NZ];
    for (int i = 0; i < MODEL_NX; i++) x_before[i] = d->x[i];
    crossings_at(d, d->time, d->x, z);
    for (int j = 0; j < MODEL_NZ; j++) which[j] = 0;
    if (MODEL_NZ > 0) fired(h, z, which);
    h->events_in_step = 0;
    if (cosim_hybrid_flush(d, msg, size)) return 1;
    if (at_point(d, d->time, z, which, 0, msg, size)) return 1;
    h->at_zero = 0;
    *x_changed = 0;
    for (int i = 0; i < MODEL_NX; i++) *x_changed |= d->x[i] != x_before[i];
    return 0;
}

#else
typedef int cosim_hybrid_unused;      /* a model without events: nothing here */
#endif
