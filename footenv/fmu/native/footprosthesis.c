/* FootProsthesis.fmu: the native FMI 2.0 co-simulation library.
 *
 * The foot model itself is footenv's Python code, packed in the FMU's resources
 * folder. fmi2Instantiate starts it as a worker process (the Python interpreter
 * recorded when the FMU was built, or $FOOTENV_FMU_PYTHON) connected by a socket
 * pair; every FMI call is one request and one reply on it (link.h, and the frames
 * and op codes of wire.h, generated from footenv/fmu/wire.py). So no Python runs
 * in the master's process: no libpython to preload, no interpreter to find its
 * home, nothing left to finalise at exit, and a crash of the worker costs this
 * instance only (fmi2Fatal), never the master. A worker that does not answer within
 * the parameter worker_timeout (hung, stopped) is killed: fmi2Fatal too, never a hang.
 *
 * Built by footenv.fmu.build with the definitions of footprosthesis_config.h
 * (FOOT_GUID, FOOT_PYTHON, FOOT_WORKER_SCRIPT).
 */
#include "link.h"
#include "fmi2.h"

#define INSTANCE(call)                 \
    Instance *inst = (Instance *)c;    \
    if (!inst) return fmi2Error;       \
    const char *call_ = call;          \
    (void)call_

static void deliver2(const Instance *inst, int status, const char *category, const char *message) {
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->callback;
    logger(inst->environment, inst->name, (fmi2Status)status, category, "%s", message);
}

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_EXPORT const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[]) {
    INSTANCE("fmi2SetDebugLogging");
    return (fmi2Status)set_debug_logging(inst, call_, loggingOn != fmi2False, nCategories, categories);
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                          fmi2Boolean loggingOn) {
    (void)visible;
    Instance *inst = new_instance(instanceName, deliver2, functions ? (void *)functions->logger : NULL,
                                  functions ? functions->componentEnvironment : NULL, loggingOn != fmi2False);
    if (!inst) return NULL;
    if (fmuType != fmi2CoSimulation) {
        logf_(inst, S_ERROR, "fmi2Instantiate: fmuType %d: FootProsthesis is a co-simulation FMU only "
              "(fmi2CoSimulation = 1)", (int)fmuType);
        free_instance(inst);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, FOOT_GUID) != 0) {
        logf_(inst, S_ERROR, "fmi2Instantiate: GUID %s is not this FMU's %s (modelDescription.xml and "
              "binary from different builds?)", fmuGUID ? fmuGUID : "(null)", FOOT_GUID);
        free_instance(inst);
        return NULL;
    }
    const char *why = NULL;
    char *resources = uri_to_path(fmuResourceLocation, &why);
    if (!resources) {
        logf_(inst, S_ERROR, "fmi2Instantiate: fmuResourceLocation '%s' is not a local file URI "
              "(file:///path, file:/path or file://localhost/path): %s",
              fmuResourceLocation ? fmuResourceLocation : "(null)", why);
        free_instance(inst);
        return NULL;
    }
    int started = start_worker(inst, resources, "fmi2");
    free(resources);
    if (!started) {
        free_instance(inst);
        return NULL;
    }
    return inst;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) { quit_and_free((Instance *)c); }

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INSTANCE("fmi2SetupExperiment");
    begin(inst, OP_SETUP);
    put_i32(&inst->out, toleranceDefined);
    put_f64(&inst->out, tolerance);
    put_f64(&inst->out, startTime);
    put_i32(&inst->out, stopTimeDefined);
    put_f64(&inst->out, stopTime);
    return (fmi2Status)transact(inst, call_);
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    INSTANCE("fmi2EnterInitializationMode");
    return (fmi2Status)simple_call(inst, OP_ENTER_INIT, call_);
}
FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    INSTANCE("fmi2ExitInitializationMode");
    return (fmi2Status)simple_call(inst, OP_EXIT_INIT, call_);
}
FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    INSTANCE("fmi2Terminate");
    return (fmi2Status)simple_call(inst, OP_TERMINATE, call_);
}
FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    INSTANCE("fmi2Reset");
    return (fmi2Status)reset(inst, call_);
}

