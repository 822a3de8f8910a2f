/* Test FMU (FMI 2.0 Model Exchange): the Van der Pol oscillator, no events.  States x, v;
 * x' = v, v' = mu (1 - x^2) v - x + u, outputs x and v (not fed through from u).  After
 * fail_time, fmi2GetDerivatives returns fmi2Error with a logged message; a time event at
 * time_event (nothing changes at it); after terminate_time, fmi2CompletedIntegratorStep
 * asks to terminate.  Written for the
 * cosim tests and benchmarks/bench_fmu_overhead.py (cosim against fmpy's CVode).
 */
#define MODEL_GUID "{3f1d6a52-91c4-4b7e-a2c9-5d0e7b8f4a11}"
#define N_REALS 9
#define N_STATES 2
#define N_INDICATORS 0
enum { X, DER_X, V, DER_V, MU, U, FAIL_TIME, TIME_EVENT, TERMINATE_TIME };
#define MODEL_COMPLETED
#define STATE_VRS {X, V}
#define DERIVATIVE_VRS {DER_X, DER_V}

typedef struct { int unused; } ModelData;

#include "fmi2_frame.h"   /* declares the model_* functions defined below */

static void model_start(Instance *c) {
    c->r[X] = 2.0; c->r[V] = 0.0; c->r[MU] = 1.0; c->r[U] = 0.0; c->r[FAIL_TIME] = 1e300;
    c->r[TIME_EVENT] = 1e300; c->r[TERMINATE_TIME] = 1e300;
}

static void model_update(Instance *c) {
    double x = c->r[X], v = c->r[V];
    c->r[DER_X] = v;
    c->r[DER_V] = c->r[MU] * (1.0 - x * x) * v - x + c->r[U];
}

static void model_indicators(Instance *c, double z[]) { (void)c; (void)z; }

static int model_check(Instance *c, const char *function) {
    char message[160];
    if (c->time > c->r[FAIL_TIME]) {
        snprintf(message, sizeof message, "van der pol failed on purpose in %s: t = %g s > "
                 "fail_time", function, c->time);
        log_error(c, message);
        return fmi2Error;
    }
    return fmi2OK;
}

static int model_event(Instance *c, void *p) {
    fmi2EventInfo *info = (fmi2EventInfo *)p;
    if (c->r[TIME_EVENT] < 1e300 && c->time < c->r[TIME_EVENT]) {
        info->nextEventTimeDefined = fmi2True;
        info->nextEventTime = c->r[TIME_EVENT];
    }
    model_update(c);
    return fmi2OK;
}

static int model_completed(Instance *c) { return c->time > c->r[TERMINATE_TIME]; }

static int model_do_step(Instance *c, double t, double h) { return unsupported(c, "fmi2DoStep"); }
