/* FootProsthesis.fmu, FMI 3.0: the native co-simulation library.
 *
 * The same worker and link as the FMI 2.0 library (footprosthesis.c, link.h): the
 * footenv model runs in a Python worker process, one request per FMI call. Value
 * reference 0 is the independent variable time. Float64 maps to the worker's Real,
 * Boolean to its Boolean; the FMU has no variables of the other types, no event
 * mode, no clocks and no intermediate updates.
 */
#include "link.h"
#include "fmi3.h"

#define INSTANCE(call)                 \
    Instance *inst = (Instance *)c;    \
    if (!inst) return fmi3Error;       \
    const char *call_ = call;          \
    (void)call_

#define MAX_BOOLEANS 256

static void deliver3(const Instance *inst, int status, const char *category, const char *message) {
    fmi3LogMessageCallback log = (fmi3LogMessageCallback)inst->callback;
    log(inst->environment, (fmi3Status)status, category, message);
}

static fmi3Status unsupported(fmi3Instance c, const char *call, const char *why) {
    INSTANCE(call);
    logf_(inst, S_ERROR, "%s: not supported (%s)", call, why);
    return fmi3Error;
}

/* Get/Set of a type the FMU has no variable of: fine for no value references, else an error. */
static fmi3Status no_variables(fmi3Instance c, const char *call, size_t nvr) {
    if (nvr == 0) return c ? fmi3OK : fmi3Error;
    return unsupported(c, call, "FootProsthesis has no variable of this type; its types are Float64, "
                                "Boolean and String");
}

static int scalars(Instance *inst, const char *call, size_t nvr, size_t nValues) {
    if (nvr == nValues) return 1;
    logf_(inst, S_ERROR, "%s: nValues = %zu but nValueReferences = %zu (every variable is a scalar)", call, nValues,
          nvr);
    return 0;
}

FMI3_EXPORT const char *fmi3GetVersion(void) { return fmi3Version; }

FMI3_EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                                           const fmi3String categories[]) {
    INSTANCE("fmi3SetDebugLogging");
    return (fmi3Status)set_debug_logging(inst, call_, loggingOn, nCategories, categories);
}

FMI3_EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                                      fmi3String resourcePath, fmi3Boolean visible,
                                                      fmi3Boolean loggingOn, fmi3InstanceEnvironment environment,
                                                      fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(environment, fmi3Error, "logStatusError",
                               "fmi3InstantiateModelExchange: FootProsthesis is a co-simulation FMU only");
    return NULL;
}

FMI3_EXPORT fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
    fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption,
    fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(environment, fmi3Error, "logStatusError",
                               "fmi3InstantiateScheduledExecution: FootProsthesis is a co-simulation FMU only");
    return NULL;
}

FMI3_EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[], size_t nRequiredIntermediateVariables,
    fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
    fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables; (void)intermediateUpdate;
    Instance *inst = new_instance(instanceName, deliver3, (void *)logMessage, instanceEnvironment, loggingOn);
    if (!inst) return NULL;
    const char *call = "fmi3InstantiateCoSimulation";
    if (!instantiationToken || strcmp(instantiationToken, FOOT_GUID) != 0) {
        logf_(inst, S_ERROR, "%s: instantiationToken %s is not this FMU's %s (modelDescription.xml and binary from "
              "different builds?)", call, instantiationToken ? instantiationToken : "(null)", FOOT_GUID);
        free_instance(inst);
        return NULL;
    }
    if (eventModeUsed || nRequiredIntermediateVariables) {
        logf_(inst, S_ERROR, "%s: FootProsthesis has no event mode and no intermediate variables", call);
        free_instance(inst);
        return NULL;
    }
    if (!resourcePath || !*resourcePath) {
        logf_(inst, S_ERROR, "%s: resourcePath is empty: it must be the FMU's resources folder", call);
        free_instance(inst);
        return NULL;
    }
    /* FMI 3.0 gives a path; a file URI is taken too */
    const char *why = NULL;
    char *resources = strncasecmp(resourcePath, "file:", 5) == 0 ? uri_to_path(resourcePath, &why)
                                                                : strdup(resourcePath);
    if (!resources) {
        logf_(inst, S_ERROR, "%s: resourcePath '%s': %s", call, resourcePath, why ? why : "out of memory");
        free_instance(inst);
        return NULL;
    }
    size_t length = strlen(resources);
    while (length > 1 && resources[length - 1] == '/') resources[--length] = '\0';
    int started = start_worker(inst, resources, "fmi3");
    free(resources);
    if (!started) {
        free_instance(inst);
        return NULL;
    }
    return inst;
}

