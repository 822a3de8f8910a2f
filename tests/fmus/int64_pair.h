/* What the two Int64 test FMUs (FMI 3.0 Co-Simulation) share: int64_source_cs.c sends, at
 * its k-th communication point, Int64 y = I[k % 3] and UInt64 yu = U[k % 3] (the extremes
 * 2^63 - 1, -2^63, 2^64 - 1 and values beyond 2^53 that a double cannot hold); int64_sink_cs.c
 * receives them (u, uu), compares them in each doStep with the same tables and counts
 * (Float64 outputs) the values checked and those that differ; its Int64 output y echoes u.
 * Written for the cosim tests. The file that includes this defines SINK (0 or 1) and TOKEN. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

static const int64_t I[3] = {INT64_MAX, INT64_MIN, ((int64_t)1 << 53) + 1};
static const uint64_t U[3] = {UINT64_MAX, ((uint64_t)1 << 53) + 1, ((uint64_t)1 << 63) + 1};

/* value references: 0 time; source: 1 y, 2 yu; sink: 1 u, 2 uu, 3 checked, 4 mismatches,
 * 5 y */
typedef struct {
    double time;
    long k;                               /* communication steps done */
    int64_t i;                            /* source: y; sink: u */
    uint64_t u;                           /* source: yu; sink: uu */
    double checked, mismatches;
    int stepping;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
} Instance;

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

static void show(Instance *c) {          /* the source's outputs at its point */
    if (!SINK) { c->i = I[c->k % 3]; c->u = U[c->k % 3]; }
}

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
        const fmi3ValueReference required[], size_t nRequired,
        fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
        fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *c;
    if (!token || strcmp(token, TOKEN) != 0 || eventModeUsed) {
        if (log) log(environment, fmi3Error, "logStatusError", "wrong token or event mode");
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->environment = environment;
    c->log = log;
    show(c);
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
    ((Instance *)instance)->time = startTime;
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ((Instance *)instance)->stepping = 1;
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance c) { return unsupported(c, "fmi3EnterEventMode"); }
FMI3_Export fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
FMI3_Export fmi3Status fmi3Reset(fmi3Instance c) {
    Instance *inst = (Instance *)c;
    fmi3InstanceEnvironment environment = inst->environment;
    fmi3LogMessageCallback log = inst->log;
    memset(inst, 0, sizeof *inst);
    inst->environment = environment;
    inst->log = log;
    show(inst);
    return fmi3OK;
}

static fmi3Status check(Instance *c, size_t nvr, size_t nValues) {
    return nValues == nvr ? fmi3OK : fail(c, "nValues differs from nValueReferences");
}

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check(c, nvr, nValues)) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == 0) values[k] = c->time;
        else if (SINK && vr[k] == 3) values[k] = c->checked;
        else if (SINK && vr[k] == 4) values[k] = c->mismatches;
        else return fail(c, "fmi3GetFloat64: not a Float64 variable");
    }
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                      const fmi3Float64 values[], size_t nValues) {
    return nvr ? fail(c, "fmi3SetFloat64: no Float64 variable can be set") : fmi3OK; }

FMI3_Export fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, fmi3Int64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check(c, nvr, nValues)) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == (SINK ? 5u : 1u)) values[k] = c->i;
        else if (SINK && vr[k] == 1) values[k] = c->i;
        else return fail(c, "fmi3GetInt64: not an Int64 variable");
    }
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, fmi3UInt64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check(c, nvr, nValues)) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == 2) values[k] = c->u;
        else return fail(c, "fmi3GetUInt64: not a UInt64 variable");
    }
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check(c, nvr, nValues)) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (SINK && vr[k] == 1) c->i = values[k];
        else return fail(c, "fmi3SetInt64: not an Int64 input");
    }
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, const fmi3UInt64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check(c, nvr, nValues)) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (SINK && vr[k] == 2) c->u = values[k];
        else return fail(c, "fmi3SetUInt64: not a UInt64 input");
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
NO_VALUES(fmi3GetBoolean, fmi3Boolean)
NO_VALUES(fmi3GetString, fmi3String)
NO_VALUES(fmi3SetFloat32, const fmi3Float32)
NO_VALUES(fmi3SetInt8, const fmi3Int8)
NO_VALUES(fmi3SetUInt8, const fmi3UInt8)
NO_VALUES(fmi3SetInt16, const fmi3Int16)
NO_VALUES(fmi3SetUInt16, const fmi3UInt16)
NO_VALUES(fmi3SetInt32, const fmi3Int32)
NO_VALUES(fmi3SetUInt32, const fmi3UInt32)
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
FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate,
                                                fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                                fmi3Boolean *valuesChanged,
                                                fmi3Boolean *nextEventTimeDefined,
                                                fmi3Float64 *nextEventTime) {
    return unsupported(c, "fmi3UpdateDiscreteStates"); }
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
FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterStepMode (there is no event mode to leave)"); }

FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminate,
                                  fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *c = (Instance *)instance;
    *eventHandlingNeeded = fmi3False;
    *terminate = fmi3False;
    *earlyReturn = fmi3False;
    if (!c->stepping) return fail(c, "fmi3DoStep outside step mode");
    if (SINK) {                           /* the values set at this step's start */
        c->checked += 2.0;
        c->mismatches += (c->i != I[c->k % 3]) + (c->u != U[c->k % 3]);
    }
    c->k += 1;
    c->time = t + h;
    show(c);
    *lastSuccessfulTime = c->time;
    return fmi3OK;
}
