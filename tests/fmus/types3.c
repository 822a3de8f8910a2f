/* Test FMU (FMI 3.0, Co-Simulation and Model Exchange): every FMI 3 variable type.
 * Written for the cosim tests (not taken from any other project).
 *
 * States: the array x[n] (n a structural parameter, 1..4, set in configuration mode),
 *   der(x[i]) = ua[i] + i32_in - x[i]; CS advances it exactly over each step (inputs held).
 *   A rising edge of the discrete input b_in resets x to 0 (ME: in the event iteration;
 *   CS: at the communication point).
 * Outputs: ya = x (array), f32_out = 3 f32_in (in float32), each integer output = its input,
 *   b_out = !b_in, e_out = e_in, label_length = strlen(label) (String parameter),
 *   blob_sum = the sum of the bytes of blob (Binary parameter).
 * The FMI state machine is checked: a discrete input (every integer, Boolean and
 * Enumeration input) set in continuous-time mode is refused with a logged message.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define TOKEN "{0b7c3f52-7e1d-4c9a-9d0e-5a2f61c8e3b4}"
#define N_MAX 4

enum { TIME, N, X, DER_X, UA, YA, F32_IN, F32_OUT,
       I8_IN, U8_IN, I16_IN, U16_IN, I32_IN, U32_IN, I64_IN, U64_IN, B_IN, E_IN,
       I8_OUT, U8_OUT, I16_OUT, U16_OUT, I32_OUT, U32_OUT, I64_OUT, U64_OUT, B_OUT, E_OUT,
       LABEL, LABEL_LENGTH, BLOB, BLOB_SUM, N_VARIABLES };
#define N_DISCRETE_IN (E_IN - I8_IN + 1)          /* I8_IN..E_IN; outputs at +N_DISCRETE_IN */

typedef enum { INSTANTIATED, CONFIGURATION, INITIALIZATION, EVENT, CONTINUOUS, STEP,
               TERMINATED } Mode;
static const char *MODE_NAMES[] = {"instantiated", "configuration mode", "initialization mode",
                                   "event mode", "continuous-time mode", "step mode", "terminated"};

typedef struct {
    double time, x[N_MAX], ua[N_MAX];
    size_t n;
    float f32_in;
    int64_t i[N_VARIABLES];            /* the signed and Boolean values, by value reference */
    uint64_t u64_in;
    int b_before;                      /* b_in when the reset was last considered */
    char label[64];
    unsigned char blob[64];
    size_t blob_size;
    Mode mode;
    int me;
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

#define HAS_CONFIGURATION_MODE
#include "fmi3_common.h"

static void start_values(Instance *c) {
    size_t k;
    memset(c->i, 0, sizeof c->i);
    c->n = 3;
    for (k = 0; k < N_MAX; k++) { c->x[k] = (double)(k + 1); c->ua[k] = 0.0; }
    c->f32_in = 0.0f;
    c->u64_in = 0;
    c->i[E_IN] = 1;
    snprintf(c->label, sizeof c->label, "abc");
    c->blob[0] = 1; c->blob[1] = 2; c->blob_size = 2;
    c->mode = INSTANTIATED;
}

static void reset_on_rising_edge(Instance *c) {
    size_t k;
    if (c->i[B_IN] && !c->b_before)
        for (k = 0; k < c->n; k++) c->x[k] = 0.0;
    c->b_before = (int)c->i[B_IN];
}

/* ---- instantiation and modes ---------------------------------------------------------- */
static Instance *create(fmi3String token, fmi3InstanceEnvironment environment,
                        fmi3LogMessageCallback log, int me) {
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
    start_values(c);
    return c;
}


FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
        const fmi3ValueReference required[], size_t nRequired,
        fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
        fmi3IntermediateUpdateCallback intermediateUpdate) {
    if (eventModeUsed) {
        if (log) log(environment, fmi3Error, "logStatusError", "hasEventMode is false");
        return NULL;
    }
    return create(token, environment, log, 0);
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log) {
    return create(token, environment, log, 1);
}


FMI3_Export void fmi3FreeInstance(fmi3Instance c) { free(c); }

