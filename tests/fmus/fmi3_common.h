/* What the FMI 3 test FMUs of the cosim tests (filter3_cs.c, types3.c, events3.c) share:
 * fmi3GetVersion, fmi3SetDebugLogging, no Scheduled Execution, the NO_VALUES macro (a
 * getter/setter of a type the model has no variables of), and the functions they do not
 * support (each returns fmi3Error and logs why through the model's unsupported()).
 * Included right after the model's unsupported(instance, function); a model that has
 * configuration mode defines HAS_CONFIGURATION_MODE first, one that answers
 * fmi3GetIntervalDecimal HAS_INTERVAL_DECIMAL, one that computes directional derivatives
 * HAS_DIRECTIONAL_DERIVATIVE.  Written for these tests.
 */
FMI3_Export const char *fmi3GetVersion(void) { return fmi3Version; }
FMI3_Export fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n,
                                           const fmi3String categories[]) { return fmi3OK; }

FMI3_Export fmi3Instance fmi3InstantiateScheduledExecution(
        fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
        fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
        fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lock,
        fmi3UnlockPreemptionCallback unlock) {
    if (log) log(environment, fmi3Error, "logStatusError", "no Scheduled Execution interface");
    return NULL;
}

#define NO_VALUES(function, type)                                                            \
    FMI3_Export fmi3Status function(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                                    type values[], size_t nValues) {                          \
        return nvr ? unsupported(c, #function) : fmi3OK; }

FMI3_Export fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr,
                                                           size_t *n) {
    return unsupported(c, "fmi3GetNumberOfVariableDependencies"); }
FMI3_Export fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                                   size_t elements[], fmi3ValueReference independents[],
                                                   size_t independentElements[],
                                                   fmi3DependencyKind kinds[], size_t n) {
    return unsupported(c, "fmi3GetVariableDependencies"); }
FMI3_Export fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) {
    return unsupported(c, "fmi3GetFMUState"); }
FMI3_Export fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) {
    return unsupported(c, "fmi3SetFMUState"); }
FMI3_Export fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) {
    return unsupported(c, "fmi3FreeFMUState"); }
FMI3_Export fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *size) {
    return unsupported(c, "fmi3SerializedFMUStateSize"); }
FMI3_Export fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte bytes[],
                                             size_t size) {
    return unsupported(c, "fmi3SerializeFMUState"); }
FMI3_Export fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                               fmi3FMUState *s) {
    return unsupported(c, "fmi3DeserializeFMUState"); }
#ifndef HAS_DIRECTIONAL_DERIVATIVE
FMI3_Export fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                                    size_t nKnowns, const fmi3Float64 seed[],
                                                    size_t nSeed, fmi3Float64 sensitivity[],
                                                    size_t nSensitivity) {
    return unsupported(c, "fmi3GetDirectionalDerivative"); }
#endif
FMI3_Export fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                                size_t nUnknowns, const fmi3ValueReference knowns[],
                                                size_t nKnowns, const fmi3Float64 seed[],
                                                size_t nSeed, fmi3Float64 sensitivity[],
                                                size_t nSensitivity) {
    return unsupported(c, "fmi3GetAdjointDerivative"); }
FMI3_Export fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                               fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                               fmi3IntervalQualifier q[]) {
    return unsupported(c, "fmi3GetIntervalFraction"); }
FMI3_Export fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                           fmi3Float64 shifts[]) {
    return unsupported(c, "fmi3GetShiftDecimal"); }
FMI3_Export fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                            fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    return unsupported(c, "fmi3GetShiftFraction"); }
FMI3_Export fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                              const fmi3Float64 intervals[]) {
    return unsupported(c, "fmi3SetIntervalDecimal"); }
FMI3_Export fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                               const fmi3UInt64 counters[],
                                               const fmi3UInt64 resolutions[]) {
    return unsupported(c, "fmi3SetIntervalFraction"); }
FMI3_Export fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                           const fmi3Float64 shifts[]) {
    return unsupported(c, "fmi3SetShiftDecimal"); }
FMI3_Export fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                            const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    return unsupported(c, "fmi3SetShiftFraction"); }
FMI3_Export fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    return unsupported(c, "fmi3EvaluateDiscreteStates"); }
FMI3_Export fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clock,
                                                  fmi3Float64 activationTime) {
    return unsupported(c, "fmi3ActivateModelPartition"); }
FMI3_Export fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[],
                                                size_t nvr, const fmi3Int32 orders[],
                                                fmi3Float64 values[], size_t nValues) {
    return unsupported(c, "fmi3GetOutputDerivatives"); }
#ifndef HAS_CONFIGURATION_MODE
FMI3_Export fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterConfigurationMode"); }
FMI3_Export fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    return unsupported(c, "fmi3ExitConfigurationMode"); }
#endif
#ifndef HAS_INTERVAL_DECIMAL
FMI3_Export fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                              fmi3Float64 intervals[], fmi3IntervalQualifier q[]) {
    return unsupported(c, "fmi3GetIntervalDecimal"); }
#endif
