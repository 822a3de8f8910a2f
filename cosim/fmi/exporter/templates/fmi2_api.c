/* FMI 2.0 Model Exchange and Co-Simulation API over the cosim runtime. Part of cosim.
 * Every function of both interfaces is exported; those the FMU does not support return
 * fmi2Error and log why. Errors are always logged through the importer's logger. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "cosim_runtime.h"

#define FMI_ERROR_STATUS fmi2Error
#include "fmi_wrapper.h"

typedef struct {
    CosimData data;
    fmi2Type type;
    Phase phase;
    int event_mode;                 /* ME: in event mode (else continuous-time mode) */
    fmi2Boolean logging;
    fmi2CallbackFunctions callbacks;
    char name[256];
    char message[512];
} Instance;

/* The logger's message is a printf format: pass the text itself (with any '%' doubled), so
 * that hosts which read the format without formatting it (ctypes loggers) see the text. */
static void log_message(Instance *inst, fmi2Status status, const char *category,
                        const char *message) {
    char escaped[1600];
    size_t j = 0;
    for (size_t i = 0; message[i] && j + 2 < sizeof escaped; i++) {
        if (message[i] == '%') escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    if (inst->callbacks.logger && (status >= fmi2Error || inst->logging))
        inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, status,
                               category, escaped);
}

static fmi2Status error(Instance *inst, const char *function, const char *what) {
    char text[768];
    snprintf(text, sizeof text, "%s: %s", function, what);
    log_message(inst, fmi2Error, "logStatusError", text);
    return fmi2Error;
}

static fmi2Status runtime_error(Instance *inst, const char *function) {
    inst->phase = FAILED;
    return error(inst, function, inst->message);
}


const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK(c, "fmi2SetDebugLogging", ANY_PHASE | IN(FAILED))
    (void)nCategories; (void)categories;
    inst->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions || !functions->logger) return NULL;
    const char *name = instanceName ? instanceName : "?";
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: the GUID does not match this FMU's "
                          MODEL_GUID);
        return NULL;
    }
    Instance *inst = functions->allocateMemory ? functions->allocateMemory(1, sizeof *inst)
                                               : calloc(1, sizeof *inst);
    if (!inst) return NULL;
    memset(inst, 0, sizeof *inst);
    inst->type = fmuType;
    inst->logging = loggingOn;
    inst->callbacks = *functions;
    snprintf(inst->name, sizeof inst->name, "%s", name);
    cosim_data_init(&inst->data, 0.0);
    inst->phase = INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    if (inst->callbacks.freeMemory) inst->callbacks.freeMemory(inst);
    else free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK(c, "fmi2SetupExperiment", IN(INSTANTIATED))
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (cosim_set_time(&inst->data, startTime, inst->message, sizeof inst->message))
        return error(inst, "fmi2SetupExperiment", inst->message);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2EnterInitializationMode", IN(INSTANTIATED))
    inst->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2ExitInitializationMode", IN(INITIALIZATION))
    cosim_data_start(&inst->data);
    inst->phase = STEPPING;
    inst->event_mode = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(c, "fmi2Terminate", IN(STEPPING))
    inst->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(c, "fmi2Reset", ANY_PHASE | IN(FAILED))
    cosim_data_init(&inst->data, 0.0);
    inst->phase = INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    CHECK(c, "fmi2GetReal", ANY_PHASE | IN(FAILED))
    for (size_t i = 0; i < nvr; i++)
        if (cosim_get_real(&inst->data, vr[i], &value[i], inst->message, sizeof inst->message))
            return error(inst, "fmi2GetReal", inst->message);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK(c, "fmi2SetReal", IN(INSTANTIATED) | IN(INITIALIZATION) | IN(STEPPING))
    for (size_t i = 0; i < nvr; i++)
        if (cosim_set_real(&inst->data, vr[i], value[i], inst->message, sizeof inst->message))
            return runtime_error(inst, "fmi2SetReal");
    return fmi2OK;
}