FMI3_Export fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != INSTANTIATED) return fail(c, "fmi3EnterConfigurationMode outside the "
                                             "instantiated state");
    c->mode = CONFIGURATION;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (c->mode != CONFIGURATION) return fail(c, "fmi3ExitConfigurationMode outside "
                                              "configuration mode");
    c->mode = INSTANTIATED;
    return fmi3OK;
}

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
    c->b_before = (int)c->i[B_IN];
    c->mode = c->me ? EVENT : STEP;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (!c->me) return unsupported(c, "fmi3EnterEventMode (hasEventMode is false)");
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

FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *needUpdate,
                                                fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                                fmi3Boolean *valuesChanged,
                                                fmi3Boolean *nextEventTimeDefined,
                                                fmi3Float64 *nextEventTime) {
    Instance *c = (Instance *)instance;
    int rising = c->i[B_IN] && !c->b_before;
    if (c->mode != EVENT) return fail(c, "fmi3UpdateDiscreteStates outside event mode");
    reset_on_rising_edge(c);
    *needUpdate = fmi3False;
    *terminate = fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = rising ? fmi3True : fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3Terminate(fmi3Instance c) { ((Instance *)c)->mode = TERMINATED; return fmi3OK; }
FMI3_Export fmi3Status fmi3Reset(fmi3Instance c) { start_values((Instance *)c); return fmi3OK; }

/* ---- which values: value references, array sizes, when they may be set ----------------- */
static size_t size_of(Instance *c, fmi3ValueReference vr) {
    return (vr == X || vr == DER_X || vr == UA || vr == YA) ? c->n : 1;
}

static fmi3Status check(Instance *c, const fmi3ValueReference vr[], size_t nvr, size_t nValues,
                        fmi3ValueReference first, fmi3ValueReference last, const char *function) {
    size_t k, total = 0;
    char message[200];
    for (k = 0; k < nvr; k++) {
        if (vr[k] < first || vr[k] > last) {
            snprintf(message, sizeof message, "%s: value reference %u is not of this type",
                     function, (unsigned)vr[k]);
            return fail(c, message);
        }
        total += size_of(c, vr[k]);
    }
    if (total != nValues) {
        snprintf(message, sizeof message, "%s: nValues = %zu, expected %zu", function,
                 nValues, total);
        return fail(c, message);
    }
    return fmi3OK;
}

static fmi3Status settable(Instance *c, const fmi3ValueReference vr[], size_t nvr) {
    size_t k;
    char message[200];
    for (k = 0; k < nvr; k++) {
        fmi3ValueReference v = vr[k];
        int ok;
        if (v == N) ok = c->mode == CONFIGURATION;
        else if (v == UA || v == F32_IN) ok = c->mode != TERMINATED;           /* continuous */
        else if (v >= I8_IN && v <= E_IN)
            ok = c->mode == INSTANTIATED || c->mode == INITIALIZATION || c->mode == EVENT
                 || c->mode == STEP;                                             /* discrete */
        else if (v == LABEL || v == BLOB || v == X)
            ok = c->mode == INSTANTIATED || c->mode == INITIALIZATION;
        else ok = 0;
        if (!ok) {
            snprintf(message, sizeof message, "variable with value reference %u cannot be set "
                     "in %s", (unsigned)v, MODE_NAMES[c->mode]);
            return fail(c, message);
        }
    }
    return fmi3OK;
}

/* ---- Float64 and Float32 -------------------------------------------------------------- */
static void derivatives(Instance *c, double dx[]) {
    size_t k;
    for (k = 0; k < c->n; k++) dx[k] = c->ua[k] + (double)c->i[I32_IN] - c->x[k];
}

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k, j, at = 0;
    double dx[N_MAX];
    if (check(c, vr, nvr, nValues, TIME, YA, "fmi3GetFloat64") != fmi3OK || 0) return fmi3Error;
    derivatives(c, dx);
    for (k = 0; k < nvr; k++) {
        switch (vr[k]) {
        case TIME: values[at++] = c->time; break;
        case X: case YA: for (j = 0; j < c->n; j++) values[at++] = c->x[j]; break;
        case DER_X: for (j = 0; j < c->n; j++) values[at++] = dx[j]; break;
        case UA: for (j = 0; j < c->n; j++) values[at++] = c->ua[j]; break;
        default: return fail(c, "fmi3GetFloat64: not a Float64 variable");
        }
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k, j, at = 0;
    if (check(c, vr, nvr, nValues, X, UA, "fmi3SetFloat64") != fmi3OK) return fmi3Error;
    if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        double *target = vr[k] == UA ? c->ua : c->x;
        for (j = 0; j < c->n; j++) target[j] = values[at++];
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, fmi3Float32 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check(c, vr, nvr, nValues, F32_IN, F32_OUT, "fmi3GetFloat32") != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) values[k] = vr[k] == F32_IN ? c->f32_in : 3.0f * c->f32_in;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, const fmi3Float32 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    if (check(c, vr, nvr, nValues, F32_IN, F32_IN, "fmi3SetFloat32") != fmi3OK) return fmi3Error;
    if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) c->f32_in = values[k];
    return fmi3OK;
}