FMI3_EXPORT void fmi3FreeInstance(fmi3Instance c) { quit_and_free((Instance *)c); }

FMI3_EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                                   fmi3Float64 tolerance, fmi3Float64 startTime,
                                                   fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    INSTANCE("fmi3EnterInitializationMode");
    begin(inst, OP_SETUP);
    put_i32(&inst->out, toleranceDefined);
    put_f64(&inst->out, tolerance);
    put_f64(&inst->out, startTime);
    put_i32(&inst->out, stopTimeDefined);
    put_f64(&inst->out, stopTime);
    int status = transact(inst, call_);
    if (status > S_WARNING) return (fmi3Status)status;
    int entered = simple_call(inst, OP_ENTER_INIT, call_);
    return (fmi3Status)(entered > status ? entered : status);
}

FMI3_EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    INSTANCE("fmi3ExitInitializationMode");
    return (fmi3Status)simple_call(inst, OP_EXIT_INIT, call_);
}
FMI3_EXPORT fmi3Status fmi3Terminate(fmi3Instance c) {
    INSTANCE("fmi3Terminate");
    return (fmi3Status)simple_call(inst, OP_TERMINATE, call_);
}
FMI3_EXPORT fmi3Status fmi3Reset(fmi3Instance c) {
    INSTANCE("fmi3Reset");
    return (fmi3Status)reset(inst, call_);
}

/* ------------------------------------------------------------- variables */
FMI3_EXPORT fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                      fmi3Float64 values[], size_t nValues) {
    INSTANCE("fmi3GetFloat64");
    if (!scalars(inst, call_, nvr, nValues)) return fmi3Error;
    return (fmi3Status)get_values(inst, OP_GET_REAL, call_, vr, nvr, values, sizeof *values);
}
FMI3_EXPORT fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                      const fmi3Float64 values[], size_t nValues) {
    INSTANCE("fmi3SetFloat64");
    if (!scalars(inst, call_, nvr, nValues)) return fmi3Error;
    return (fmi3Status)set_values(inst, OP_SET_REAL, call_, vr, nvr, values, sizeof *values);
}
FMI3_EXPORT fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                      fmi3Boolean values[], size_t nValues) {
    INSTANCE("fmi3GetBoolean");
    if (!scalars(inst, call_, nvr, nValues)) return fmi3Error;
    if (nvr > MAX_BOOLEANS) {
        logf_(inst, S_ERROR, "%s: at most %d values at once", call_, MAX_BOOLEANS);
        return fmi3Error;
    }
    int32_t flags[MAX_BOOLEANS];
    int status = get_values(inst, OP_GET_BOOLEAN, call_, vr, nvr, flags, sizeof *flags);
    if (status <= S_WARNING)
        for (size_t i = 0; i < nvr; i++) values[i] = flags[i] != 0;
    return (fmi3Status)status;
}
FMI3_EXPORT fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                      const fmi3Boolean values[], size_t nValues) {
    INSTANCE("fmi3SetBoolean");
    if (!scalars(inst, call_, nvr, nValues)) return fmi3Error;
    if (nvr > MAX_BOOLEANS || !require_array(inst, call_, "values", values, nvr)) return fmi3Error;
    int32_t flags[MAX_BOOLEANS];
    for (size_t i = 0; i < nvr; i++) flags[i] = values[i] ? 1 : 0;
    return (fmi3Status)set_values(inst, OP_SET_BOOLEAN, call_, vr, nvr, flags, sizeof *flags);
}
FMI3_EXPORT fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                                     size_t nValues) {
    INSTANCE("fmi3GetString");
    if (!scalars(inst, call_, nvr, nValues)) return fmi3Error;
    return (fmi3Status)get_strings(inst, call_, vr, nvr, values);
}
FMI3_EXPORT fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                     const fmi3String values[], size_t nValues) {
    INSTANCE("fmi3SetString");
    if (!scalars(inst, call_, nvr, nValues)) return fmi3Error;
    return (fmi3Status)set_strings(inst, call_, vr, nvr, values);
}

