/* Test FMU (FMI 3.0, Co-Simulation with event mode and early return, and Model Exchange):
 * state events, a time-based input clock and an output clock.  Written for the cosim tests.
 *
 * x' = 1; when x reaches level, x = 0 and crossings += 1 (a state event: ME by the event
 * indicator z = x - level; CS by an early return at the crossing when early return is
 * allowed and event mode used, else handled inside fmi3DoStep).  The input clock tick
 * (intervalVariability fixed, interval = the parameter period, from
 * fmi3GetIntervalDecimal) samples x into sampled and counts ticks; each tick activates
 * the output clock sampled_clock (fmi3GetClock).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define TOKEN "{c41f0a8e-2b6d-4e7a-9f35-81d0c2e4b7a9}"

enum { TIME, X, DER_X, LEVEL, PERIOD, CROSSINGS, SAMPLED, TICKS, TICK, SAMPLED_CLOCK, Z,
       N_VARIABLES };

typedef enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, STEP, TERMINATED } Mode;

typedef struct {
    double time, x, level, period, sampled;
    int crossings, ticks, tick_active, sampled_clock;
    int me, event_mode_used, early_return_allowed;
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

#define HAS_INTERVAL_DECIMAL
#include "fmi3_common.h"

static void start_values(Instance *c) {
    c->x = 0.0; c->level = 0.25; c->period = 0.15; c->sampled = 0.0;
    c->crossings = 0; c->ticks = 0; c->tick_active = 0; c->sampled_clock = 0;
    c->mode = INSTANTIATED;
}

static Instance *create(fmi3String token, fmi3InstanceEnvironment environment,
                        fmi3LogMessageCallback log, int me, int event_mode, int early) {
    Instance *c;
    if (!token || strcmp(token, TOKEN) != 0) {
        if (log) log(environment, fmi3Error, "logStatusError", "wrong instantiationToken");
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->environment = environment;
    c->log = log;
    c->me = me;
    c->event_mode_used = event_mode;
    c->early_return_allowed = early;
    start_values(c);
    return c;
}


FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
        const fmi3ValueReference required[], size_t nRequired,
        fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
        fmi3IntermediateUpdateCallback intermediateUpdate) {
    return create(token, environment, log, 0, eventModeUsed, earlyReturnAllowed);
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log) {
    return create(token, environment, log, 1, 1, 0);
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
    if (!(c->period > 0.0)) return fail(c, "period must be positive");
    c->mode = c->event_mode_used ? EVENT : STEP;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != CONTINUOUS && !(c->mode == STEP && c->event_mode_used))
        return fail(c, "fmi3EnterEventMode outside continuous-time mode or step mode with "
                    "event mode used");
    c->mode = EVENT;
    return fmi3OK;
}

static void leave_event_mode(Instance *c, Mode next) {
    c->tick_active = 0;
    c->sampled_clock = 0;
    c->mode = next;
}

FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != EVENT || !c->me) return fail(c, "fmi3EnterContinuousTimeMode outside "
                                                "event mode");
    leave_event_mode(c, CONTINUOUS);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != EVENT || c->me) return fail(c, "fmi3EnterStepMode outside event mode");
    leave_event_mode(c, STEP);
    return fmi3OK;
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
    if (c->x >= c->level - 1e-9) {
        c->x = 0.0;
        c->crossings += 1;
        *valuesChanged = fmi3True;
    }
    if (c->tick_active) {
        c->sampled = c->x;
        c->ticks += 1;
        c->tick_active = 0;
        c->sampled_clock = 1;
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3Terminate(fmi3Instance c) { ((Instance *)c)->mode = TERMINATED; return fmi3OK; }
FMI3_Export fmi3Status fmi3Reset(fmi3Instance c) { start_values((Instance *)c); return fmi3OK; }

/* ---- values ---------------------------------------------------------------------------- */
FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        switch (vr[k]) {
        case TIME: values[k] = c->time; break;
        case X: values[k] = c->x; break;
        case DER_X: values[k] = 1.0; break;
        case LEVEL: values[k] = c->level; break;
        case PERIOD: values[k] = c->period; break;
        case SAMPLED: values[k] = c->sampled; break;
        case Z: values[k] = c->x - c->level; break;
        default: return fail(c, "fmi3GetFloat64: not a Float64 variable");
        }
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (c->mode != INSTANTIATED && c->mode != INITIALIZATION)
        return fail(c, "the parameters can only be set before initialization");
    for (k = 0; k < nvr; k++) {
        if (vr[k] == LEVEL) c->level = values[k];
        else if (vr[k] == PERIOD) c->period = values[k];
        else if (vr[k] == X) c->x = values[k];
        else return fail(c, "fmi3SetFloat64: not a parameter");
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, fmi3Int32 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == CROSSINGS) values[k] = c->crossings;
        else if (vr[k] == TICKS) values[k] = c->ticks;
        else return fail(c, "fmi3GetInt32: not an Int32 variable");
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, fmi3Clock values[]) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] != SAMPLED_CLOCK) return fail(c, "fmi3GetClock: not an output clock");
        values[k] = c->sampled_clock ? fmi3ClockActive : fmi3ClockInactive;
        c->sampled_clock = 0;                   /* reported once */
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Clock values[]) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] != TICK) return fail(c, "fmi3SetClock: not an input clock");
        if (c->mode != EVENT) return fail(c, "fmi3SetClock outside event mode");
        c->tick_active = values[k] ? 1 : 0;
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                              size_t n, fmi3Float64 intervals[],
                                              fmi3IntervalQualifier q[]) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] != TICK) return fail(c, "fmi3GetIntervalDecimal: not a time-based clock");
        intervals[k] = c->period;
        q[k] = fmi3IntervalChanged;
    }
    return fmi3OK;
}

