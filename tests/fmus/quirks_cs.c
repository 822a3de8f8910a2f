/* Test FMU (FMI 2.0 Co-Simulation) with the habits of FMUs other tools run, for the importer's
 * tests: y = k u + x, x' = u (exact over a step with u held), der(x) a local.
 *  - fmi2SetupExperiment applies the FMU's defaults again (k = 1), as some exported FMUs
 *    do: a value set before it is lost; and keeps the tolerance it was given (tol_seen,
 *    -1 if none);
 *  - every doStep keeps its noSetFMUStatePriorToCurrentPoint (no_set_seen); its FMU state can
 *    be got and set (canGetAndSetFMUstate in a variant of its XML);
 *  - a step that reaches or would pass stop_time ends at it, asks to terminate (fmi2Discard,
 *    then fmi2GetBooleanStatus(fmi2Terminated) true, fmi2LastSuccessfulTime = stop_time), as
 *    Reference FMUs' Stair does at the step that ends at 9 s.
 * Written for the cosim tests.
 */
#define MODEL_GUID "{5a1f3c2e-8d4b-4f6a-9e21-7b3c0d9e4f55}"
#define N_REALS 8
#define N_STATES 0
#define N_INDICATORS 0
#define STATE_VRS {0}
#define DERIVATIVE_VRS {0}
#define MODEL_SETUP
#define MODEL_STATES
enum { U, Y, K, X, DX, TOL_SEEN, NO_SET_SEEN, STOP_TIME };

typedef struct { int unused; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) {
    c->r[U] = 0.0; c->r[K] = 1.0; c->r[X] = 0.0; c->r[TOL_SEEN] = -2.0;
    c->r[NO_SET_SEEN] = -1.0; c->r[STOP_TIME] = 1e300;
}
static void model_setup(Instance *c, int tolerance_defined, double tolerance) {
    c->r[K] = 1.0;                                   /* the defaults, again */
    c->r[TOL_SEEN] = tolerance_defined ? tolerance : -1.0;
}
static void model_update(Instance *c) {
    c->r[Y] = c->r[K] * c->r[U] + c->r[X];
    c->r[DX] = c->r[U];
    c->r[NO_SET_SEEN] = c->no_set_prior;
}
static int model_event(Instance *c, void *info) { return unsupported(c, "fmi2NewDiscreteStates"); }
static void model_indicators(Instance *c, double z[]) { }
static int model_check(Instance *c, const char *function) { return fmi2OK; }

static int model_do_step(Instance *c, double t, double h) {
    if (t + h > c->r[STOP_TIME] - 1e-12) {
        c->r[X] += c->r[U] * (c->r[STOP_TIME] - t);
        model_update(c);
        c->time = c->r[STOP_TIME];
        c->terminated = 1;
        if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Discard,
                                       "logStatusDiscard", "stop_time reached: terminate");
        return fmi2Discard;
    }
    c->r[X] += c->r[U] * h;
    model_update(c);
    return fmi2OK;
}
