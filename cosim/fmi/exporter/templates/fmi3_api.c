/* FMI 3.0 Model Exchange and Co-Simulation API over the cosim runtime. Part of cosim.
 * Every FMI 3 function is exported; those the FMU does not support (other variable types,
 * clocks, scheduled execution, adjoint derivatives) return fmi3Error and log why. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "cosim_runtime.h"

#define FMI_ERROR_STATUS fmi3Error
#include "fmi_wrapper.h"

typedef enum { ME, CS } Kind;

typedef struct {
    CosimData data;
    Kind kind;
    Phase phase;
    int event_mode;                       /* ME: in event mode, else continuous-time mode */
    fmi3Boolean logging;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    char name[256];
    char message[512];
} Instance;

static fmi3Status error(Instance *inst, const char *function, const char *what) {
    char text[1024];
    snprintf(text, sizeof text, "%s: %s: %s", inst->name, function, what);
    if (inst->log) inst->log(inst->environment, fmi3Error, "logStatusError", text);
    return fmi3Error;
}

static fmi3Status runtime_error(Instance *inst, const char *function) {
    inst->phase = FAILED;
    return error(inst, function, inst->message);
}

#define KIND_CHECK(c, function, mask, wanted) \
    CHECK(c, function, mask) \
    if (inst->kind != (wanted)) \
        return error(inst, function, (wanted) == ME ? "only for Model Exchange instances" \
                                                    : "only for Co-Simulation instances");

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    CHECK(c, "fmi3SetDebugLogging", ANY_PHASE | IN(FAILED))
    (void)nCategories; (void)categories;
    inst->logging = loggingOn;
    return fmi3OK;
}

static Instance *instantiate(Kind kind, fmi3String name, fmi3String token,
                             fmi3Boolean loggingOn, fmi3InstanceEnvironment environment,
                             fmi3LogMessageCallback log) {
    char text[512];
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        snprintf(text, sizeof text, "%s: instantiate: instantiation token %s does not match "
                 "this FMU's %s", name ? name : "?", token ? token : "(null)", MODEL_GUID);
        if (log) log(environment, fmi3Error, "logStatusError", text);
        return NULL;
    }
    Instance *inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->kind = kind;
    inst->logging = loggingOn;
    inst->environment = environment;
    inst->log = log;
    snprintf(inst->name, sizeof inst->name, "%s", name ? name : "?");
    cosim_data_init(&inst->data, 0.0);
    inst->phase = INSTANTIATED;
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String token,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment environment,
                                          fmi3LogMessageCallback log) {
    (void)resourcePath; (void)visible;
    return instantiate(ME, instanceName, token, loggingOn, environment, log);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String token,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)required;
    (void)nRequired; (void)intermediateUpdate;
    if (eventModeUsed) {
        if (log) log(environment, fmi3Error, "logStatusError",
                     "fmi3InstantiateCoSimulation: this FMU has no event mode (hasEventMode "
                     "is false)");
        return NULL;
    }
    return instantiate(CS, instanceName, token, loggingOn, environment, log);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String token,
        fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
        fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
        fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lock,
        fmi3UnlockPreemptionCallback unlock) {
    (void)instanceName; (void)token; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lock; (void)unlock;
    if (log) log(environment, fmi3Error, "logStatusError",
                 "fmi3InstantiateScheduledExecution: not supported by this FMU");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    CHECK(c, "fmi3EnterInitializationMode", IN(INSTANTIATED))
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (cosim_set_time(&inst->data, startTime, inst->message, sizeof inst->message))
        return error(inst, "fmi3EnterInitializationMode", inst->message);
    inst->phase = INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    CHECK(c, "fmi3ExitInitializationMode", IN(INITIALIZATION))
    cosim_data_start(&inst->data);
    inst->phase = STEPPING;
    inst->event_mode = inst->kind == ME;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    KIND_CHECK(c, "fmi3EnterEventMode", IN(STEPPING), ME)
    inst->event_mode = 1;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    CHECK(c, "fmi3Terminate", IN(STEPPING))
    inst->phase = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    CHECK(c, "fmi3Reset", ANY_PHASE | IN(FAILED))
    cosim_data_init(&inst->data, 0.0);
    inst->phase = INSTANTIATED;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    CHECK(c, "fmi3GetFloat64", ANY_PHASE | IN(FAILED))
    if (nValues != nvr) return error(inst, "fmi3GetFloat64", "all variables are scalars: "
                                     "nValues must equal nValueReferences");
    for (size_t i = 0; i < nvr; i++)
        if (cosim_get_real(&inst->data, vr[i], &values[i], inst->message, sizeof inst->message))
            return error(inst, "fmi3GetFloat64", inst->message);
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    CHECK(c, "fmi3SetFloat64", IN(INSTANTIATED) | IN(INITIALIZATION) | IN(STEPPING))
    if (nValues != nvr) return error(inst, "fmi3SetFloat64", "all variables are scalars: "
                                     "nValues must equal nValueReferences");
    for (size_t i = 0; i < nvr; i++)
        if (cosim_set_real(&inst->data, vr[i], values[i], inst->message, sizeof inst->message))
            return runtime_error(inst, "fmi3SetFloat64");
    return fmi3OK;
}

