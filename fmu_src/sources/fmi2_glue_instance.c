/* fmi2_glue_instance.c: instance lifecycle (instantiate, setup, initialization, terminate,
 * reset, free); logging and the call-sequence check are in fmi2_glue_log.c. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2_glue.h"

/* ---------------------------------------------------------- lifecycle ----- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    static const struct { const char *name; unsigned int mask; } known[] = {
        {"logEvents", LOG_EVENTS}, {"logStatusWarning", LOG_WARNING},
        {"logStatusError", LOG_ERROR}, {"logAll", LOG_ALL},
    };
    unsigned int mask = 0;
    size_t i, k;
    ENTER(fmi2SetDebugLogging);
    if (nCategories > 0 && !categories)
        return glue_fail(inst, __func__, "categories is NULL (nCategories = %zu)", nCategories);
    for (i = 0; i < nCategories; i++) {
        const char *cat = categories[i];
        if (!cat) return glue_fail(inst, __func__, "category %zu is NULL", i);
        for (k = 0; k < sizeof known / sizeof known[0] && strcmp(cat, known[k].name) != 0; k++) {}
        if (k == sizeof known / sizeof known[0])
            return glue_fail(inst, __func__, "unknown log category \"%s\" (known: logEvents, "
                             "logStatusWarning, logStatusError, logAll)", cat);
        mask |= known[k].mask;
    }
    inst->logging_on = loggingOn != fmi2False;
    inst->log_mask = !inst->logging_on ? 0u : (nCategories == 0 ? (unsigned int)LOG_ALL : mask);
    return fmi2OK;
}

static void free_parts(const fmi2CallbackFunctions *cb, Instance *inst)
{
    if (inst->lookup) cb->freeMemory(inst->lookup);
    if (inst->name) cb->freeMemory(inst->name);
    if (inst->data) cb->freeMemory(inst->data);
    if (inst->scratch) cb->freeMemory(inst->scratch);
    cb->freeMemory(inst);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance tmp, *inst;
    const ModelInterface *m = aspifmu_model();
    const char *problem;
    char buf[256];
    size_t name_len;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error,
                              "logStatusError", "fmi2Instantiate: allocateMemory and freeMemory callbacks are required");
        return NULL;
    }
    /* a temporary instance on the stack, only for logging before allocation */
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    tmp.name = (char *)(instanceName ? instanceName : "");
    tmp.log_mask = LOG_ALL;
    if (!instanceName || instanceName[0] == '\0') {
        glue_fail(&tmp, __func__, "instanceName must be a non-empty string");
        return NULL;
    }
    if (!m) {
        glue_fail(&tmp, __func__, "the binary defines no model");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        glue_fail(&tmp, __func__, "%s supports only fmi2CoSimulation (fmuType = %d)", m->identifier, (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, m->guid) != 0) {
        glue_fail(&tmp, __func__, "GUID mismatch: got \"%s\", this binary is %s with GUID \"%s\"",
                  fmuGUID ? fmuGUID : "(NULL)", m->identifier, m->guid);
        return NULL;
    }
    problem = m->data_size == 0 || !m->reset || !m->initialize || !m->do_step || !m->validate_state
                  ? "incomplete model interface"
                  : glue_check_table(m, buf, sizeof buf);
    if (problem) {
        glue_fail(&tmp, __func__, "invalid model table: %s", problem);
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (!inst) {
        glue_fail(&tmp, __func__, "out of memory");
        return NULL;
    }
    memset(inst, 0, sizeof *inst);
    inst->cb = *functions;
    inst->model = m;
    name_len = strlen(instanceName);
    inst->name = (char *)functions->allocateMemory(name_len + 1, 1);
    inst->data = functions->allocateMemory(1, m->data_size);
    inst->scratch = functions->allocateMemory(1, m->data_size);
    inst->lookup = (Lookup *)functions->allocateMemory(1, sizeof(Lookup));
    if (!inst->name || !inst->data || !inst->scratch || !inst->lookup) {
        free_parts(functions, inst);
        glue_fail(&tmp, __func__, "out of memory");
        return NULL;
    }
    memcpy(inst->name, instanceName, name_len + 1);
    inst->magic = INSTANCE_MAGIC;
    inst->logging_on = loggingOn != fmi2False;
    inst->log_mask = inst->logging_on ? (unsigned int)LOG_ALL : 0u;
    inst->g.state = ST_INSTANTIATED;
    glue_build_index(inst);
    glue_write_start_values(inst);
    glue_log(inst, fmi2OK, LOG_EVENTS, "%s: %s instantiated", __func__, m->identifier);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = glue_instance(c);
    fmi2CallbackFunctions cb;
    if (!inst) return;
    cb = inst->cb;
    glue_free_states(inst);
    inst->magic = 0;
    free_parts(&cb, inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER(fmi2SetupExperiment);
    (void)toleranceDefined;
    (void)tolerance;
    if (!isfinite(startTime)) return glue_fail(inst, __func__, "startTime = %g is not finite", startTime);
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return glue_fail(inst, __func__, "stopTime = %g must be finite and >= startTime = %g", stopTime, startTime);
    inst->g.start_time = startTime;
    inst->g.time = startTime;
    inst->g.last_successful = startTime;
    inst->g.stop_defined = stopTimeDefined != fmi2False;
    inst->g.stop_time = inst->g.stop_defined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ENTER(fmi2EnterInitializationMode);
    inst->g.state = ST_INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    const ModelInterface *m;
    const ModelVariable *bad;
    ENTER(fmi2ExitInitializationMode);
    m = inst->model;
    memcpy(inst->scratch, inst->data, m->data_size);
    inst->msg[0] = '\0';
    if (m->initialize(inst->data, inst->g.start_time, inst->msg, sizeof inst->msg) == MODEL_ERROR) {
        memcpy(inst->data, inst->scratch, m->data_size);
        return glue_fail(inst, __func__, "%s", inst->msg[0] ? inst->msg : "initialization failed");
    }
    bad = glue_nonfinite_output(inst, inst->data);
    if (bad) {
        double value = *glue_real_at(inst->data, bad);
        memcpy(inst->data, inst->scratch, m->data_size);
        return glue_fail(inst, __func__, "output %s (vr %u) would be %g after initialization "
                         "(check the start values of the inputs and parameters)", bad->name, bad->vr, value);
    }
    inst->g.time = inst->g.start_time;
    inst->g.last_successful = inst->g.start_time;
    inst->g.last_step_status = fmi2OK;
    inst->g.initialized = 1;
    inst->g.state = ST_STEP_COMPLETE;
    glue_log(inst, fmi2OK, LOG_EVENTS, "%s: initialized at t = %.17g", __func__, inst->g.time);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ENTER(fmi2Terminate);
    inst->g.state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    ENTER(fmi2Reset);
    memset(&inst->g, 0, sizeof inst->g);
    inst->g.state = ST_INSTANTIATED;
    glue_write_start_values(inst);
    return fmi2OK;
}