/* ------------------------------------------------------------- variables */
FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    INSTANCE("fmi2GetReal");
    return (fmi2Status)get_values(inst, OP_GET_REAL, call_, vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Integer value[]) {
    INSTANCE("fmi2GetInteger");
    return (fmi2Status)get_values(inst, OP_GET_INTEGER, call_, vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Boolean value[]) {
    INSTANCE("fmi2GetBoolean");
    return (fmi2Status)get_values(inst, OP_GET_BOOLEAN, call_, vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String value[]) {
    INSTANCE("fmi2GetString");
    return (fmi2Status)get_strings(inst, call_, vr, nvr, value);
}
FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    INSTANCE("fmi2SetReal");
    return (fmi2Status)set_values(inst, OP_SET_REAL, call_, vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[]) {
    INSTANCE("fmi2SetInteger");
    return (fmi2Status)set_values(inst, OP_SET_INTEGER, call_, vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[]) {
    INSTANCE("fmi2SetBoolean");
    return (fmi2Status)set_values(inst, OP_SET_BOOLEAN, call_, vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[]) {
    INSTANCE("fmi2SetString");
    return (fmi2Status)set_strings(inst, call_, vr, nvr, value);
}

/* ------------------------------------------------------------------ step */
FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    INSTANCE("fmi2DoStep");
    return (fmi2Status)do_step(inst, call_, currentCommunicationPoint, communicationStepSize,
                               noSetFMUStatePriorToCurrentPoint);
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    INSTANCE("fmi2CancelStep");
    logf_(inst, S_ERROR, "fmi2CancelStep: fmi2DoStep never returns fmi2Pending here (canRunAsynchronuously "
          "is false), so there is no step to cancel");
    return fmi2Error;
}

static fmi2Status no_status(Instance *inst, const char *call, int kind) {
    logf_(inst, S_DISCARD, "%s: status kind %d is not available (fmi2DoStep never returns fmi2Pending; "
          "fmi2GetRealStatus gives fmi2LastSuccessfulTime, fmi2GetBooleanStatus gives fmi2Terminated)", call, kind);
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    INSTANCE("fmi2GetStatus");
    (void)value;
    return no_status(inst, call_, (int)s);
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    INSTANCE("fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || !value) return no_status(inst, call_, (int)s);
    int terminated = 0;
    return (fmi2Status)query_status(inst, call_, value, &terminated);
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    INSTANCE("fmi2GetIntegerStatus");
    (void)value;
    return no_status(inst, call_, (int)s);
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    INSTANCE("fmi2GetBooleanStatus");
    if (s != fmi2Terminated || !value) return no_status(inst, call_, (int)s);
    double last_time = 0.0;
    int terminated = 0;
    int status = query_status(inst, call_, &last_time, &terminated);
    if (status <= S_WARNING) *value = terminated ? fmi2True : fmi2False;
    return (fmi2Status)status;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    INSTANCE("fmi2GetStringStatus");
    (void)value;
    return no_status(inst, call_, (int)s);
}

static fmi2Status unsupported(fmi2Component c, const char *call, const char *capability) {
    INSTANCE(call);
    logf_(inst, S_ERROR, "%s: not supported (%s is false in modelDescription.xml)", call, capability);
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs");
}
FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder > 0");
}
FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                                    size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                                    size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative");
}

/* ----------------------------------------------------------------- state */
FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    INSTANCE("fmi2GetFMUstate");
    return (fmi2Status)get_state(inst, call_, FMUstate);
}
FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    INSTANCE("fmi2SetFMUstate");
    return (fmi2Status)set_state(inst, call_, FMUstate);
}
FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    INSTANCE("fmi2FreeFMUstate");
    return (fmi2Status)free_state(inst, call_, FMUstate);
}
FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    INSTANCE("fmi2SerializedFMUstateSize");
    return (fmi2Status)state_size(inst, call_, FMUstate, size);
}
FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                             size_t size) {
    INSTANCE("fmi2SerializeFMUstate");
    return (fmi2Status)serialize_state(inst, call_, FMUstate, serializedState, size);
}
FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                               fmi2FMUstate *FMUstate) {
    INSTANCE("fmi2DeSerializeFMUstate");
    return (fmi2Status)deserialize_state(inst, call_, serializedState, size, FMUstate);
}
