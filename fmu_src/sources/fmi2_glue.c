/* fmi2_glue.c: the FMI 2.0 co-simulation interface, written once for every model of
 * this project. It knows nothing of hysteresis: it drives one model through the
 * interface of model.h (a POD data struct, a variable table, reset/initialize/do_step).
 *
 * Design (also documented in each FMU's documentation/index.html):
 * - State machine Instantiated -> InitializationMode -> StepComplete -> Terminated, plus
 *   Error. Every function checks the states it may be called in; a call in any other
 *   state logs "<function>: illegal call sequence ..." and returns fmi2Error.
 * - Every fmi2Error puts the instance into the Error state, as the standard prescribes
 *   ("the simulation cannot be continued with this instance"). The model data are never
 *   left half-changed: a failing set changes nothing, a failing step or initialization
 *   restores the data as before the call. From Error the instance can be recovered with
 *   fmi2SetFMUstate (state saved earlier) or fmi2Reset; fmi2Get* still work for diagnosis.
 * - Error messages are always passed to the logger (category logStatusError), whatever
 *   fmi2SetDebugLogging says; warnings and events only when their category is enabled.
 * - All memory (instance, model data, a scratch copy used for rollback, FMU states) comes
 *   from the environment's allocateMemory/freeMemory. Nothing is allocated after
 *   fmi2Instantiate except the objects of fmi2GetFMUstate/fmi2DeSerializeFMUstate.
 *   No global or static mutable state: instances are independent, also across threads.
 * - Outputs are computed only by the model's initialize (at fmi2ExitInitializationMode;
 *   in InitializationMode fmi2Get* evaluates it on the scratch copy) and do_step, so no
 *   output depends directly on an input set at the same communication point.
 * - FMU states are tracked per instance in a linked list, so a freed, foreign or bogus
 *   state pointer is recognised and refused instead of being dereferenced.
 * - Serialized FMU state (all integers little-endian):
 *       0  8 bytes  magic "ASPIFMUS"
 *       8  u32      blob format version (GLUE_BLOB_VERSION)
 *      12  u32      model state_version
 *      16  u64      FNV-1a 64 of modelIdentifier "\0" GUID
 *      24  u64      payload size P (= 48 + model data_size)
 *      32  P bytes  payload: glue part (machine state, last step status, time,
 *                   last successful time, start time, stop time, stop time defined),
 *                   then the model data struct as raw bytes
 *    32+P  u64      FNV-1a 64 over bytes [0, 32+P)
 *   Any size mismatch, wrong magic/version/model, or checksum mismatch is refused. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

/* ---------------------------------------------------------------- instance ----- */

typedef enum {
    ST_INSTANTIATED = 1u << 0,
    ST_INIT_MODE = 1u << 1,
    ST_STEP_COMPLETE = 1u << 2,
    ST_TERMINATED = 1u << 3,
    ST_ERROR = 1u << 4
} MachineState;

#define ST_ANY (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR)
#define ST_GET (ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR)
#define ST_SET (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE)
#define ST_STATUS (ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR)

enum { LOG_EVENTS = 1u << 0, LOG_WARNING = 1u << 1, LOG_ERROR = 1u << 2 };
#define LOG_ALL (LOG_EVENTS | LOG_WARNING | LOG_ERROR)

#define INSTANCE_MAGIC 0x41535049464d5549ULL /* "ASPIFMUI" */
#define STATE_MAGIC 0x41535049464d5553ULL    /* "ASPIFMUS" */
#define GLUE_BLOB_VERSION 1u
#define BLOB_HEADER 32u
#define BLOB_GLUE_PART 48u
#define BLOB_TRAILER 8u
#define MSG_SIZE 512
#define MAX_VR 1024   /* value references of each type must be below this */
#define MAX_IO 64     /* Real inputs, and Real outputs, per model at most */

/* Part of the instance that an FMU state saves and restores. */
typedef struct {
    unsigned int state;      /* MachineState */
    int last_step_status;    /* fmi2Status of the last fmi2DoStep */
    double time;             /* current communication point */
    double last_successful;  /* fmi2LastSuccessfulTime */
    double start_time, stop_time;
    int stop_defined;
} GlueState;

typedef struct FmuStateObj {
    uint64_t magic;
    const void *owner;
    struct FmuStateObj *next;
    GlueState glue;
    unsigned char data[]; /* model data_size bytes, copied with memcpy only */
} FmuStateObj;

/* Lookup built once at instantiation, so that get/set and the per-step input and
 * output checks cost O(1) per variable instead of a scan of the whole table. */
