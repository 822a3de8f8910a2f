/* A minimal FMI 2.0 frame for the test FMUs of the cosim test suite.
 *
 * Written for these tests (not taken from any other project). A model file defines:
 *   N_REALS, N_STATES, N_INDICATORS, STATE_VRS, DERIVATIVE_VRS (value references into r[])
 *   typedef struct { ... } ModelData;          extra discrete data
 * then includes this file, and defines the functions it declares below:
 *   model_start (start values of r[] and data), model_update (computed variables from
 *   states, inputs), model_event (ME event update; info is an fmi2EventInfo *),
 *   model_indicators (ME), model_do_step (CS), model_check (error injection).
 * Value reference k is r[k]; every variable is a Real, unless the model defines
 * MODEL_TYPED_IO and its own fmi2Get/SetInteger, Boolean and String.  A model defining
 * MODEL_COMPLETED (MODEL_ENTERS_EVENT) says in model_completed (model_enters_event) whether
 * fmi2CompletedIntegratorStep asks to terminate (for event mode).
 * A model defining MODEL_SETUP is called from fmi2SetupExperiment (model_setup); one defining
 * MODEL_STATES can get and set its FMU state (a copy of the instance).
 * ``in_event_mode`` follows the ME state machine (initialization ends in event mode).
 * Every FMI 2 function is exported; those the model does not support return fmi2Error
 * and log why.
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct Instance {
    double r[N_REALS];
    double time;
    ModelData data;
    fmi2CallbackFunctions cb;
    char name[64];
    fmi2Type type;
    int initialized;
    int in_event_mode;
    int no_set_prior;   /* the last doStep's noSetFMUStatePriorToCurrentPoint */
    int terminated;     /* the model asked to terminate (fmi2GetBooleanStatus(fmi2Terminated)) */
} Instance;

static void model_start(Instance *c);
static void model_update(Instance *c);
static int model_event(Instance *c, void *info);
static void model_indicators(Instance *c, double z[]);
static int model_do_step(Instance *c, double t, double h);
static int model_check(Instance *c, const char *function);
#ifdef MODEL_COMPLETED
static int model_completed(Instance *c);   /* 1: ask to terminate (completedIntegratorStep) */
#endif
#ifdef MODEL_ENTERS_EVENT
static int model_enters_event(Instance *c);  /* 1: ask for event mode (completedIntegratorStep) */
#endif
#ifdef MODEL_SETUP
static void model_setup(Instance *c, int tolerance_defined, double tolerance);  /* setupExperiment */
#endif
#ifdef MODEL_DIRECTIONAL   /* d unknown / d known at the current point, for fmi2GetDirectionalDerivative */
static double model_partial(Instance *c, fmi2ValueReference unknown, fmi2ValueReference known);
#endif

static void log_error(Instance *c, const char *message) {
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError",
                                   "%s", message);
}

static fmi2Status unsupported(fmi2Component c, const char *function) {
    char message[160];
    snprintf(message, sizeof message, "%s is not supported by this FMU", function);
    log_error((Instance *)c, message);
    return fmi2Error;
}

static const fmi2ValueReference state_vrs[] = STATE_VRS;
static const fmi2ValueReference derivative_vrs[] = DERIVATIVE_VRS;

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }
FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                           const fmi2String categories[]) { return fmi2OK; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                          fmi2String resources, const fmi2CallbackFunctions *cb,
                                          fmi2Boolean visible, fmi2Boolean logging) {
    Instance *c;
    if (!cb || strcmp(guid, MODEL_GUID) != 0) return NULL;
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "?");
    c->type = type;
    model_start(c);
    return c;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) { free(c); }

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                                           fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
    ((Instance *)c)->time = start;
#ifdef MODEL_SETUP
    model_setup((Instance *)c, tolDefined, tol);
#endif
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ((Instance *)c)->initialized = 1;
    ((Instance *)c)->in_event_mode = ((Instance *)c)->type == fmi2ModelExchange;
    model_update((Instance *)c);
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
    Instance *i = (Instance *)c;
    memset(i->r, 0, sizeof i->r);
    i->time = 0;
    i->initialized = 0;
    model_start(i);
    return fmi2OK;
}

static fmi2Status check_vrs(Instance *c, const fmi2ValueReference vr[], size_t nvr) {
    size_t k;
    for (k = 0; k < nvr; k++)
        if (vr[k] >= N_REALS) { log_error(c, "value reference out of range"); return fmi2Error; }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   fmi2Real value[]) {
    Instance *i = (Instance *)c;
    size_t k;
    if (check_vrs(i, vr, nvr) != fmi2OK) return fmi2Error;
    model_update(i);
    for (k = 0; k < nvr; k++) value[k] = i->r[vr[k]];
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    Instance *i = (Instance *)c;
    size_t k;
    if (check_vrs(i, vr, nvr) != fmi2OK) return fmi2Error;
    for (k = 0; k < nvr; k++) i->r[vr[k]] = value[k];
    return fmi2OK;
}