#define NO_VARIABLES(Type, CType)                                                                              \
    FMI3_EXPORT fmi3Status fmi3Get##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,           \
                                         CType values[], size_t nValues) {                                    \
        (void)vr; (void)values; (void)nValues;                                                                 \
        return no_variables(c, "fmi3Get" #Type, nvr);                                                          \
    }                                                                                                          \
    FMI3_EXPORT fmi3Status fmi3Set##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,           \
                                         const CType values[], size_t nValues) {                              \
        (void)vr; (void)values; (void)nValues;                                                                 \
        return no_variables(c, "fmi3Set" #Type, nvr);                                                          \
    }
NO_VARIABLES(Float32, fmi3Float32)
NO_VARIABLES(Int8, fmi3Int8)
NO_VARIABLES(UInt8, fmi3UInt8)
NO_VARIABLES(Int16, fmi3Int16)
NO_VARIABLES(UInt16, fmi3UInt16)
NO_VARIABLES(Int32, fmi3Int32)
NO_VARIABLES(UInt32, fmi3UInt32)
NO_VARIABLES(Int64, fmi3Int64)
NO_VARIABLES(UInt64, fmi3UInt64)

FMI3_EXPORT fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sizes[],
                                     fmi3Binary values[], size_t nValues) {
    (void)vr; (void)sizes; (void)values; (void)nValues;
    return no_variables(c, "fmi3GetBinary", nvr);
}
FMI3_EXPORT fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[],
                                     const fmi3Binary values[], size_t nValues) {
    (void)vr; (void)sizes; (void)values; (void)nValues;
    return no_variables(c, "fmi3SetBinary", nvr);
}
FMI3_EXPORT fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_variables(c, "fmi3GetClock", nvr);
}
FMI3_EXPORT fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_variables(c, "fmi3SetClock", nvr);
}

/* ------------------------------------------------------------------ step */
FMI3_EXPORT fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint,
                                  fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                                  fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    INSTANCE("fmi3DoStep");
    int status = do_step(inst, call_, currentCommunicationPoint, communicationStepSize,
                         noSetFMUStatePriorToCurrentPoint);
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (earlyReturn) *earlyReturn = false;
    double last_time = currentCommunicationPoint + communicationStepSize;
    int terminated = 0;
    if (status > S_WARNING && status < S_FATAL) query_status(inst, call_, &last_time, &terminated);
    if (terminateSimulation) *terminateSimulation = terminated || status == S_FATAL;
    if (lastSuccessfulTime) *lastSuccessfulTime = status == S_FATAL ? currentCommunicationPoint : last_time;
    return (fmi3Status)status;
}

FMI3_EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterStepMode", "hasEventMode is false: the FMU is in step mode after "
                                               "fmi3ExitInitializationMode");
}
FMI3_EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterEventMode", "hasEventMode is false");
}
FMI3_EXPORT fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterConfigurationMode", "the FMU has no structural parameters");
}
FMI3_EXPORT fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    return unsupported(c, "fmi3ExitConfigurationMode", "the FMU has no structural parameters");
}
FMI3_EXPORT fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    return unsupported(c, "fmi3EvaluateDiscreteStates", "no event mode");
}
FMI3_EXPORT fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                                fmi3Boolean *terminateSimulation,
                                                fmi3Boolean *nominalsOfContinuousStatesChanged,
                                                fmi3Boolean *valuesOfContinuousStatesChanged,
                                                fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return unsupported(c, "fmi3UpdateDiscreteStates", "no event mode");
}
FMI3_EXPORT fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                                const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return unsupported(c, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}
FMI3_EXPORT fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(c, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false");
}
FMI3_EXPORT fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                                size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                                const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
                                                size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(c, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}
