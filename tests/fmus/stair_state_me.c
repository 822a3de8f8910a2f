/* Test FMU (FMI 2.0 Model Exchange) with a continuous state and time events: a counter
 * (a discrete Real output) that starts at 1 and goes up by one every ``period`` s (the
 * next time event from fmi2NewDiscreteStates), beside a state x with x' = counter, so the
 * state's slope follows the counter.  Written for the cosim tests.
 */
#define MODEL_GUID "{6e2b9a41-3c5d-4f7e-8a19-2b4c6d8e0f14}"
#define N_REALS 4
#define N_STATES 1
#define N_INDICATORS 0
enum { COUNTER, PERIOD, X, DER_X };
#define STATE_VRS {X}
#define DERIVATIVE_VRS {DER_X}

typedef struct { double next; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) {
    c->r[COUNTER] = 1.0; c->r[PERIOD] = 1.0; c->r[X] = 0.0; c->data.next = 0.0;
}
static void model_update(Instance *c) { c->r[DER_X] = c->r[COUNTER]; }
static void model_indicators(Instance *c, double z[]) { (void)c; (void)z; }
static int model_check(Instance *c, const char *function) { (void)c; (void)function; return fmi2OK; }
static int model_event(Instance *c, void *p) {
    fmi2EventInfo *info = (fmi2EventInfo *)p;
    if (c->data.next == 0.0) c->data.next = c->time + c->r[PERIOD];   /* at initialization */
    else if (c->time >= c->data.next - 1e-12) {
        c->r[COUNTER] += 1.0;
        c->data.next += c->r[PERIOD];
    }
    info->nextEventTimeDefined = fmi2True;
    info->nextEventTime = c->data.next;
    model_update(c);
    return fmi2OK;
}
static int model_do_step(Instance *c, double t, double h) { return unsupported(c, "fmi2DoStep"); }
