/* Test FMU (FMI 3.0 Co-Simulation): first-order low-pass y' = (k u - y) / T, advanced
 * over each fmi3DoStep exactly (zero-order hold on u): y+ = k u + (y - k u) exp(-h / T).
 * Outputs: y (no feedthrough) and yd = y + d u (direct feedthrough of u). A step that
 * reaches or would pass stop_time ends at it and sets terminateSimulation (lastSuccessfulTime
 * = stop_time), as Reference FMUs' Stair does.
 * The FMI 3 counterpart of filter_cs.c, written for the cosim tests (not taken from any
 * other project). Every FMI 3 function is exported; those a Co-Simulation run without
 * event mode does not need return fmi3Error and log why.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define TOKEN "{5d1c7e2a-93b4-4f0e-a8c1-3e7f0b9d4a61}"

enum { TIME, U, Y, YD, K, T, D, STOP_TIME, N_VARIABLES };     /* value reference = index */

typedef enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED } Mode;

typedef struct {
    double r[N_VARIABLES];
    Mode mode;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
} Instance;

static void start_values(Instance *c) {
    memset(c->r, 0, sizeof c->r);
    c->r[K] = 1.0; c->r[T] = 0.01; c->r[D] = 0.0; c->r[STOP_TIME] = 1e300;
    c->mode = INSTANTIATED;
}

static void update(Instance *c) { c->r[YD] = c->r[Y] + c->r[D] * c->r[U]; }

static fmi3Status fail(fmi3Instance instance, const char *message) {
    Instance *c = (Instance *)instance;
    if (c && c->log) c->log(c->environment, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static fmi3Status unsupported(fmi3Instance instance, const char *function) {
    char message[160];
    snprintf(message, sizeof message, "%s is not supported by this FMU", function);
    return fail(instance, message);
}

#include "fmi3_common.h"

/* ---- common functions ----------------------------------------------------------------- */
FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
        const fmi3ValueReference required[], size_t nRequired,
        fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
        fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *c;
    if (!token || strcmp(token, TOKEN) != 0) {
        if (log) log(environment, fmi3Error, "logStatusError", "wrong instantiationToken");
        return NULL;
    }
    if (eventModeUsed) {
        if (log) log(environment, fmi3Error, "logStatusError",
                     "event mode is not supported (hasEventMode is false)");
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->environment = environment;
    c->log = log;
    start_values(c);
    return c;
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log) {
    if (log) log(environment, fmi3Error, "logStatusError", "no Model Exchange interface");
    return NULL;
}


FMI3_Export void fmi3FreeInstance(fmi3Instance c) { free(c); }

FMI3_Export fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolDefined,
                                                   fmi3Float64 tol, fmi3Float64 startTime,
                                                   fmi3Boolean stopDefined, fmi3Float64 stop) {
    Instance *c = (Instance *)instance;
    if (c->mode != INSTANTIATED) return fail(c, "fmi3EnterInitializationMode called twice");
    c->r[TIME] = startTime;
    c->mode = INITIALIZATION;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != INITIALIZATION) return fail(c, "fmi3ExitInitializationMode outside "
                                               "initialization mode");
    if (!(c->r[T] > 0.0)) return fail(c, "the time constant T must be positive");
    update(c);
    c->mode = STEP;                      /* no event mode: straight into step mode */
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance c) { return unsupported(c, "fmi3EnterEventMode"); }
FMI3_Export fmi3Status fmi3Terminate(fmi3Instance c) { ((Instance *)c)->mode = TERMINATED; return fmi3OK; }
FMI3_Export fmi3Status fmi3Reset(fmi3Instance c) { start_values((Instance *)c); return fmi3OK; }

/* ---- Float64 values ------------------------------------------------------------------- */
static fmi3Status check_vrs(Instance *c, const fmi3ValueReference vr[], size_t nvr,
                            size_t nValues) {
    size_t k;
    if (nValues != nvr) return fail(c, "nValues differs from nValueReferences (all scalars)");
    for (k = 0; k < nvr; k++)
        if (vr[k] >= N_VARIABLES) return fail(c, "value reference out of range");
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check_vrs(c, vr, nvr, nValues) != fmi3OK) return fmi3Error;
    update(c);
    for (k = 0; k < nvr; k++) values[k] = c->r[vr[k]];
    return fmi3OK;
}

static int settable(Instance *c, fmi3ValueReference vr) {
    if (vr == U) return 1;                                  /* input: any time */
    if (vr == TIME || vr == YD) return 0;                   /* independent, calculated */
    return c->mode == INSTANTIATED || c->mode == INITIALIZATION;  /* y start, parameters */
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    char message[160];
    size_t k;
    if (check_vrs(c, vr, nvr, nValues) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (!settable(c, vr[k])) {
            snprintf(message, sizeof message, "variable with value reference %u cannot be "
                     "set in this state", (unsigned)vr[k]);
            return fail(c, message);
        }
    }
    for (k = 0; k < nvr; k++) c->r[vr[k]] = values[k];
    return fmi3OK;
}

/* ---- the other types: this FMU has none (an empty call is fine) ----------------------- */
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

/* ---- unsupported: discrete states (and the functions of fmi3_unsupported.h) ----------- */
FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate,
                                                fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                                fmi3Boolean *valuesChanged,
                                                fmi3Boolean *nextEventTimeDefined,
                                                fmi3Float64 *nextEventTime) {
    return unsupported(c, "fmi3UpdateDiscreteStates"); }

/* ---- Model Exchange and Scheduled Execution: not offered ------------------------------ */
FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterContinuousTimeMode"); }
FMI3_Export fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet,
                                                   fmi3Boolean *enterEventMode, fmi3Boolean *terminate) {
    return unsupported(c, "fmi3CompletedIntegratorStep"); }
FMI3_Export fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { return unsupported(c, "fmi3SetTime"); }
FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    return unsupported(c, "fmi3SetContinuousStates"); }
FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
    return unsupported(c, "fmi3GetContinuousStateDerivatives"); }
FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) {
    return unsupported(c, "fmi3GetEventIndicators"); }
FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    return unsupported(c, "fmi3GetContinuousStates"); }
FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    return unsupported(c, "fmi3GetNominalsOfContinuousStates"); }
FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    return unsupported(c, "fmi3GetNumberOfEventIndicators"); }
FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    return unsupported(c, "fmi3GetNumberOfContinuousStates"); }

/* ---- Co-Simulation --------------------------------------------------------------------- */
FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterStepMode (there is no event mode to leave)"); }

FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminate,
                                  fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *c = (Instance *)instance;
    char message[160];
    double ku;
    *eventHandlingNeeded = fmi3False;
    *terminate = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = c->r[TIME];
    if (c->mode != STEP) return fail(c, "fmi3DoStep outside step mode");
    if (!(h > 0.0)) return fail(c, "fmi3DoStep needs a positive communication step");
    if (fabs(t - c->r[TIME]) > 1e-9 * fmax(1.0, fabs(t))) {
        snprintf(message, sizeof message, "fmi3DoStep from t = %.17g s but the FMU is at "
                 "%.17g s", t, c->r[TIME]);
        return fail(c, message);
    }
    if (t + h > c->r[STOP_TIME] - 1e-12) {     /* ends at stop_time, asks to terminate */
        h = c->r[STOP_TIME] - t;
        *terminate = fmi3True;
    }
    ku = c->r[K] * c->r[U];
    if (h > 0.0) c->r[Y] = ku + (c->r[Y] - ku) * exp(-h / c->r[T]);
    c->r[TIME] = t + h;
    update(c);
    *lastSuccessfulTime = c->r[TIME];
    return fmi3OK;
}