typedef struct {
    short index[3][MAX_VR];       /* 1 + table position of (type, vr); 0 = no such variable */
    unsigned short real_inputs[MAX_IO], real_outputs[MAX_IO];
    size_t n_real_inputs, n_real_outputs;
} Lookup;

typedef struct {
    fmi2CallbackFunctions cb;     /* copy of the environment's callbacks */
    const ModelInterface *model;
    uint64_t magic;               /* INSTANCE_MAGIC while alive (not at offset 0) */
    char *name;
    int logging_on;
    unsigned int log_mask;
    GlueState g;
    void *data;                   /* model data */
    void *scratch;                /* copy for rollback and init-mode evaluation */
    FmuStateObj *states;          /* FMU states owned by this instance */
    char msg[MSG_SIZE];           /* model messages */
    Lookup *lookup;               /* own allocation: keeps the instance small (see fmi2FreeInstance) */
} Instance;

static const char *state_name(unsigned int s)
{
    switch (s) {
    case ST_INSTANTIATED: return "Instantiated";
    case ST_INIT_MODE: return "InitializationMode";
    case ST_STEP_COMPLETE: return "StepComplete";
    case ST_TERMINATED: return "Terminated";
    case ST_ERROR: return "Error";
    default: return "unknown";
    }
}

/* ----------------------------------------------------------------- logging ----- */

static const char *category_name(unsigned int cat)
{
    return cat == LOG_ERROR ? "logStatusError" : (cat == LOG_WARNING ? "logStatusWarning" : "logEvents");
}

static void vlog_msg(const Instance *inst, fmi2Status status, unsigned int cat, const char *fmt, va_list ap)
{
    char text[1024], escaped[2048];
    size_t i, j = 0;
    if (!inst->cb.logger) return;
    if (cat != LOG_ERROR && !(inst->log_mask & cat)) return;
    vsnprintf(text, sizeof text, fmt, ap);
    /* the logger treats the message as a printf format: escape '%' */
    for (i = 0; text[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category_name(cat), escaped);
}

static void log_msg(const Instance *inst, fmi2Status status, unsigned int cat, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog_msg(inst, status, cat, fmt, ap);
    va_end(ap);
}

/* Logs "<fn>: <message>" as an error, enters the Error state, returns fmi2Error. */
static fmi2Status fail(Instance *inst, const char *fn, const char *fmt, ...)
{
    char text[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log_msg(inst, fmi2Error, LOG_ERROR, "%s: %s", fn, text);
    inst->g.state = ST_ERROR;
    return fmi2Error;
}

static void describe_states(unsigned int mask, char *out, size_t n)
{
    unsigned int s;
    size_t len = 0;
    out[0] = '\0';
    for (s = ST_INSTANTIATED; s <= ST_ERROR; s <<= 1) {
        if (!(mask & s)) continue;
        len += (size_t)snprintf(out + len, len < n ? n - len : 0, "%s%s", len ? ", " : "", state_name(s));
        if (len >= n) return;
    }
}

/* Returns the instance when c is a live instance, else NULL (nothing can be logged). */
static Instance *as_instance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!inst || inst->magic != INSTANCE_MAGIC) return NULL;
    return inst;
}

/* Checks that the call is allowed in the current state. */
static int allowed(Instance *inst, const char *fn, unsigned int mask)
{
    char states[128];
    if (inst->g.state & mask) return 1;
    describe_states(mask, states, sizeof states);
    fail(inst, fn, "illegal call sequence (called in state %s; allowed in: %s)",
         state_name(inst->g.state), states);
    return 0;
}

#define ENTER(fn, mask)                                  \
    Instance *inst = as_instance(c);                     \
    if (!inst) return fmi2Error;                         \
    if (!allowed(inst, fn, mask)) return fmi2Error

/* --------------------------------------------------------------- variables ----- */

static const char *type_name(ModelVarType t)
{
    return t == MV_REAL ? "Real" : (t == MV_INTEGER ? "Integer" : "Boolean");
}

static const ModelVariable *find_var(const Instance *inst, ModelVarType type, fmi2ValueReference vr)
{
    int k;
    if (vr >= MAX_VR) return NULL;
    k = inst->lookup->index[type][vr];
    return k ? &inst->model->variables[k - 1] : NULL;
}