#define NO_VARIABLES(function, type) \
    fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, type value[]) { \
        CHECK(c, #function, ANY_PHASE | IN(FAILED)) \
        (void)vr; (void)value; \
        return nvr == 0 ? fmi2OK : error(inst, #function, "this FMU has only Real variables"); \
    }
NO_VARIABLES(fmi2GetInteger, fmi2Integer)
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES(fmi2GetString, fmi2String)
NO_VARIABLES(fmi2SetInteger, const fmi2Integer)
NO_VARIABLES(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES(fmi2SetString, const fmi2String)

/* -- FMU state ---------------------------------------------------------------------------- */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK(c, "fmi2GetFMUstate", ANY_PHASE)
    CosimData *copy = (CosimData *)*state;
    if (!copy) {
        copy = inst->callbacks.allocateMemory ? inst->callbacks.allocateMemory(1, sizeof *copy)
                                              : calloc(1, sizeof *copy);
        if (!copy) return error(inst, "fmi2GetFMUstate", "out of memory");
    }
    *copy = inst->data;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK(c, "fmi2SetFMUstate", ANY_PHASE | IN(FAILED))
    if (!state) return error(inst, "fmi2SetFMUstate", "the FMU state is NULL");
    inst->data = *(CosimData *)state;
    if (inst->phase == FAILED) inst->phase = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK(c, "fmi2FreeFMUstate", ANY_PHASE | IN(FAILED))
    if (state && *state) {
        if (inst->callbacks.freeMemory) inst->callbacks.freeMemory(*state);
        else free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    CHECK(c, "fmi2SerializedFMUstateSize", ANY_PHASE | IN(FAILED))
    (void)state;
    *size = cosim_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    CHECK(c, "fmi2SerializeFMUstate", ANY_PHASE | IN(FAILED))
    if (!state || size < cosim_serialized_size())
        return error(inst, "fmi2SerializeFMUstate", "no state, or the buffer is too small");
    cosim_serialize((const CosimData *)state, bytes);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    CHECK(c, "fmi2DeSerializeFMUstate", ANY_PHASE | IN(FAILED))
    CosimData copy;
    if (cosim_deserialize(&copy, bytes, size, inst->message, sizeof inst->message))
        return error(inst, "fmi2DeSerializeFMUstate", inst->message);
    fmi2FMUstate target = *state;
    if (!target) {
        target = inst->callbacks.allocateMemory ? inst->callbacks.allocateMemory(1, sizeof copy)
                                                : calloc(1, sizeof copy);
        if (!target) return error(inst, "fmi2DeSerializeFMUstate", "out of memory");
    }
    *(CosimData *)target = copy;
    *state = target;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[]) {
    CHECK(c, "fmi2GetDirectionalDerivative", IN(INITIALIZATION) | IN(STEPPING) | IN(TERMINATED))
    if (directional_derivative(&inst->data, u, nu, k, nk, dk, du, inst->message,
                               sizeof inst->message))
        return error(inst, "fmi2GetDirectionalDerivative", inst->message);
    return fmi2OK;
}

/* -- Model Exchange ----------------------------------------------------------------------- */
#define ME_CHECK(c, function, mask) \
    CHECK(c, function, mask) \
    if (inst->type != fmi2ModelExchange) \
        return error(inst, function, "only for Model Exchange instances");

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ME_CHECK(c, "fmi2EnterEventMode", IN(STEPPING))
    inst->event_mode = 1;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    ME_CHECK(c, "fmi2NewDiscreteStates", IN(STEPPING))
    int changed, terminate, defined;
    double next;
    info->newDiscreteStatesNeeded = fmi2False;       /* the event iteration is done inside */
    info->nominalsOfContinuousStatesChanged = fmi2False;
    if (cosim_event_update(&inst->data, &changed, &terminate, &defined, &next, inst->message,
                           sizeof inst->message))
        return runtime_error(inst, "fmi2NewDiscreteStates");
    info->terminateSimulation = terminate ? fmi2True : fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    info->nextEventTime = next;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ME_CHECK(c, "fmi2EnterContinuousTimeMode", IN(STEPPING))
    inst->event_mode = 0;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminate) {
    ME_CHECK(c, "fmi2CompletedIntegratorStep", IN(STEPPING))
    (void)noSetPrior;
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ME_CHECK(c, "fmi2SetTime", IN(INSTANTIATED) | IN(INITIALIZATION) | IN(STEPPING))
    if (cosim_set_time(&inst->data, time, inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi2SetTime");
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    ME_CHECK(c, "fmi2SetContinuousStates", IN(STEPPING))
    if (cosim_set_states(&inst->data, x, nx, inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi2SetContinuousStates");
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    ME_CHECK(c, "fmi2GetDerivatives", IN(INITIALIZATION) | IN(STEPPING) | IN(TERMINATED))
    if (cosim_get_derivatives(&inst->data, dx, nx, inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi2GetDerivatives");
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real indicators[], size_t ni) {
    ME_CHECK(c, "fmi2GetEventIndicators", ANY_PHASE)
    if (cosim_get_indicators(&inst->data, indicators, ni, inst->message, sizeof inst->message))
        return error(inst, "fmi2GetEventIndicators", inst->message);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    ME_CHECK(c, "fmi2GetContinuousStates", ANY_PHASE)
    if (nx != MODEL_NX) return error(inst, "fmi2GetContinuousStates", "wrong number of states");
    for (size_t i = 0; i < nx; i++) x[i] = inst->data.x[i];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominals[], size_t nx) {
    ME_CHECK(c, "fmi2GetNominalsOfContinuousStates", ANY_PHASE)
    if (nx != MODEL_NX)
        return error(inst, "fmi2GetNominalsOfContinuousStates", "wrong number of states");
    for (size_t i = 0; i < nx; i++) nominals[i] = 1.0;
    return fmi2OK;
}

/* -- Co-Simulation ------------------------------------------------------------------------ */
#define CS_CHECK(c, function, mask) \
    CHECK(c, function, mask) \
    if (inst->type != fmi2CoSimulation) \
        return error(inst, function, "only for Co-Simulation instances");

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    CS_CHECK(c, "fmi2SetRealInputDerivatives", ANY_PHASE)
    (void)vr; (void)nvr; (void)order; (void)value;
    return error(inst, "fmi2SetRealInputDerivatives", "inputs are held over a step "
                 "(canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    CS_CHECK(c, "fmi2GetRealOutputDerivatives", ANY_PHASE)
    (void)vr; (void)nvr; (void)order; (void)value;
    return error(inst, "fmi2GetRealOutputDerivatives", "not provided "
                 "(maxOutputDerivativeOrder is 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    CS_CHECK(c, "fmi2DoStep", IN(STEPPING))
    (void)noSetPrior;
    if (cosim_do_step(&inst->data, t, h, inst->message, sizeof inst->message))
        return runtime_error(inst, "fmi2DoStep");
    if (cosim_terminated(&inst->data)) {    /* a Reset(stop=True): the run ends there */
        log_message(inst, fmi2Discard, "logStatusError", "fmi2DoStep: the model asked to "
                    "stop the simulation (fmi2Terminated, fmi2LastSuccessfulTime)");
        return fmi2Discard;
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CS_CHECK(c, "fmi2CancelStep", ANY_PHASE | IN(FAILED))
    return error(inst, "fmi2CancelStep", "doStep is synchronous: nothing to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CS_CHECK(c, "fmi2GetStatus", ANY_PHASE | IN(FAILED))
    (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CS_CHECK(c, "fmi2GetRealStatus", ANY_PHASE | IN(FAILED))
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = inst->data.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CS_CHECK(c, "fmi2GetIntegerStatus", ANY_PHASE | IN(FAILED))
    (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CS_CHECK(c, "fmi2GetBooleanStatus", ANY_PHASE | IN(FAILED))
    if (s != fmi2Terminated) return fmi2Discard;
    *value = cosim_terminated(&inst->data) ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CS_CHECK(c, "fmi2GetStringStatus", ANY_PHASE | IN(FAILED))
    (void)s; (void)value;
    return fmi2Discard;
}
