/* Test FMU (FMI 2.0 Model Exchange) with time events and no continuous state: a counter
 * (a discrete Real output) that starts at 1 and goes up by one at t = 1, 2, 3, ... s
 * (fmi2NewDiscreteStates gives the next time event).  At the event where the counter would
 * pass stop_count it asks to terminate instead (Reference FMUs' Stair stops at 9 s so).
 * Written for the cosim tests.
 */
#define MODEL_GUID "{6e2b9a41-3c5d-4f7e-8a19-2b4c6d8e0f13}"
#define N_REALS 3
#define N_STATES 0
#define N_INDICATORS 0
enum { COUNTER, PERIOD, STOP_COUNT };
#define STATE_VRS {0}
#define DERIVATIVE_VRS {0}

typedef struct { double next; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) { c->r[COUNTER] = 1.0; c->r[PERIOD] = 1.0; c->r[STOP_COUNT] = 1e300;
    c->data.next = 0.0; }
static void model_update(Instance *c) { (void)c; }
static void model_indicators(Instance *c, double z[]) { (void)c; (void)z; }
static int model_check(Instance *c, const char *function) { (void)c; (void)function; return fmi2OK; }
static int model_event(Instance *c, void *p) {
    fmi2EventInfo *info = (fmi2EventInfo *)p;
    if (c->data.next == 0.0) c->data.next = c->time + c->r[PERIOD];   /* at initialization */
    else if (c->time >= c->data.next - 1e-12) {
        if (c->r[COUNTER] + 1.0 > c->r[STOP_COUNT]) { info->terminateSimulation = fmi2True; return fmi2OK; }
        c->r[COUNTER] += 1.0;
        c->data.next += c->r[PERIOD];
    }
    info->nextEventTimeDefined = fmi2True;
    info->nextEventTime = c->data.next;
    return fmi2OK;
}
static int model_do_step(Instance *c, double t, double h) { return unsupported(c, "fmi2DoStep"); }