NO_VALUES(fmi3GetFloat32, fmi3Float32)
NO_VALUES(fmi3GetInt8, fmi3Int8)
NO_VALUES(fmi3GetUInt8, fmi3UInt8)
NO_VALUES(fmi3GetInt16, fmi3Int16)
NO_VALUES(fmi3GetUInt16, fmi3UInt16)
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

/* ---- Model Exchange --------------------------------------------------------------------- */
FMI3_Export fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Instance *)c)->time = t; return fmi3OK; }
FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    ((Instance *)c)->x = x[0]; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
    dx[0] = 1.0; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    x[0] = ((Instance *)c)->x; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    x[0] = 1.0; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) {
    z[0] = ((Instance *)c)->x - ((Instance *)c)->level; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { *n = 1; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { *n = 1; return fmi3OK; }
FMI3_Export fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet,
                                                   fmi3Boolean *enterEventMode, fmi3Boolean *terminate) {
    *enterEventMode = fmi3False;
    *terminate = fmi3False;
    return fmi3OK;
}

/* ---- Co-Simulation ---------------------------------------------------------------------- */
FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminate,
                                  fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *c = (Instance *)instance;
    double end = t + h;
    *eventHandlingNeeded = fmi3False;
    *terminate = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = c->time;
    if (c->mode != STEP) return fail(c, "fmi3DoStep outside step mode");
    if (fabs(t - c->time) > 1e-9 * fmax(1.0, fabs(t))) return fail(c, "fmi3DoStep: wrong t");
    c->time = t;
    while (c->x + (end - c->time) >= c->level) {         /* a crossing inside the step */
        double crossing = c->time + (c->level - c->x);
        if (c->event_mode_used && c->early_return_allowed) {
            c->x = c->level;
            c->time = crossing;
            *earlyReturn = fmi3True;
            *eventHandlingNeeded = fmi3True;
            *lastSuccessfulTime = crossing;
            return fmi3OK;
        }
        c->time = crossing;                               /* handled inside the step */
        c->x = 0.0;
        c->crossings += 1;
    }
    c->x += end - c->time;
    c->time = end;
    *lastSuccessfulTime = end;
    return fmi3OK;
}
