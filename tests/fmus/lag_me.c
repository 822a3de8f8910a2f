/* Test FMU (FMI 2.0 Model Exchange): a first-order lag whose output feeds through from its
 * input, no events.  State x; x' = (u - x) / T, output y = x + d u (d: direct feedthrough).
 * After enter_time (terminate_time) fmi2CompletedIntegratorStep asks for event mode (to
 * terminate).  Written for the cosim tests (an ME FMU the fast loops must evaluate after
 * its inputs). Its directional derivatives are exact (MODEL_DIRECTIONAL); an XML declaring
 * providesDirectionalDerivative="true" lets an importer use them.
 */
#define MODEL_GUID "{8b2e4c1a-7d3f-4e9b-b6a0-2c5d9e1f7a34}"
#define N_REALS 8
#define MODEL_COMPLETED
#define MODEL_ENTERS_EVENT
#define MODEL_DIRECTIONAL
#define N_STATES 1
#define N_INDICATORS 0
enum { X, DER_X, U, Y, T_LAG, D, ENTER_TIME, TERMINATE_TIME };
#define STATE_VRS {X}
#define DERIVATIVE_VRS {DER_X}

typedef struct { int unused; } ModelData;

#include "fmi2_frame.h"   /* declares the model_* functions defined below */

static int model_completed(Instance *c) { return c->time > c->r[TERMINATE_TIME]; }

static int model_enters_event(Instance *c) { return c->time > c->r[ENTER_TIME]; }

static void model_start(Instance *c) {
    c->r[X] = 0.0; c->r[U] = 0.0; c->r[T_LAG] = 0.1; c->r[D] = 0.5;
    c->r[ENTER_TIME] = 1e300; c->r[TERMINATE_TIME] = 1e300;
}

static void model_update(Instance *c) {
    c->r[DER_X] = (c->r[U] - c->r[X]) / c->r[T_LAG];
    c->r[Y] = c->r[X] + c->r[D] * c->r[U];
}

static double model_partial(Instance *c, fmi2ValueReference unknown, fmi2ValueReference known) {
    double T = c->r[T_LAG];
    if (unknown == DER_X) return known == X ? -1.0 / T : known == U ? 1.0 / T : 0.0;
    if (unknown == Y) return known == X ? 1.0 : known == U ? c->r[D] : 0.0;
    return 0.0;
}

static void model_indicators(Instance *c, double z[]) { (void)c; (void)z; }

static int model_check(Instance *c, const char *function) { (void)c; (void)function; return fmi2OK; }

static int model_event(Instance *c, void *p) { (void)p; model_update(c); return fmi2OK; }

static int model_do_step(Instance *c, double t, double h) { return unsupported(c, "fmi2DoStep"); }
