/* Test FMU (FMI 3.0, Model Exchange): a first-order lag with feedthrough and exact
 * directional derivatives (fmi3GetDirectionalDerivative), the FMI 3 counterpart of
 * lag_me.c.  Written for the cosim tests.
 *
 * x' = (u - x) / T, y = x + d u (T = 0.1 s, d = 0.5 by default), so
 * d(x')/dx = -1/T, d(x')/du = 1/T, dy/dx = 1, dy/du = d.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define TOKEN "{5b0e7d62-93a1-4c1f-b8e2-6a4f0d3c9e17}"

enum { TIME, X, DER_X, U, Y, T_LAG, D, N_VARIABLES };

typedef enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED } Mode;

typedef struct {
    double time, x, u, T, d;
    Mode mode;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
} Instance;

static fmi3Status fail(Instance *c, const char *message) {
    if (c && c->log) c->log(c->environment, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static fmi3Status unsupported(fmi3Instance c, const char *function) {
    char message[160];
    snprintf(message, sizeof message, "%s is not supported by this FMU", function);
    return fail((Instance *)c, message);
}

#define HAS_DIRECTIONAL_DERIVATIVE
#include "fmi3_common.h"

static void start_values(Instance *c) {
    c->time = 0.0; c->x = 0.0; c->u = 0.0; c->T = 0.1; c->d = 0.5;
    c->mode = INSTANTIATED;
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log) {
    Instance *c;
    if (!token || strcmp(token, TOKEN) != 0) {
        if (log) log(environment, fmi3Error, "logStatusError", "wrong instantiationToken");
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->environment = environment;
    c->log = log;
    start_values(c);
    return c;
}

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
        const fmi3ValueReference required[], size_t nRequired,
        fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
        fmi3IntermediateUpdateCallback intermediateUpdate) {
    if (log) log(environment, fmi3Error, "logStatusError", "no Co-Simulation interface");
    return NULL;
}

FMI3_Export void fmi3FreeInstance(fmi3Instance c) { free(c); }

FMI3_Export fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolDefined,
                                                   fmi3Float64 tol, fmi3Float64 startTime,
                                                   fmi3Boolean stopDefined, fmi3Float64 stop) {
    Instance *c = (Instance *)instance;
    if (c->mode != INSTANTIATED) return fail(c, "fmi3EnterInitializationMode called twice");
    c->time = startTime;
    c->mode = INITIALIZATION;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != INITIALIZATION) return fail(c, "fmi3ExitInitializationMode outside "
                                               "initialization mode");
    if (!(c->T > 0.0)) return fail(c, "T must be positive");
    c->mode = EVENT;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != CONTINUOUS) return fail(c, "fmi3EnterEventMode outside continuous-time mode");
    c->mode = EVENT;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != EVENT) return fail(c, "fmi3EnterContinuousTimeMode outside event mode");
    c->mode = CONTINUOUS;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterStepMode");
}

FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *needUpdate,
                                                fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                                fmi3Boolean *valuesChanged,
                                                fmi3Boolean *nextEventTimeDefined,
                                                fmi3Float64 *nextEventTime) {
    Instance *c = (Instance *)instance;
    if (c->mode != EVENT) return fail(c, "fmi3UpdateDiscreteStates outside event mode");
    *needUpdate = fmi3False;
    *terminate = fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3Terminate(fmi3Instance c) { ((Instance *)c)->mode = TERMINATED; return fmi3OK; }
FMI3_Export fmi3Status fmi3Reset(fmi3Instance c) { start_values((Instance *)c); return fmi3OK; }

/* ---- values ---------------------------------------------------------------------------- */
static double value(Instance *c, fmi3ValueReference vr, int *ok) {
    *ok = 1;
    switch (vr) {
    case TIME: return c->time;
    case X: return c->x;
    case DER_X: return (c->u - c->x) / c->T;
    case U: return c->u;
    case Y: return c->x + c->d * c->u;
    case T_LAG: return c->T;
    case D: return c->d;
    default: *ok = 0; return 0.0;
    }
}

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    int ok;
    for (k = 0; k < nvr; k++) {
        values[k] = value(c, vr[k], &ok);
        if (!ok) return fail(c, "fmi3GetFloat64: not a Float64 variable");
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == U) c->u = values[k];
        else if ((vr[k] == T_LAG || vr[k] == D || vr[k] == X)
                 && (c->mode == INSTANTIATED || c->mode == INITIALIZATION)) {
            if (vr[k] == T_LAG) c->T = values[k];
            else if (vr[k] == D) c->d = values[k];
            else c->x = values[k];
        }
        else return fail(c, "fmi3SetFloat64: not an input (or a parameter after initialization)");
    }
    return fmi3OK;
}