FMI3_EXPORT fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n) {
    (void)vr; (void)n;
    return unsupported(c, "fmi3GetNumberOfVariableDependencies", "the dependencies are in modelDescription.xml");
}
FMI3_EXPORT fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                                   size_t elementIndicesOfDependent[],
                                                   fmi3ValueReference independents[],
                                                   size_t elementIndicesOfIndependents[],
                                                   fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return unsupported(c, "fmi3GetVariableDependencies", "the dependencies are in modelDescription.xml");
}
FMI3_EXPORT fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                              fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)intervals; (void)qualifiers;
    return no_variables(c, "fmi3GetIntervalDecimal", nvr);
}
FMI3_EXPORT fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                               fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                               fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)counters; (void)resolutions; (void)qualifiers;
    return no_variables(c, "fmi3GetIntervalFraction", nvr);
}
FMI3_EXPORT fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                           fmi3Float64 shifts[]) {
    (void)vr; (void)shifts;
    return no_variables(c, "fmi3GetShiftDecimal", nvr);
}
FMI3_EXPORT fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                            fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)counters; (void)resolutions;
    return no_variables(c, "fmi3GetShiftFraction", nvr);
}
FMI3_EXPORT fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                              const fmi3Float64 intervals[]) {
    (void)vr; (void)intervals;
    return no_variables(c, "fmi3SetIntervalDecimal", nvr);
}
FMI3_EXPORT fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                               const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)counters; (void)resolutions;
    return no_variables(c, "fmi3SetIntervalFraction", nvr);
}
FMI3_EXPORT fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                           const fmi3Float64 shifts[]) {
    (void)vr; (void)shifts;
    return no_variables(c, "fmi3SetShiftDecimal", nvr);
}
FMI3_EXPORT fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                            const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)counters; (void)resolutions;
    return no_variables(c, "fmi3SetShiftFraction", nvr);
}
FMI3_EXPORT fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference,
                                                  fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return unsupported(c, "fmi3ActivateModelPartition", "not a scheduled-execution FMU");
}

/* Model-exchange functions: exported (masters load every function), never usable here */
#define ME_ONLY "FootProsthesis is a co-simulation FMU (no model exchange)"
FMI3_EXPORT fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterContinuousTimeMode", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(c, "fmi3CompletedIntegratorStep", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
    (void)time;
    return unsupported(c, "fmi3SetTime", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    (void)x; (void)n;
    return unsupported(c, "fmi3SetContinuousStates", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 derivatives[], size_t n) {
    (void)derivatives; (void)n;
    return unsupported(c, "fmi3GetContinuousStateDerivatives", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 eventIndicators[], size_t n) {
    (void)eventIndicators; (void)n;
    return unsupported(c, "fmi3GetEventIndicators", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    (void)x; (void)n;
    return unsupported(c, "fmi3GetContinuousStates", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t n) {
    (void)nominals; (void)n;
    return unsupported(c, "fmi3GetNominalsOfContinuousStates", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    (void)n;
    return unsupported(c, "fmi3GetNumberOfEventIndicators", ME_ONLY);
}
FMI3_EXPORT fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    (void)n;
    return unsupported(c, "fmi3GetNumberOfContinuousStates", ME_ONLY);
}

/* ----------------------------------------------------------------- state */
FMI3_EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    INSTANCE("fmi3GetFMUState");
    return (fmi3Status)get_state(inst, call_, FMUState);
}
FMI3_EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState) {
    INSTANCE("fmi3SetFMUState");
    return (fmi3Status)set_state(inst, call_, FMUState);
}
FMI3_EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    INSTANCE("fmi3FreeFMUState");
    return (fmi3Status)free_state(inst, call_, FMUState);
}
FMI3_EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size) {
    INSTANCE("fmi3SerializedFMUStateSize");
    return (fmi3Status)state_size(inst, call_, FMUState, size);
}
FMI3_EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                             size_t size) {
    INSTANCE("fmi3SerializeFMUState");
    return (fmi3Status)serialize_state(inst, call_, FMUState, serializedState, size);
}
FMI3_EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                               fmi3FMUState *FMUState) {
    INSTANCE("fmi3DeserializeFMUState");
    return (fmi3Status)deserialize_state(inst, call_, serializedState, size, FMUState);
}
