/* Test FMU (FMI 2.0 Model Exchange): a bouncing ball with a state event, a time event
 * and an input.  States h (m), v (m/s); h' = v, v' = g + a_ext.  Event indicator z = h:
 * when h falls through 0, v = -e v; below v_min the ball comes to rest.  At t_kick a time
 * event adds kick to v.  After fail_time, fmi2GetDerivatives returns fmi2Error with a
 * logged message.  Written for the cosim tests.
 */
#define MODEL_GUID "{8c4e810f-3df3-4a00-8276-176fa3c9f002}"
#define N_REALS 11
#define N_STATES 2
#define N_INDICATORS 1
enum { H, DER_H, V, DER_V, G, E, V_MIN, T_KICK, KICK, A_EXT, FAIL_TIME };
#define STATE_VRS {H, V}
#define DERIVATIVE_VRS {DER_H, DER_V}

typedef struct { int resting; int kicked; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) {
    c->r[H] = 1.0; c->r[V] = 0.0; c->r[G] = -9.81; c->r[E] = 0.7; c->r[V_MIN] = 0.1;
    c->r[T_KICK] = 1e300; c->r[KICK] = 0.0; c->r[A_EXT] = 0.0; c->r[FAIL_TIME] = 1e300;
    c->data.resting = 0; c->data.kicked = 0;
}

static void model_update(Instance *c) {
    c->r[DER_H] = c->r[V];
    c->r[DER_V] = c->data.resting ? 0.0 : c->r[G] + c->r[A_EXT];
}

static void model_indicators(Instance *c, double z[]) { z[0] = c->data.resting ? 1.0 : c->r[H]; }

static int model_check(Instance *c, const char *function) {
    char message[160];
    if (c->time > c->r[FAIL_TIME]) {
        snprintf(message, sizeof message, "ball failed on purpose in %s: t = %g s > fail_time",
                 function, c->time);
        log_error(c, message);
        return fmi2Error;
    }
    return fmi2OK;
}

static int model_event(Instance *c, void *p) {
    fmi2EventInfo *info = (fmi2EventInfo *)p;
    if (!c->initialized) return fmi2OK;
    if (!c->data.resting && c->r[H] <= 0.0 && c->r[V] < 0.0) {
        c->r[H] = DBL_MIN;
        c->r[V] = -c->r[E] * c->r[V];
        if (c->r[V] < c->r[V_MIN]) { c->data.resting = 1; c->r[H] = 0.0; c->r[V] = 0.0; }
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
    if (!c->data.kicked && c->r[KICK] != 0.0 && c->time >= c->r[T_KICK]) {
        c->data.kicked = 1;
        c->data.resting = 0;
        c->r[V] += c->r[KICK];
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
    if (!c->data.kicked && c->r[KICK] != 0.0) {
        info->nextEventTimeDefined = fmi2True;
        info->nextEventTime = c->r[T_KICK];
    }
    model_update(c);
    return fmi2OK;
}

static int model_do_step(Instance *c, double t, double h) { return unsupported(c, "fmi2DoStep"); }