/* Fills the lookup of the instance from the (already checked) table. */
static void build_index(Instance *inst)
{
    const ModelInterface *m = inst->model;
    Lookup *lk = inst->lookup;
    size_t i;
    memset(lk, 0, sizeof *lk);
    for (i = 0; i < m->n_variables; i++) {
        const ModelVariable *v = &m->variables[i];
        lk->index[v->type][v->vr] = (short)(i + 1);
        if (v->type == MV_REAL && v->causality == MV_INPUT)
            lk->real_inputs[lk->n_real_inputs++] = (unsigned short)i;
        if (v->type == MV_REAL && v->causality == MV_OUTPUT)
            lk->real_outputs[lk->n_real_outputs++] = (unsigned short)i;
    }
}

static double *real_at(void *data, const ModelVariable *v) { return (double *)((char *)data + v->offset); }
static int *int_at(void *data, const ModelVariable *v) { return (int *)((char *)data + v->offset); }

/* The first Real output of data that is not finite, or NULL: no call ever hands out a
 * NaN or an infinity as an output (a step or initialization that would is refused). */
static const ModelVariable *nonfinite_output(const Instance *inst, void *data)
{
    size_t i;
    for (i = 0; i < inst->lookup->n_real_outputs; i++) {
        const ModelVariable *v = &inst->model->variables[inst->lookup->real_outputs[i]];
        if (!isfinite(*real_at(data, v))) return v;
    }
    return NULL;
}

static void write_start_values(Instance *inst)
{
    const ModelInterface *m = inst->model;
    size_t i;
    memset(inst->data, 0, m->data_size);
    for (i = 0; i < m->n_variables; i++) {
        const ModelVariable *v = &m->variables[i];
        if (v->type == MV_REAL) *real_at(inst->data, v) = v->start;
        else if (v->type == MV_INTEGER) *int_at(inst->data, v) = (int)v->start;
        else *int_at(inst->data, v) = v->start != 0.0;
    }
    m->reset(inst->data);
}

/* Checks the model's table once at instantiation: offsets inside the data, unique
 * (type, vr) and names. Returns NULL or a description of the first problem. */
static const char *check_table(const ModelInterface *m, char *buf, size_t n)
{
    size_t i, j, n_in = 0, n_out = 0;
    if (!m->variables || m->n_variables == 0) return "the model has no variables";
    if (m->n_variables > 30000) return "more than 30000 variables";
    for (i = 0; i < m->n_variables; i++) {
        const ModelVariable *v = &m->variables[i];
        size_t size = v->type == MV_REAL ? sizeof(double) : sizeof(int);
        if ((unsigned)v->type > MV_BOOLEAN || v->vr >= MAX_VR) {
            snprintf(buf, n, "variable %s: unknown type or value reference >= %d", v->name ? v->name : "?", MAX_VR);
            return buf;
        }
        if (v->type == MV_REAL && v->causality == MV_INPUT) ++n_in;
        if (v->type == MV_REAL && v->causality == MV_OUTPUT) ++n_out;
        if (n_in > MAX_IO || n_out > MAX_IO) {
            snprintf(buf, n, "more than %d Real inputs or outputs", MAX_IO);
            return buf;
        }
        if (!v->name || v->offset + size > m->data_size) {
            snprintf(buf, n, "variable %zu: no name or offset outside the model data", i);
            return buf;
        }
        for (j = 0; j < i; j++) {
            const ModelVariable *w = &m->variables[j];
            if ((w->type == v->type && w->vr == v->vr) || strcmp(w->name, v->name) == 0) {
                snprintf(buf, n, "variables %s and %s share a name or a %s value reference",
                         w->name, v->name, type_name(v->type));
                return buf;
            }
        }
    }
    return NULL;
}

/* The data a get of these variables reads: in InitializationMode, when an output or
 * local is requested, the model's initialize evaluates them on the scratch copy, so that
 * calculated initial values are available. */
static const void *data_for_get(Instance *inst, const char *fn, ModelVarType type,
                                const fmi2ValueReference vr[], size_t nvr, int *ok)
{
    size_t i;
    int calculated = 0;
    *ok = 1;
    if (inst->g.state != ST_INIT_MODE) return inst->data;
    for (i = 0; i < nvr; i++) {
        const ModelVariable *v = find_var(inst, type, vr[i]);
        if (v->causality == MV_OUTPUT || v->causality == MV_LOCAL) calculated = 1;
    }
    if (!calculated) return inst->data;
    memcpy(inst->scratch, inst->data, inst->model->data_size);
    inst->msg[0] = '\0';
    if (inst->model->initialize(inst->scratch, inst->g.start_time, inst->msg, sizeof inst->msg) == MODEL_ERROR) {
        fail(inst, fn, "cannot compute initial values: %s", inst->msg);
        *ok = 0;
    } else {
        const ModelVariable *bad = nonfinite_output(inst, inst->scratch);
        if (bad) {
            fail(inst, fn, "cannot compute initial values: output %s (vr %u) would be %g "
                 "(check the start values of the inputs and parameters)", bad->name, bad->vr,
                 *real_at(inst->scratch, bad));
            *ok = 0;
        }
    }
    return inst->scratch;
}