NO_VALUES(fmi3GetFloat32, fmi3Float32)
NO_VALUES(fmi3GetInt8, fmi3Int8)
NO_VALUES(fmi3GetUInt8, fmi3UInt8)
NO_VALUES(fmi3GetInt16, fmi3Int16)
NO_VALUES(fmi3GetUInt16, fmi3UInt16)
NO_VALUES(fmi3GetInt32, fmi3Int32)
NO_VALUES(fmi3GetUInt32, fmi3UInt32)
NO_VALUES(fmi3GetInt64, fmi3Int64)
NO_VALUES(fmi3GetUInt64, fmi3UInt64)
NO_VALUES(fmi3GetBoolean, fmi3Boolean)
NO_VALUES(fmi3GetString, fmi3String)
NO_VALUES(fmi3SetFloat32, const fmi3Float32)
NO_VALUES(fmi3SetInt8, const fmi3Int8)
NO_VALUES(fmi3SetUInt8, const fmi3UInt8)
NO_VALUES(fmi3SetInt16, const fmi3Int16)
NO_VALUES(fmi3SetUInt16, const fmi3UInt16)
NO_VALUES(fmi3SetInt32, const fmi3Int32)
NO_VALUES(fmi3SetUInt32, const fmi3UInt32)
NO_VALUES(fmi3SetInt64, const fmi3Int64)
NO_VALUES(fmi3SetUInt64, const fmi3UInt64)
NO_VALUES(fmi3SetBoolean, const fmi3Boolean)
NO_VALUES(fmi3SetString, const fmi3String)

FMI3_Export fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                     size_t sizes[], fmi3Binary values[], size_t nValues) {
    return nvr ? unsupported(c, "fmi3GetBinary") : fmi3OK; }
FMI3_Export fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                     const size_t sizes[], const fmi3Binary values[],
                                     size_t nValues) {
    return nvr ? unsupported(c, "fmi3SetBinary") : fmi3OK; }
FMI3_Export fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    fmi3Clock values[]) {
    return nvr ? unsupported(c, "fmi3GetClock") : fmi3OK; }
FMI3_Export fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Clock values[]) {
    return nvr ? unsupported(c, "fmi3SetClock") : fmi3OK; }

/* ---- the Jacobian: exact -------------------------------------------------------------- */
static int partial(Instance *c, fmi3ValueReference unknown, fmi3ValueReference known,
                   double *slope) {
    if (unknown == DER_X && known == X) *slope = -1.0 / c->T;
    else if (unknown == DER_X && known == U) *slope = 1.0 / c->T;
    else if (unknown == Y && known == X) *slope = 1.0;
    else if (unknown == Y && known == U) *slope = c->d;
    else return 0;
    return 1;
}

FMI3_Export fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                                    const fmi3ValueReference unknowns[],
                                                    size_t nUnknowns,
                                                    const fmi3ValueReference knowns[],
                                                    size_t nKnowns, const fmi3Float64 seed[],
                                                    size_t nSeed, fmi3Float64 sensitivity[],
                                                    size_t nSensitivity) {
    Instance *c = (Instance *)instance;
    size_t i, j;
    double slope;
    if (nSeed != nKnowns || nSensitivity != nUnknowns)
        return fail(c, "fmi3GetDirectionalDerivative: nSeed != nKnowns or "
                    "nSensitivity != nUnknowns");
    for (i = 0; i < nUnknowns; i++) {
        sensitivity[i] = 0.0;
        for (j = 0; j < nKnowns; j++) {
            if (!partial(c, unknowns[i], knowns[j], &slope))
                return fail(c, "fmi3GetDirectionalDerivative: not an unknown (der(x), y) "
                            "and a known (x, u)");
            sensitivity[i] += slope * seed[j];
        }
    }
    return fmi3OK;
}

/* ---- Model Exchange --------------------------------------------------------------------- */
FMI3_Export fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Instance *)c)->time = t; return fmi3OK; }
FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    ((Instance *)c)->x = x[0]; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[],
                                                         size_t n) {
    Instance *c = (Instance *)instance;
    dx[0] = (c->u - c->x) / c->T; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    x[0] = ((Instance *)c)->x; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    x[0] = 1.0; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) {
    return fmi3OK; }
FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { *n = 0; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { *n = 1; return fmi3OK; }
FMI3_Export fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet,
                                                   fmi3Boolean *enterEventMode, fmi3Boolean *terminate) {
    *enterEventMode = fmi3False;
    *terminate = fmi3False;
    return fmi3OK;
}

/* ---- Co-Simulation: none ---------------------------------------------------------------- */
FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminate,
                                  fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    return unsupported(instance, "fmi3DoStep");
}
