/* Test FMU (FMI 2.0, Co-Simulation and Model Exchange): Real, Integer, Enumeration, Boolean
 * and String variables.  Written for the cosim tests.
 *
 * State x: x' = k (u + n_in - x) (Real input u, Integer input n_in); CS advances it exactly
 * over each step (inputs held).  A rising edge of the Boolean input b_in resets x to 0 (ME:
 * in the event iteration; CS: at the communication point).  Outputs: y = x (Real),
 * n_out = n_in, mode_out = mode_in (Enumeration), b_out = !b_in, label_length =
 * strlen(label) (String parameter).  Integer, Enumeration and Boolean inputs are discrete:
 * in ME they are refused outside initialization and event mode, as FMI 2 says.
 */
#define MODEL_GUID "{3e9a4c1d-52b7-4f60-8c1e-7d2a9b0f6e15}"
#define N_REALS 5
#define N_STATES 1
#define N_INDICATORS 0
#define MODEL_TYPED_IO
enum { X, DER_X, Y, U, K };                                    /* Real value references */
enum { N_IN, N_OUT, MODE_IN, MODE_OUT, LABEL_LENGTH, N_INTEGERS };   /* Integer ones */
enum { B_IN, B_OUT, N_BOOLEANS };                              /* Boolean ones */
#define STATE_VRS {X}
#define DERIVATIVE_VRS {DER_X}

typedef struct { int integers[N_INTEGERS]; int b_in, b_before; char label[64]; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) {
    c->r[X] = 1.0; c->r[U] = 0.0; c->r[K] = 1.0;
    memset(c->data.integers, 0, sizeof c->data.integers);
    c->data.integers[MODE_IN] = 1;
    c->data.b_in = 0; c->data.b_before = 0;
    snprintf(c->data.label, sizeof c->data.label, "abc");
}

static void model_update(Instance *c) {
    ModelData *d = &c->data;
    c->r[DER_X] = c->r[K] * (c->r[U] + d->integers[N_IN] - c->r[X]);
    c->r[Y] = c->r[X];
    d->integers[N_OUT] = d->integers[N_IN];
    d->integers[MODE_OUT] = d->integers[MODE_IN];
    d->integers[LABEL_LENGTH] = (int)strlen(d->label);
}

static void model_indicators(Instance *c, double z[]) {}
static int model_check(Instance *c, const char *function) { return fmi2OK; }

static int reset_on_rising_edge(Instance *c) {
    int rising = c->data.b_in && !c->data.b_before;
    if (rising) c->r[X] = 0.0;
    c->data.b_before = c->data.b_in;
    return rising;
}

static int model_event(Instance *c, void *p) {
    fmi2EventInfo *info = (fmi2EventInfo *)p;
    if (!c->initialized) return fmi2OK;
    if (reset_on_rising_edge(c)) info->valuesOfContinuousStatesChanged = fmi2True;
    model_update(c);
    return fmi2OK;
}

static int model_do_step(Instance *c, double t, double h) {
    double target;
    reset_on_rising_edge(c);
    target = c->r[U] + c->data.integers[N_IN];
    c->r[X] = target + (c->r[X] - target) * exp(-c->r[K] * h);
    model_update(c);
    return fmi2OK;
}

/* ---- Integer, Boolean, String --------------------------------------------------------- */
static fmi2Status discrete_settable(Instance *c, const char *what) {
    char message[160];
    if (c->type == fmi2CoSimulation || !c->initialized || c->in_event_mode) return fmi2OK;
    snprintf(message, sizeof message, "%s: a discrete input cannot be set in "
             "continuous-time mode", what);
    log_error(c, message);
    return fmi2Error;
}

FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Integer v[]) {
    Instance *i = (Instance *)c;
    size_t k;
    model_update(i);
    for (k = 0; k < n; k++) {
        if (vr[k] >= N_INTEGERS) { log_error(i, "Integer value reference out of range"); return fmi2Error; }
        v[k] = i->data.integers[vr[k]];
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer v[]) {
    Instance *i = (Instance *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] != N_IN && vr[k] != MODE_IN) { log_error(i, "not an Integer input"); return fmi2Error; }
        if (discrete_settable(i, vr[k] == N_IN ? "n_in" : "mode_in") != fmi2OK) return fmi2Error;
        if (vr[k] == MODE_IN && (v[k] < 1 || v[k] > 3)) {
            log_error(i, "mode_in: not an item of the enumeration Mode (1, 2, 3)");
            return fmi2Error;
        }
    }
    for (k = 0; k < n; k++) i->data.integers[vr[k]] = v[k];
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Boolean v[]) {
    Instance *i = (Instance *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] >= N_BOOLEANS) { log_error(i, "Boolean value reference out of range"); return fmi2Error; }
        v[k] = vr[k] == B_IN ? i->data.b_in : !i->data.b_in;
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Boolean v[]) {
    Instance *i = (Instance *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] != B_IN) { log_error(i, "not a Boolean input"); return fmi2Error; }
        if (discrete_settable(i, "b_in") != fmi2OK) return fmi2Error;
    }
    for (k = 0; k < n; k++) i->data.b_in = v[k] ? 1 : 0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     fmi2String v[]) {
    Instance *i = (Instance *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] != 0) { log_error(i, "String value reference out of range"); return fmi2Error; }
        v[k] = i->data.label;
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     const fmi2String v[]) {
    Instance *i = (Instance *)c;
    size_t k;
    if (i->initialized) { log_error(i, "label can only be set before initialization"); return fmi2Error; }
    for (k = 0; k < n; k++) {
        if (vr[k] != 0) { log_error(i, "String value reference out of range"); return fmi2Error; }
        snprintf(i->data.label, sizeof i->data.label, "%s", v[k]);
    }
    return fmi2OK;
}