#define NO_VARIABLES(function, type) \
    fmi3Status function(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                        type values[], size_t nValues) { \
        CHECK(c, #function, ANY_PHASE | IN(FAILED)) \
        (void)vr; (void)values; (void)nValues; \
        return nvr == 0 ? fmi3OK : error(inst, #function, "this FMU has only Float64 variables"); \
    }
NO_VARIABLES(fmi3GetFloat32, fmi3Float32)
NO_VARIABLES(fmi3GetInt8, fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16)
NO_VARIABLES(fmi3GetInt32, fmi3Int32)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean)
NO_VARIABLES(fmi3GetString, fmi3String)
NO_VARIABLES(fmi3SetFloat32, const fmi3Float32)
NO_VARIABLES(fmi3SetInt8, const fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, const fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16)
NO_VARIABLES(fmi3SetInt32, const fmi3Int32)
NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32)
NO_VARIABLES(fmi3SetInt64, const fmi3Int64)
NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64)
NO_VARIABLES(fmi3SetBoolean, const fmi3Boolean)
NO_VARIABLES(fmi3SetString, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t sizes[], fmi3Binary values[], size_t nValues) {
    CHECK(c, "fmi3GetBinary", ANY_PHASE | IN(FAILED))
    (void)vr; (void)sizes; (void)values; (void)nValues;
    return nvr == 0 ? fmi3OK : error(inst, "fmi3GetBinary", "this FMU has no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t sizes[], const fmi3Binary values[], size_t nValues) {
    CHECK(c, "fmi3SetBinary", ANY_PHASE | IN(FAILED))
    (void)vr; (void)sizes; (void)values; (void)nValues;
    return nvr == 0 ? fmi3OK : error(inst, "fmi3SetBinary", "this FMU has no Binary variables");
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    CHECK(c, "fmi3GetClock", ANY_PHASE | IN(FAILED))
    (void)vr; (void)values;
    return nvr == 0 ? fmi3OK : error(inst, "fmi3GetClock", "this FMU has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    CHECK(c, "fmi3SetClock", ANY_PHASE | IN(FAILED))
    (void)vr; (void)values;
    return nvr == 0 ? fmi3OK : error(inst, "fmi3SetClock", "this FMU has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr,
                                               size_t *n) {
    CHECK(c, "fmi3GetNumberOfVariableDependencies", ANY_PHASE | IN(FAILED))
    (void)vr; (void)n;
    return error(inst, "fmi3GetNumberOfVariableDependencies",
                 "not provided: the dependencies are in modelDescription.xml");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elements[], fmi3ValueReference independents[],
                                       size_t independentElements[],
                                       fmi3DependencyKind kinds[], size_t n) {
    CHECK(c, "fmi3GetVariableDependencies", ANY_PHASE | IN(FAILED))
    (void)dependent; (void)elements; (void)independents; (void)independentElements;
    (void)kinds; (void)n;
    return error(inst, "fmi3GetVariableDependencies",
                 "not provided: the dependencies are in modelDescription.xml");
}

/* -- FMU state ---------------------------------------------------------------------------- */
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    CHECK(c, "fmi3GetFMUState", ANY_PHASE)
    CosimData *copy = (CosimData *)*state;
    if (!copy) copy = calloc(1, sizeof *copy);
    if (!copy) return error(inst, "fmi3GetFMUState", "out of memory");
    *copy = inst->data;
    *state = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    CHECK(c, "fmi3SetFMUState", ANY_PHASE | IN(FAILED))
    if (!state) return error(inst, "fmi3SetFMUState", "the FMU state is NULL");
    inst->data = *(CosimData *)state;
    if (inst->phase == FAILED) inst->phase = STEPPING;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    CHECK(c, "fmi3FreeFMUState", ANY_PHASE | IN(FAILED))
    if (state) { free(*state); *state = NULL; }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) {
    CHECK(c, "fmi3SerializedFMUStateSize", ANY_PHASE | IN(FAILED))
    (void)state;
    *size = cosim_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[],
                                 size_t size) {
    CHECK(c, "fmi3SerializeFMUState", ANY_PHASE | IN(FAILED))
    if (!state || size < cosim_serialized_size())
        return error(inst, "fmi3SerializeFMUState", "no state, or the buffer is too small");
    cosim_serialize((const CosimData *)state, (char *)bytes);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state) {
    CHECK(c, "fmi3DeserializeFMUState", ANY_PHASE | IN(FAILED))
    CosimData copy;
    if (cosim_deserialize(&copy, (const char *)bytes, size, inst->message, sizeof inst->message))
        return error(inst, "fmi3DeserializeFMUState", inst->message);
    CosimData *target = (CosimData *)*state;
    if (!target) target = calloc(1, sizeof *target);
    if (!target) return error(inst, "fmi3DeserializeFMUState", "out of memory");
    *target = copy;
    *state = target;
    return fmi3OK;
}

#define NO_DERIVATIVES(function) \
    fmi3Status function(fmi3Instance c, const fmi3ValueReference u[], size_t nu, \
                        const fmi3ValueReference k[], size_t nk, const fmi3Float64 seed[], \
                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) { \
        CHECK(c, #function, ANY_PHASE | IN(FAILED)) \
        (void)u; (void)nu; (void)k; (void)nk; (void)seed; (void)nSeed; (void)sensitivity; \
        (void)nSensitivity; \
        return error(inst, #function, "not provided by this FMU"); \
    }
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    CHECK(c, "fmi3GetDirectionalDerivative", IN(INITIALIZATION) | IN(STEPPING) | IN(TERMINATED))
    if (nSeed != nKnowns || nSensitivity != nUnknowns)
        return error(inst, "fmi3GetDirectionalDerivative", "all variables are scalars: nSeed "
                     "must equal nKnowns and nSensitivity nUnknowns");
    if (directional_derivative(&inst->data, unknowns, nUnknowns, knowns, nKnowns, seed,
                               sensitivity, inst->message, sizeof inst->message))
        return error(inst, "fmi3GetDirectionalDerivative", inst->message);
    return fmi3OK;
}
NO_DERIVATIVES(fmi3GetAdjointDerivative)

/* -- configuration, clocks, discrete states ----------------------------------------------- */
#define NOT_SUPPORTED(function, ...) \
    fmi3Status function(fmi3Instance c, __VA_ARGS__) { \
        CHECK(c, #function, ANY_PHASE | IN(FAILED)) \
        return error(inst, #function, "not supported (no structural parameters, no clocks)"); \
    }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    CHECK(c, "fmi3EnterConfigurationMode", ANY_PHASE | IN(FAILED))
    return error(inst, "fmi3EnterConfigurationMode", "this FMU has no structural parameters");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    CHECK(c, "fmi3ExitConfigurationMode", ANY_PHASE | IN(FAILED))
    return error(inst, "fmi3ExitConfigurationMode", "this FMU has no structural parameters");
}
NOT_SUPPORTED(fmi3GetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
              fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
NOT_SUPPORTED(fmi3GetIntervalFraction, const fmi3ValueReference vr[], size_t n,
              fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier q[])
NOT_SUPPORTED(fmi3GetShiftDecimal, const fmi3ValueReference vr[], size_t n,
              fmi3Float64 shifts[])
NOT_SUPPORTED(fmi3GetShiftFraction, const fmi3ValueReference vr[], size_t n,
              fmi3UInt64 counters[], fmi3UInt64 resolutions[])
NOT_SUPPORTED(fmi3SetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
              const fmi3Float64 intervals[])
NOT_SUPPORTED(fmi3SetIntervalFraction, const fmi3ValueReference vr[], size_t n,
              const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NOT_SUPPORTED(fmi3SetShiftDecimal, const fmi3ValueReference vr[], size_t n,
              const fmi3Float64 shifts[])
NOT_SUPPORTED(fmi3SetShiftFraction, const fmi3ValueReference vr[], size_t n,
              const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NOT_SUPPORTED(fmi3ActivateModelPartition, fmi3ValueReference clock, fmi3Float64 time)

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    CHECK(c, "fmi3EvaluateDiscreteStates", IN(INITIALIZATION) | IN(STEPPING))
    return fmi3OK;                         /* no discrete states */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate,
                                    fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *nextDefined,
                                    fmi3Float64 *nextTime) {
    CHECK(c, "fmi3UpdateDiscreteStates", IN(STEPPING))
    int changed = 0, stop = 0, defined = 0;
    double next = 0.0;
    *needUpdate = fmi3False;                /* the event iteration is done inside */
    *nominalsChanged = fmi3False;
    if (inst->kind == ME && cosim_event_update(&inst->data, &changed, &stop, &defined, &next,
                                               inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi3UpdateDiscreteStates");
    *terminate = stop ? fmi3True : fmi3False;
    *valuesChanged = changed ? fmi3True : fmi3False;
    *nextDefined = defined ? fmi3True : fmi3False;
    *nextTime = next;
    return fmi3OK;
}

/* -- Model Exchange ----------------------------------------------------------------------- */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    KIND_CHECK(c, "fmi3EnterContinuousTimeMode", IN(STEPPING), ME)
    inst->event_mode = 0;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetPrior,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminate) {
    KIND_CHECK(c, "fmi3CompletedIntegratorStep", IN(STEPPING), ME)
    (void)noSetPrior;
    *enterEventMode = fmi3False;
    *terminate = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
    KIND_CHECK(c, "fmi3SetTime", IN(STEPPING), ME)
    if (cosim_set_time(&inst->data, time, inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi3SetTime");
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    KIND_CHECK(c, "fmi3SetContinuousStates", IN(STEPPING), ME)
    if (cosim_set_states(&inst->data, x, nx, inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi3SetContinuousStates");
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    KIND_CHECK(c, "fmi3GetContinuousStateDerivatives",
               IN(INITIALIZATION) | IN(STEPPING) | IN(TERMINATED), ME)
    if (cosim_get_derivatives(&inst->data, dx, nx, inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi3GetContinuousStateDerivatives");
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 indicators[], size_t ni) {
    KIND_CHECK(c, "fmi3GetEventIndicators", ANY_PHASE, ME)
    if (cosim_get_indicators(&inst->data, indicators, ni, inst->message, sizeof inst->message))
        return error(inst, "fmi3GetEventIndicators", inst->message);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    KIND_CHECK(c, "fmi3GetContinuousStates", ANY_PHASE, ME)
    if (nx != MODEL_NX) return error(inst, "fmi3GetContinuousStates", "wrong number of states");
    for (size_t i = 0; i < nx; i++) x[i] = inst->data.x[i];
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[],
                                             size_t nx) {
    KIND_CHECK(c, "fmi3GetNominalsOfContinuousStates", ANY_PHASE, ME)
    if (nx != MODEL_NX)
        return error(inst, "fmi3GetNominalsOfContinuousStates", "wrong number of states");
    for (size_t i = 0; i < nx; i++) nominals[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    CHECK(c, "fmi3GetNumberOfEventIndicators", ANY_PHASE | IN(FAILED))
    *n = MODEL_NZ;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    CHECK(c, "fmi3GetNumberOfContinuousStates", ANY_PHASE | IN(FAILED))
    *n = MODEL_NX;
    return fmi3OK;
}

/* -- Co-Simulation ------------------------------------------------------------------------ */
fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    KIND_CHECK(c, "fmi3EnterStepMode", IN(STEPPING), CS)
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    KIND_CHECK(c, "fmi3GetOutputDerivatives", ANY_PHASE, CS)
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return error(inst, "fmi3GetOutputDerivatives", "not provided (maxOutputDerivativeOrder 0)");
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    KIND_CHECK(c, "fmi3DoStep", IN(STEPPING), CS)
    (void)noSetPrior;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    int failed = cosim_do_step(&inst->data, t, h, inst->message, sizeof inst->message);
    *lastSuccessfulTime = failed ? t : inst->data.time;
    if (failed) return runtime_error(inst, "fmi3DoStep");
    /* a Reset(stop=True) ends the run at its event, lastSuccessfulTime */
    *terminateSimulation = cosim_terminated(&inst->data) ? fmi3True : fmi3False;
    return fmi3OK;
}