static fmi2Status get_values(fmi2Component c, const char *fn, ModelVarType type,
                             const fmi2ValueReference vr[], size_t nvr, void *value)
{
    const void *data;
    size_t i;
    int ok;
    ENTER(fn, ST_GET);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, fn, "vr or value array is NULL (nvr = %zu)", nvr);
    for (i = 0; i < nvr; i++)
        if (!find_var(inst, type, vr[i]))
            return fail(inst, fn, "unknown value reference %u (no %s variable has it)", vr[i], type_name(type));
    data = data_for_get(inst, fn, type, vr, nvr, &ok);
    if (!ok) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        const ModelVariable *v = find_var(inst, type, vr[i]);
        if (type == MV_REAL) ((fmi2Real *)value)[i] = *real_at((void *)data, v);
        else if (type == MV_INTEGER) ((fmi2Integer *)value)[i] = *int_at((void *)data, v);
        else ((fmi2Boolean *)value)[i] = *int_at((void *)data, v) ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

static fmi2Status set_values(fmi2Component c, const char *fn, ModelVarType type,
                             const fmi2ValueReference vr[], size_t nvr, const void *value)
{
    size_t i;
    ENTER(fn, ST_SET);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, fn, "vr or value array is NULL (nvr = %zu)", nvr);
    /* check everything first, so that a refused call changes nothing */
    for (i = 0; i < nvr; i++) {
        const ModelVariable *v = find_var(inst, type, vr[i]);
        if (!v) return fail(inst, fn, "unknown value reference %u (no %s variable has it)", vr[i], type_name(type));
        if (v->causality == MV_OUTPUT || v->causality == MV_LOCAL)
            return fail(inst, fn, "variable %s (vr %u) is %s and cannot be set", v->name, v->vr,
                        v->causality == MV_OUTPUT ? "an output" : "a local variable");
        if (v->causality == MV_PARAMETER && v->variability == MV_FIXED && inst->g.state == ST_STEP_COMPLETE)
            return fail(inst, fn, "variable %s (vr %u) is a fixed parameter and cannot be set after initialization",
                        v->name, v->vr);
    }
    for (i = 0; i < nvr; i++) {
        const ModelVariable *v = find_var(inst, type, vr[i]);
        if (type == MV_REAL) *real_at(inst->data, v) = ((const fmi2Real *)value)[i];
        else if (type == MV_INTEGER) *int_at(inst->data, v) = ((const fmi2Integer *)value)[i];
        else *int_at(inst->data, v) = ((const fmi2Boolean *)value)[i] != fmi2False;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------ common API ----- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    unsigned int mask = 0;
    size_t i;
    ENTER("fmi2SetDebugLogging", ST_ANY);
    if (nCategories > 0 && !categories)
        return fail(inst, "fmi2SetDebugLogging", "categories is NULL (nCategories = %zu)", nCategories);
    for (i = 0; i < nCategories; i++) {
        const char *cat = categories[i];
        if (!cat) return fail(inst, "fmi2SetDebugLogging", "category %zu is NULL", i);
        if (strcmp(cat, "logAll") == 0) mask |= LOG_ALL;
        else if (strcmp(cat, "logEvents") == 0) mask |= LOG_EVENTS;
        else if (strcmp(cat, "logStatusWarning") == 0) mask |= LOG_WARNING;
        else if (strcmp(cat, "logStatusError") == 0) mask |= LOG_ERROR;
        else
            return fail(inst, "fmi2SetDebugLogging",
                        "unknown log category \"%s\" (known: logEvents, logStatusWarning, logStatusError, logAll)", cat);
    }
    inst->logging_on = loggingOn != fmi2False;
    inst->log_mask = !inst->logging_on ? 0u : (nCategories == 0 ? (unsigned int)LOG_ALL : mask);
    return fmi2OK;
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
        fail(&tmp, "fmi2Instantiate", "instanceName must be a non-empty string");
        return NULL;
    }
    if (!m) {
        fail(&tmp, "fmi2Instantiate", "the binary defines no model");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fail(&tmp, "fmi2Instantiate", "%s supports only fmi2CoSimulation (fmuType = %d)", m->identifier, (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, m->guid) != 0) {
        fail(&tmp, "fmi2Instantiate", "GUID mismatch: got \"%s\", this binary is %s with GUID \"%s\"",
             fmuGUID ? fmuGUID : "(NULL)", m->identifier, m->guid);
        return NULL;
    }
    problem = m->data_size == 0 || !m->reset || !m->initialize || !m->do_step
                  ? "incomplete model interface"
                  : check_table(m, buf, sizeof buf);
    if (problem) {
        fail(&tmp, "fmi2Instantiate", "invalid model table: %s", problem);
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (!inst) {
        fail(&tmp, "fmi2Instantiate", "out of memory");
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
        if (inst->lookup) functions->freeMemory(inst->lookup);
        if (inst->name) functions->freeMemory(inst->name);
        if (inst->data) functions->freeMemory(inst->data);
        if (inst->scratch) functions->freeMemory(inst->scratch);
        functions->freeMemory(inst);
        fail(&tmp, "fmi2Instantiate", "out of memory");
        return NULL;
    }
    memcpy(inst->name, instanceName, name_len + 1);
    inst->magic = INSTANCE_MAGIC;
    inst->logging_on = loggingOn != fmi2False;
    inst->log_mask = inst->logging_on ? (unsigned int)LOG_ALL : 0u;
    inst->g.state = ST_INSTANTIATED;
    build_index(inst);
    write_start_values(inst);
    log_msg(inst, fmi2OK, LOG_EVENTS, "fmi2Instantiate: %s instantiated", m->identifier);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = as_instance(c);
    fmi2CallbackFreeMemory free_fn;
    if (!inst) return;
    free_fn = inst->cb.freeMemory;
    while (inst->states) {
        FmuStateObj *s = inst->states;
        inst->states = s->next;
        s->magic = 0;
        free_fn(s);
    }
    free_fn(inst->data);
    free_fn(inst->scratch);
    free_fn(inst->lookup);
    free_fn(inst->name);
    inst->magic = 0;
    free_fn(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER("fmi2SetupExperiment", ST_INSTANTIATED);
    (void)toleranceDefined;
    (void)tolerance;
    if (!isfinite(startTime)) return fail(inst, "fmi2SetupExperiment", "startTime = %g is not finite", startTime);
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return fail(inst, "fmi2SetupExperiment", "stopTime = %g must be finite and >= startTime = %g", stopTime, startTime);
    inst->g.start_time = startTime;
    inst->g.time = startTime;
    inst->g.last_successful = startTime;
    inst->g.stop_defined = stopTimeDefined != fmi2False;
    inst->g.stop_time = inst->g.stop_defined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ENTER("fmi2EnterInitializationMode", ST_INSTANTIATED);
    inst->g.state = ST_INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    const ModelInterface *m;
    const ModelVariable *bad;
    ENTER("fmi2ExitInitializationMode", ST_INIT_MODE);
    m = inst->model;
    memcpy(inst->scratch, inst->data, m->data_size);
    inst->msg[0] = '\0';
    if (m->initialize(inst->data, inst->g.start_time, inst->msg, sizeof inst->msg) == MODEL_ERROR) {
        memcpy(inst->data, inst->scratch, m->data_size);
        return fail(inst, "fmi2ExitInitializationMode", "%s", inst->msg[0] ? inst->msg : "initialization failed");
    }
    bad = nonfinite_output(inst, inst->data);
    if (bad) {
        double value = *real_at(inst->data, bad);
        memcpy(inst->data, inst->scratch, m->data_size);
        return fail(inst, "fmi2ExitInitializationMode", "output %s (vr %u) would be %g after initialization "
                    "(check the start values of the inputs and parameters)", bad->name, bad->vr, value);
    }
    inst->g.time = inst->g.start_time;
    inst->g.last_successful = inst->g.start_time;
    inst->g.last_step_status = fmi2OK;
    inst->g.state = ST_STEP_COMPLETE;
    log_msg(inst, fmi2OK, LOG_EVENTS, "fmi2ExitInitializationMode: initialized at t = %.17g", inst->g.time);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ENTER("fmi2Terminate", ST_STEP_COMPLETE);
    inst->g.state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    ENTER("fmi2Reset", ST_ANY);
    memset(&inst->g, 0, sizeof inst->g);
    inst->g.state = ST_INSTANTIATED;
    build_index(inst);
    write_start_values(inst);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    return get_values(c, "fmi2GetReal", MV_REAL, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    return get_values(c, "fmi2GetInteger", MV_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    return get_values(c, "fmi2GetBoolean", MV_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    ENTER("fmi2GetString", ST_GET);
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2GetString", "unknown value reference %u (the model has no String variables)",
                vr ? vr[0] : 0u);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    return set_values(c, "fmi2SetReal", MV_REAL, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    return set_values(c, "fmi2SetInteger", MV_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    return set_values(c, "fmi2SetBoolean", MV_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    ENTER("fmi2SetString", ST_SET);
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2SetString", "unknown value reference %u (the model has no String variables)",
                vr ? vr[0] : 0u);
}

/* -------------------------------------------------------------- FMU state ----- */

static FmuStateObj *find_state(const Instance *inst, fmi2FMUstate s)
{
    FmuStateObj *p;
    for (p = inst->states; p; p = p->next)
        if ((void *)p == s) return p;
    return NULL;
}

static FmuStateObj *new_state(Instance *inst)
{
    FmuStateObj *s = (FmuStateObj *)inst->cb.allocateMemory(1, sizeof(FmuStateObj) + inst->model->data_size);
    if (!s) return NULL;
    s->magic = STATE_MAGIC;
    s->owner = inst;
    s->next = inst->states;
    inst->states = s;
    return s;
}

/* *FMUstate is NULL (allocate) or a state of this instance (reuse); else NULL + error. */
static FmuStateObj *target_state(Instance *inst, const char *fn, fmi2FMUstate *FMUstate)
{
    FmuStateObj *s;
    if (*FMUstate == NULL) {
        s = new_state(inst);
        if (!s) fail(inst, fn, "out of memory");
        return s;
    }
    s = find_state(inst, *FMUstate);
    if (!s) fail(inst, fn, "*FMUstate is neither NULL nor an FMU state of this instance");
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FmuStateObj *s;
    ENTER("fmi2GetFMUstate", ST_ANY);
    if (!FMUstate) return fail(inst, "fmi2GetFMUstate", "FMUstate is NULL");
    s = target_state(inst, "fmi2GetFMUstate", FMUstate);
    if (!s) return fmi2Error;
    s->glue = inst->g;
    memcpy(s->data, inst->data, inst->model->data_size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    FmuStateObj *s;
    ENTER("fmi2SetFMUstate", ST_ANY);
    if (!FMUstate) return fail(inst, "fmi2SetFMUstate", "FMUstate is NULL");
    s = find_state(inst, FMUstate);
    if (!s) return fail(inst, "fmi2SetFMUstate", "not an FMU state of this instance (freed, or from another instance)");
    inst->g = s->glue;
    memcpy(inst->data, s->data, inst->model->data_size);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FmuStateObj **pp;
    ENTER("fmi2FreeFMUstate", ST_ANY);
    if (!FMUstate) return fail(inst, "fmi2FreeFMUstate", "FMUstate is NULL");
    if (*FMUstate == NULL) return fmi2OK; /* freeing nothing is allowed */
    for (pp = &inst->states; *pp; pp = &(*pp)->next) {
        if ((void *)*pp == *FMUstate) {
            FmuStateObj *s = *pp;
            *pp = s->next;
            s->magic = 0;
            inst->cb.freeMemory(s);
            *FMUstate = NULL;
            return fmi2OK;
        }
    }
    return fail(inst, "fmi2FreeFMUstate", "not an FMU state of this instance (already freed?)");
}

static void put_u32(unsigned char *p, uint32_t v)
{
    int i;
    for (i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static void put_u64(unsigned char *p, uint64_t v)
{
    int i;
    for (i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static void put_f64(unsigned char *p, double d)
{
    uint64_t v;
    memcpy(&v, &d, sizeof v);
    put_u64(p, v);
}

static uint32_t get_u32(const unsigned char *p)
{
    uint32_t v = 0;
    int i;
    for (i = 3; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

static uint64_t get_u64(const unsigned char *p)
{
    uint64_t v = 0;
    int i;
    for (i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

static double get_f64(const unsigned char *p)
{
    uint64_t v = get_u64(p);
    double d;
    memcpy(&d, &v, sizeof d);
    return d;
}

static uint64_t fnv1a(uint64_t h, const unsigned char *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

#define FNV_OFFSET 0xcbf29ce484222325ULL

static uint64_t model_hash(const ModelInterface *m)
{
    const unsigned char zero = 0;
    uint64_t h = fnv1a(FNV_OFFSET, (const unsigned char *)m->identifier, strlen(m->identifier));
    h = fnv1a(h, &zero, 1);
    return fnv1a(h, (const unsigned char *)m->guid, strlen(m->guid));
}

static size_t blob_size(const ModelInterface *m)
{
    return BLOB_HEADER + BLOB_GLUE_PART + m->data_size + BLOB_TRAILER;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ENTER("fmi2SerializedFMUstateSize", ST_ANY);
    if (!size) return fail(inst, "fmi2SerializedFMUstateSize", "size is NULL");
    if (!FMUstate || !find_state(inst, FMUstate))
        return fail(inst, "fmi2SerializedFMUstateSize", "not an FMU state of this instance");
    *size = blob_size(inst->model);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    const ModelInterface *m;
    const FmuStateObj *s;
    unsigned char *b = (unsigned char *)serializedState, *g;
    size_t payload;
    ENTER("fmi2SerializeFMUstate", ST_ANY);
    m = inst->model;
    if (!FMUstate || !(s = find_state(inst, FMUstate)))
        return fail(inst, "fmi2SerializeFMUstate", "not an FMU state of this instance");
    if (!serializedState) return fail(inst, "fmi2SerializeFMUstate", "serializedState is NULL");
    if (size < blob_size(m))
        return fail(inst, "fmi2SerializeFMUstate", "buffer of %zu bytes is too small (%zu needed)", size, blob_size(m));
    payload = BLOB_GLUE_PART + m->data_size;
    memcpy(b, "ASPIFMUS", 8);
    put_u32(b + 8, GLUE_BLOB_VERSION);
    put_u32(b + 12, m->state_version);
    put_u64(b + 16, model_hash(m));
    put_u64(b + 24, (uint64_t)payload);
    g = b + BLOB_HEADER;
    put_u32(g + 0, s->glue.state);
    put_u32(g + 4, (uint32_t)s->glue.last_step_status);
    put_f64(g + 8, s->glue.time);
    put_f64(g + 16, s->glue.last_successful);
    put_f64(g + 24, s->glue.start_time);
    put_f64(g + 32, s->glue.stop_time);
    put_u32(g + 40, (uint32_t)s->glue.stop_defined);
    put_u32(g + 44, 0u);
    memcpy(g + BLOB_GLUE_PART, s->data, m->data_size);
    put_u64(b + BLOB_HEADER + payload, fnv1a(FNV_OFFSET, b, BLOB_HEADER + payload));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    const char *const fn = "fmi2DeSerializeFMUstate";
    const ModelInterface *m;
    const unsigned char *b = (const unsigned char *)serializedState, *g;
    size_t payload;
    GlueState glue;
    FmuStateObj *s;
    ENTER(fn, ST_ANY);
    m = inst->model;
    payload = BLOB_GLUE_PART + m->data_size;
    if (!serializedState || !FMUstate) return fail(inst, fn, "serializedState or FMUstate is NULL");
    if (size < BLOB_HEADER + BLOB_TRAILER)
        return fail(inst, fn, "blob of %zu bytes is truncated (an %s state has %zu bytes)", size, m->identifier, blob_size(m));
    if (memcmp(b, "ASPIFMUS", 8) != 0) return fail(inst, fn, "not a serialized FMU state of this project (bad magic)");
    if (get_u32(b + 8) != GLUE_BLOB_VERSION)
        return fail(inst, fn, "blob format version %u is not supported (expected %u)", get_u32(b + 8), GLUE_BLOB_VERSION);
    if (get_u64(b + 16) != model_hash(m))
        return fail(inst, fn, "the state belongs to another model or GUID than %s", m->identifier);
    if (get_u32(b + 12) != m->state_version)
        return fail(inst, fn, "model state version %u is not %u (state saved by another version of %s)",
                    get_u32(b + 12), m->state_version, m->identifier);
    if (get_u64(b + 24) != (uint64_t)payload || size != blob_size(m))
        return fail(inst, fn, "size mismatch: blob of %zu bytes with payload %llu, expected %zu bytes with payload %zu",
                    size, (unsigned long long)get_u64(b + 24), blob_size(m), payload);
    if (get_u64(b + BLOB_HEADER + payload) != fnv1a(FNV_OFFSET, b, BLOB_HEADER + payload))
        return fail(inst, fn, "checksum mismatch: the blob is corrupted");
    g = b + BLOB_HEADER;
    memset(&glue, 0, sizeof glue);
    glue.state = get_u32(g + 0);
    glue.last_step_status = (int)get_u32(g + 4);
    glue.time = get_f64(g + 8);
    glue.last_successful = get_f64(g + 16);
    glue.start_time = get_f64(g + 24);
    glue.stop_time = get_f64(g + 32);
    glue.stop_defined = (int)get_u32(g + 40);
    if ((glue.state & ST_ANY) == 0 || (glue.state & (glue.state - 1u)) != 0 || !isfinite(glue.time) ||
        glue.last_step_status < (int)fmi2OK || glue.last_step_status > (int)fmi2Pending)
        return fail(inst, fn, "inconsistent glue state in the blob");
    s = target_state(inst, fn, FMUstate);
    if (!s) return fmi2Error;
    s->glue = glue;
    memcpy(s->data, g + BLOB_GLUE_PART, m->data_size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    ENTER("fmi2GetDirectionalDerivative", ST_ANY);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fail(inst, "fmi2GetDirectionalDerivative", "not supported (providesDirectionalDerivative = false)");
}

/* ---------------------------------------------------------- co-simulation ----- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    ENTER("fmi2SetRealInputDerivatives", ST_SET);
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs = false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    ENTER("fmi2GetRealOutputDerivatives", ST_GET);
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    const char *const fn = "fmi2DoStep";
    const ModelInterface *m;
    const ModelVariable *bad;
    double t = currentCommunicationPoint, h = communicationStepSize, tol;
    size_t i;
    int rc;
    ENTER(fn, ST_STEP_COMPLETE);
    (void)noSetFMUStatePriorToCurrentPoint;
    m = inst->model;
    if (!isfinite(h) || h <= 0.0)
        return fail(inst, fn, "communicationStepSize = %g must be finite and > 0", h);
    tol = 1e-9 * (fabs(inst->g.time) > 1.0 ? fabs(inst->g.time) : 1.0);
    if (!isfinite(t) || fabs(t - inst->g.time) > tol)
        return fail(inst, fn, "currentCommunicationPoint = %.17g differs from the FMU's time %.17g", t, inst->g.time);
    for (i = 0; i < inst->lookup->n_real_inputs; i++) {
        const ModelVariable *v = &m->variables[inst->lookup->real_inputs[i]];
        if (!isfinite(*real_at(inst->data, v)))
            return fail(inst, fn, "input %s (vr %u) = %g is not finite; the step was not taken", v->name, v->vr,
                        *real_at(inst->data, v));
    }
    memcpy(inst->scratch, inst->data, m->data_size);
    inst->msg[0] = '\0';
    rc = m->do_step(inst->data, t, h, inst->msg, sizeof inst->msg);
    if (rc == MODEL_ERROR) {
        memcpy(inst->data, inst->scratch, m->data_size);
        inst->g.last_step_status = fmi2Error;
        return fail(inst, fn, "step from t = %.17g with h = %g failed, state restored: %s", t, h,
                    inst->msg[0] ? inst->msg : "model error");
    }
    bad = nonfinite_output(inst, inst->data);
    if (bad) {
        double value = *real_at(inst->data, bad);
        memcpy(inst->data, inst->scratch, m->data_size);
        inst->g.last_step_status = fmi2Error;
        return fail(inst, fn, "output %s (vr %u) would be %g after the step from t = %.17g; state restored",
                    bad->name, bad->vr, value, t);
    }
    inst->g.time = t + h;
    inst->g.last_successful = inst->g.time;
    if (rc == MODEL_WARNING) {
        log_msg(inst, fmi2Warning, LOG_WARNING, "%s: %s", fn, inst->msg);
        inst->g.last_step_status = fmi2Warning;
        return fmi2Warning;
    }
    inst->g.last_step_status = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    Instance *inst = as_instance(c);
    if (!inst) return fmi2Error;
    return fail(inst, "fmi2CancelStep", "illegal call sequence: no step is in progress to cancel "
                "(steps are synchronous, canRunAsynchronuously = false)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    ENTER("fmi2GetStatus", ST_STATUS);
    if (!value) return fail(inst, "fmi2GetStatus", "value is NULL");
    if (s == fmi2DoStepStatus) {
        *value = (fmi2Status)inst->g.last_step_status; /* steps are synchronous */
        return fmi2OK;
    }
    return fmi2Discard; /* fmi2PendingStatus etc.: not applicable */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ENTER("fmi2GetRealStatus", ST_STATUS);
    if (!value) return fail(inst, "fmi2GetRealStatus", "value is NULL");
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->g.last_successful;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    ENTER("fmi2GetIntegerStatus", ST_STATUS);
    (void)s;
    if (!value) return fail(inst, "fmi2GetIntegerStatus", "value is NULL");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    ENTER("fmi2GetBooleanStatus", ST_STATUS);
    if (!value) return fail(inst, "fmi2GetBooleanStatus", "value is NULL");
    if (s == fmi2Terminated) {
        *value = fmi2False; /* the slave never asks to end the simulation */
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    ENTER("fmi2GetStringStatus", ST_STATUS);
    (void)s;
    if (!value) return fail(inst, "fmi2GetStringStatus", "value is NULL");
    return fmi2Discard;
}
