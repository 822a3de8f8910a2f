/* Test FMU (FMI 2.0 Co-Simulation): first-order low-pass y' = (k u - y) / T, advanced
 * over each doStep exactly (zero-order hold on u): y+ = k u + (y - k u) exp(-h / T).
 * Outputs: y (no feedthrough) and yd = y + d u (direct feedthrough of u).
 * Error injection: doStep past fail_time returns fmi2Error, past discard_time fmi2Discard,
 * each with a logged message. Written for the cosim tests.
 */
#define MODEL_GUID "{8c4e810f-3df3-4a00-8276-176fa3c9f001}"
#define N_REALS 8
#define N_STATES 0
#define N_INDICATORS 0
#define STATE_VRS {0}
#define DERIVATIVE_VRS {0}
enum { U, Y, YD, K, T, D, FAIL_TIME, DISCARD_TIME };

typedef struct { int unused; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) {
    c->r[U] = 0.0; c->r[Y] = 0.0; c->r[K] = 1.0; c->r[T] = 0.01; c->r[D] = 0.0;
    c->r[FAIL_TIME] = 1e300; c->r[DISCARD_TIME] = 1e300;
}
static void model_update(Instance *c) { c->r[YD] = c->r[Y] + c->r[D] * c->r[U]; }
static int model_event(Instance *c, void *info) { return unsupported(c, "fmi2NewDiscreteStates"); }
static void model_indicators(Instance *c, double z[]) { }
static int model_check(Instance *c, const char *function) { return fmi2OK; }

static int model_do_step(Instance *c, double t, double h) {
    char message[160];
    double ku = c->r[K] * c->r[U];
    if (t + h > c->r[FAIL_TIME] + 1e-12) {
        snprintf(message, sizeof message, "filter failed on purpose: fail_time = %g s reached",
                 c->r[FAIL_TIME]);
        log_error(c, message);
        return fmi2Error;
    }
    if (t + h > c->r[DISCARD_TIME] + 1e-12) {
        snprintf(message, sizeof message, "filter cannot step past discard_time = %g s",
                 c->r[DISCARD_TIME]);
        if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Discard,
                                       "logStatusDiscard", "%s", message);
        return fmi2Discard;
    }
    c->r[Y] = ku + (c->r[Y] - ku) * exp(-h / c->r[T]);
    model_update(c);
    return fmi2OK;
}