#ifndef MODEL_TYPED_IO
FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Integer v[]) { return n ? unsupported(c, "fmi2GetInteger") : fmi2OK; }
FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Boolean v[]) { return n ? unsupported(c, "fmi2GetBoolean") : fmi2OK; }
FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     fmi2String v[]) { return n ? unsupported(c, "fmi2GetString") : fmi2OK; }
FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer v[]) { return n ? unsupported(c, "fmi2SetInteger") : fmi2OK; }
FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Boolean v[]) { return n ? unsupported(c, "fmi2SetBoolean") : fmi2OK; }
FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     const fmi2String v[]) { return n ? unsupported(c, "fmi2SetString") : fmi2OK; }

#endif

#ifdef MODEL_STATES             /* the FMU state: a copy of the instance */
FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    Instance *copy = (Instance *)(*s ? *s : malloc(sizeof(Instance)));
    if (!copy) return fmi2Error;
    *copy = *(Instance *)c;
    *s = copy;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    if (!s) return unsupported(c, "fmi2SetFMUstate(NULL)");
    *(Instance *)c = *(Instance *)s;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    if (s) { free(*s); *s = NULL; }
    return fmi2OK;
}
#else
FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return unsupported(c, "fmi2GetFMUstate"); }
FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return unsupported(c, "fmi2SetFMUstate"); }
FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return unsupported(c, "fmi2FreeFMUstate"); }
#endif
FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    return unsupported(c, "fmi2SerializedFMUstateSize"); }
FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    return unsupported(c, "fmi2SerializeFMUstate"); }
FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                               fmi2FMUstate *s) { return unsupported(c, "fmi2DeSerializeFMUstate"); }
FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                                    size_t nu, const fmi2ValueReference z[], size_t nz,
                                                    const fmi2Real dv[], fmi2Real dz[]) {
#ifdef MODEL_DIRECTIONAL   /* the model's partial derivatives: model_partial(c, unknown, known) */
    for (size_t i = 0; i < nu; i++) {          /* fmpy passes the unknowns first */
        dz[i] = 0.0;
        for (size_t j = 0; j < nz; j++) dz[i] += model_partial((Instance *)c, u[i], z[j]) * dv[j];
    }
    return fmi2OK;
#else
    return unsupported(c, "fmi2GetDirectionalDerivative");
#endif
}

/* ---- Model Exchange ---------------------------------------------------------------- */
FMI2_Export fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ((Instance *)c)->in_event_mode = 1;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    memset(info, 0, sizeof *info);
    return model_event((Instance *)c, info);
}
FMI2_Export fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ((Instance *)c)->in_event_mode = 0;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet,
                                                   fmi2Boolean *enterEventMode, fmi2Boolean *terminate) {
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
#ifdef MODEL_COMPLETED          /* the model's own check: does it ask to terminate? */
    *terminate = model_completed((Instance *)c);
#endif
#ifdef MODEL_ENTERS_EVENT       /* ... or for event mode? */
    *enterEventMode = model_enters_event((Instance *)c);
#endif
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Instance *)c)->time = t; return fmi2OK; }
FMI2_Export fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *i = (Instance *)c;
    size_t k;
    for (k = 0; k < nx && k < N_STATES; k++) i->r[state_vrs[k]] = x[k];
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Instance *i = (Instance *)c;
    size_t k;
    if (model_check(i, "fmi2GetDerivatives") != fmi2OK) return fmi2Error;
    model_update(i);
    for (k = 0; k < nx && k < N_STATES; k++) dx[k] = i->r[derivative_vrs[k]];
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    model_update((Instance *)c);
    model_indicators((Instance *)c, z);
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance *i = (Instance *)c;
    size_t k;
    for (k = 0; k < nx && k < N_STATES; k++) x[k] = i->r[state_vrs[k]];
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    size_t k;
    for (k = 0; k < nx; k++) x[k] = 1.0;
    return fmi2OK;
}

/* ---- Co-Simulation ----------------------------------------------------------------- */
FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                   size_t n, const fmi2Integer o[], const fmi2Real v[]) {
    return unsupported(c, "fmi2SetRealInputDerivatives"); }
FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                    size_t n, const fmi2Integer o[], fmi2Real v[]) {
    return unsupported(c, "fmi2GetRealOutputDerivatives"); }
FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Instance *i = (Instance *)c;
    fmi2Status status;
    i->no_set_prior = noSet;
    status = model_do_step(i, t, h);
    if (status <= fmi2Warning) i->time = t + h;
    return status;
}
FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }
FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    return unsupported(c, "fmi2GetStatus"); }
FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return unsupported(c, "fmi2GetRealStatus");
    *v = ((Instance *)c)->time;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    return unsupported(c, "fmi2GetIntegerStatus"); }
FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return unsupported(c, "fmi2GetBooleanStatus");
    *v = ((Instance *)c)->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    return unsupported(c, "fmi2GetStringStatus"); }
