/* fmi3_glue_instance.c: FMI 3.0 instantiation over the FMI 2.0 glue, the logger adapter,
 * the lifecycle functions and fmi3DoStep (fmi3_glue.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_glue.h"

/* FMI 2.0 function names in the FMI 2.0 glue's messages -> their FMI 3.0 counterparts;
 * a name not listed changes its prefix only (fmi2DoStep -> fmi3DoStep). */
static const char *const RENAMES[][2] = {
    {"fmi2Instantiate", "fmi3InstantiateCoSimulation"},
    {"fmi2SetupExperiment", "fmi3EnterInitializationMode"},
    {"fmi2GetReal", "fmi3GetFloat64"},
    {"fmi2SetReal", "fmi3SetFloat64"},
    {"fmi2GetInteger", "fmi3GetInt32"},
    {"fmi2SetInteger", "fmi3SetInt32"},
    {"fmi2GetFMUstate", "fmi3GetFMUState"},
    {"fmi2SetFMUstate", "fmi3SetFMUState"},
    {"fmi2FreeFMUstate", "fmi3FreeFMUState"},
    {"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"},
    {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"},
    {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
};

/* The FMI 2.0 glue's logger: the message with its leading function name renamed goes to
 * the FMI 3.0 logMessage callback. */
static void log_adapter(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                        fmi2String category, fmi2String message, ...)
{
    const Fmi3Instance *w = (const Fmi3Instance *)env;
    char text[1100], out[1200];
    const char *rest = text;
    const char *name = NULL;
    size_t i, len;
    va_list ap;
    (void)instanceName;
    if (!w || !w->log) return;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    for (i = 0; i < sizeof RENAMES / sizeof RENAMES[0] && !name; i++) {
        len = strlen(RENAMES[i][0]);
        if (strncmp(text, RENAMES[i][0], len) == 0 && (text[len] == ':' || text[len] == ' ')) {
            name = RENAMES[i][1];
            rest = text + len;
        }
    }
    if (name) {
        snprintf(out, sizeof out, "%s%s", name, rest);
    } else {
        snprintf(out, sizeof out, "%s", text);
        if (strncmp(out, "fmi2", 4) == 0) out[3] = '3';
    }
    w->log(w->env, (fmi3Status)status, category, out);
}

static void free_wrapper(Fmi3Instance *w)
{
    w->magic = 0;
    free(w->map.element_vr);
    free(w);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    fmi2CallbackFunctions cb;
    Fmi3Instance *w;
    const char *problem;
    char buf[256];
    (void)earlyReturnAllowed;  /* steps never return early */
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;  /* providesIntermediateUpdate="false" */
    w = (Fmi3Instance *)calloc(1, sizeof *w);
    if (!w) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "fmi3InstantiateCoSimulation: out of memory");
        return NULL;
    }
    w->env = instanceEnvironment;
    w->log = logMessage;
    cb.logger = log_adapter;
    cb.allocateMemory = calloc;
    cb.freeMemory = free;
    cb.stepFinished = NULL;
    cb.componentEnvironment = w;
    w->inner = (Instance *)fmi2Instantiate(instanceName, fmi2CoSimulation, instantiationToken, resourcePath,
                                           &cb, visible ? fmi2True : fmi2False, loggingOn ? fmi2True : fmi2False);
    if (!w->inner) {
        free_wrapper(w);
        return NULL;
    }
    problem = eventModeUsed ? "eventModeUsed = true, but this FMU has no event mode (hasEventMode=\"false\")"
                            : fmi3_build_map(w, buf, sizeof buf);
    if (problem) {
        glue_fail(w->inner, "fmi3InstantiateCoSimulation", "%s", problem);
        fmi2FreeInstance(w->inner);
        free_wrapper(w);
        return NULL;
    }
    w->magic = FMI3_MAGIC;
    return w;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Fmi3Instance *w = fmi3_instance(instance);
    if (!w) return;
    fmi2FreeInstance(w->inner);
    free_wrapper(w);
}

const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    ENTER3;
    return (fmi3Status)fmi2SetDebugLogging(w->inner, loggingOn ? fmi2True : fmi2False, nCategories, categories);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    fmi2Status s;
    ENTER3;
    s = fmi2SetupExperiment(w->inner, toleranceDefined ? fmi2True : fmi2False, tolerance, startTime,
                            stopTimeDefined ? fmi2True : fmi2False, stopTime);
    if (s > fmi2Warning) return (fmi3Status)s;
    return (fmi3Status)fmi2EnterInitializationMode(w->inner);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    ENTER3;
    return (fmi3Status)fmi2ExitInitializationMode(w->inner);
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    ENTER3;
    return (fmi3Status)fmi2Terminate(w->inner);
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    ENTER3;
    return (fmi3Status)fmi2Reset(w->inner);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    fmi2Status s;
    ENTER3;
    s = fmi2DoStep(w->inner, currentCommunicationPoint, communicationStepSize,
                   noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = s > fmi2Discard ? fmi3True : fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = w->inner->g.last_successful;
    return (fmi3Status)s;
}
