/* Test FMU (FMI 2.0 Model Exchange) that leaves its event indicator at exactly 0 after
 * each event: a ratchet.  State x with x' = cos(t) (x = sin t); event indicator
 * z = x - level.  At every event after initialization the counter goes up by one and
 * level = x, so z is 0 after the event.  A master that takes 0 as a side re-fires at the next step as x
 * moves on (an event per step while x rises); FMPy and CVODE see two events over 3 s:
 * x rising through level0 and falling through it again.  Written for the cosim tests.
 */
#define MODEL_GUID "{3f1d2c4b-7a8e-4b9c-9d0e-5a6b7c8d9e01}"
#define N_REALS 5
#define N_STATES 1
#define N_INDICATORS 1
enum { X, DER_X, LEVEL, EVENTS, LEVEL0 };
#define STATE_VRS {X}
#define DERIVATIVE_VRS {DER_X}

typedef struct { int started; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) {
    c->r[X] = 0.0; c->r[LEVEL0] = 0.5; c->r[LEVEL] = 0.5; c->r[EVENTS] = 0.0;
    c->data.started = 0;
}
static void model_update(Instance *c) { c->r[DER_X] = cos(c->time); }
static void model_indicators(Instance *c, double z[]) { z[0] = c->r[X] - c->r[LEVEL]; }
static int model_check(Instance *c, const char *function) { (void)c; (void)function; return fmi2OK; }
static int model_event(Instance *c, void *p) {
    (void)p;
    if (!c->data.started) {                /* the initial event iteration */
        c->data.started = 1; c->r[LEVEL] = c->r[LEVEL0]; model_update(c); return fmi2OK;
    }
    c->r[EVENTS] += 1.0;                   /* every event the master asks for */
    c->r[LEVEL] = c->r[X];                 /* the indicator is 0 after it */
    model_update(c);
    return fmi2OK;
}
static int model_do_step(Instance *c, double t, double h) { return unsupported(c, "fmi2DoStep"); }