/* ---- the integer types and Boolean: one value reference per type, input and output ---- */
static int64_t output_value(Instance *c, fmi3ValueReference vr) {
    if (vr == B_OUT) return !c->i[B_IN];
    if (vr == LABEL_LENGTH) return (int64_t)strlen(c->label);
    if (vr == BLOB_SUM) {
        size_t k;
        int64_t sum = 0;
        for (k = 0; k < c->blob_size; k++) sum += c->blob[k];
        return sum;
    }
    if (vr >= I8_OUT && vr <= E_OUT) return c->i[vr - N_DISCRETE_IN];
    return c->i[vr];
}

#define INTEGER_IO(T, ctype, in_vr, out_vr)                                                    \
    FMI3_Export fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference vr[],    \
                                      size_t nvr, ctype values[], size_t nValues) {            \
        Instance *c = (Instance *)instance;                                                    \
        size_t k;                                                                              \
        for (k = 0; k < nvr; k++)                                                              \
            if (vr[k] != in_vr && vr[k] != out_vr)                                             \
                return check(c, vr + k, 1, 1, N_VARIABLES, N_VARIABLES, "fmi3Get" #T);          \
        if (nValues != nvr) return fail(c, "fmi3Get" #T ": nValues != nValueReferences");      \
        for (k = 0; k < nvr; k++) values[k] = (ctype)output_value(c, vr[k]);                   \
        return fmi3OK; }                                                                       \
    FMI3_Export fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference vr[],    \
                                      size_t nvr, const ctype values[], size_t nValues) {      \
        Instance *c = (Instance *)instance;                                                    \
        size_t k;                                                                              \
        for (k = 0; k < nvr; k++)                                                              \
            if (vr[k] != in_vr)                                                                \
                return check(c, vr + k, 1, 1, N_VARIABLES, N_VARIABLES, "fmi3Set" #T);          \
        if (nValues != nvr) return fail(c, "fmi3Set" #T ": nValues != nValueReferences");      \
        if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;                                  \
        for (k = 0; k < nvr; k++) c->i[in_vr] = (int64_t)values[k];                            \
        return fmi3OK; }

INTEGER_IO(Int8, fmi3Int8, I8_IN, I8_OUT)
INTEGER_IO(UInt8, fmi3UInt8, U8_IN, U8_OUT)
INTEGER_IO(Int16, fmi3Int16, I16_IN, I16_OUT)
INTEGER_IO(UInt16, fmi3UInt16, U16_IN, U16_OUT)
INTEGER_IO(UInt32, fmi3UInt32, U32_IN, U32_OUT)
INTEGER_IO(Boolean, fmi3Boolean, B_IN, B_OUT)

/* Int32: i32 and label_length; Int64: i64 and the enumeration; UInt64: u64, n, blob_sum */
FMI3_Export fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, fmi3Int32 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] != I32_IN && vr[k] != I32_OUT && vr[k] != LABEL_LENGTH)
            return fail(c, "fmi3GetInt32: not an Int32 variable");
        values[k] = (fmi3Int32)output_value(c, vr[k]);
    }
    return nValues == nvr ? fmi3OK : fail(c, "fmi3GetInt32: nValues != nValueReferences");
}

FMI3_Export fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++)
        if (vr[k] != I32_IN) return fail(c, "fmi3SetInt32: not an Int32 input");
    if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) c->i[I32_IN] = values[k];
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, fmi3Int64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] != I64_IN && vr[k] != I64_OUT && vr[k] != E_IN && vr[k] != E_OUT)
            return fail(c, "fmi3GetInt64: not an Int64 or Enumeration variable");
        values[k] = output_value(c, vr[k]);
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++)
        if (vr[k] != I64_IN && vr[k] != E_IN) return fail(c, "fmi3SetInt64: not an input");
    if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == E_IN && (values[k] < 1 || values[k] > 3))
            return fail(c, "e_in: not an item of the enumeration Mode (1, 2, 3)");
        c->i[vr[k]] = values[k];
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, fmi3UInt64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == U64_IN || vr[k] == U64_OUT) values[k] = c->u64_in;
        else if (vr[k] == N) values[k] = c->n;
        else if (vr[k] == BLOB_SUM) values[k] = (fmi3UInt64)output_value(c, BLOB_SUM);
        else return fail(c, "fmi3GetUInt64: not a UInt64 variable");
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, const fmi3UInt64 values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++)
        if (vr[k] != U64_IN && vr[k] != N) return fail(c, "fmi3SetUInt64: not settable");
    if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (vr[k] == N) {
            if (values[k] < 1 || values[k] > N_MAX) return fail(c, "n must be 1..4");
            c->n = (size_t)values[k];
        } else {
            c->u64_in = values[k];
        }
    }
    return fmi3OK;
}

/* ---- String and Binary parameters ----------------------------------------------------- */
FMI3_Export fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, fmi3String values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] != LABEL) return fail(c, "fmi3GetString: not a String variable");
        values[k] = c->label;
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, const fmi3String values[], size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++)
        if (vr[k] != LABEL) return fail(c, "fmi3SetString: not a String variable");
    if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) snprintf(c->label, sizeof c->label, "%s", values[k]);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, size_t sizes[], fmi3Binary values[],
                                     size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++) {
        if (vr[k] != BLOB) return fail(c, "fmi3GetBinary: not a Binary variable");
        sizes[k] = c->blob_size;
        values[k] = c->blob;
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, const size_t sizes[], const fmi3Binary values[],
                                     size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t k;
    for (k = 0; k < nvr; k++)
        if (vr[k] != BLOB) return fail(c, "fmi3SetBinary: not a Binary variable");
    if (settable(c, vr, nvr) != fmi3OK) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        if (sizes[k] > sizeof c->blob) return fail(c, "blob: more than 64 bytes");
        memcpy(c->blob, values[k], sizes[k]);
        c->blob_size = sizes[k];
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    fmi3Clock values[]) {
    return nvr ? unsupported(c, "fmi3GetClock") : fmi3OK; }
FMI3_Export fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Clock values[]) {
    return nvr ? unsupported(c, "fmi3SetClock") : fmi3OK; }

/* ---- Model Exchange --------------------------------------------------------------------- */
FMI3_Export fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Instance *)c)->time = t; return fmi3OK; }
FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[],
                                               size_t n) {
    Instance *c = (Instance *)instance;
    if (n != c->n) return fail(c, "fmi3SetContinuousStates: wrong number of states");
    memcpy(c->x, x, n * sizeof x[0]);
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[],
                                                         size_t n) {
    Instance *c = (Instance *)instance;
    if (n != c->n) return fail(c, "fmi3GetContinuousStateDerivatives: wrong number of states");
    derivatives(c, dx);
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n) {
    Instance *c = (Instance *)instance;
    if (n != c->n) return fail(c, "fmi3GetContinuousStates: wrong number of states");
    memcpy(x, c->x, n * sizeof x[0]);
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 x[],
                                                         size_t n) {
    size_t k;
    for (k = 0; k < n; k++) x[k] = 1.0;
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) {
    return n ? unsupported(c, "fmi3GetEventIndicators (it has none)") : fmi3OK; }
FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    *n = 0; return fmi3OK; }
FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    *n = ((Instance *)c)->n; return fmi3OK; }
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
    size_t k;
    *eventHandlingNeeded = fmi3False;
    *terminate = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = c->time;
    if (c->mode != STEP) return fail(c, "fmi3DoStep outside step mode");
    reset_on_rising_edge(c);
    for (k = 0; k < c->n; k++) {
        double target = c->ua[k] + (double)c->i[I32_IN];
        c->x[k] = target + (c->x[k] - target) * exp(-h);
    }
    c->time = t + h;
    *lastSuccessfulTime = c->time;
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterStepMode (there is no event mode to leave)"); }
