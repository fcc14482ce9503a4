/* fmi2_glue_state.c: the FMU-state store (fmi2Get/Set/FreeFMUstate) and the serialized
 * blob (fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate).
 *
 * FMU states are tracked per instance in a linked list, so that a freed, foreign or bogus
 * state pointer is recognised and refused instead of being dereferenced.
 *
 * Serialized FMU state (all integers little-endian; docs/fmu-state.md lists what a blob
 * must satisfy to be accepted):
 *       0  8 bytes  magic BLOB_MAGIC
 *       8  u32      blob format version (BLOB_VERSION)
 *      12  u32      model state_version
 *      16  u64      FNV-1a 64 of modelIdentifier "\0" GUID
 *      24  u64      payload size P (= BLOB_GLUE_PART + model data_size)
 *      32  P bytes  payload: the glue part (machine state, last step status, time, last
 *                   successful time, start time, stop time, stop time defined,
 *                   initialized), then the model data struct as raw bytes
 *    32+P  u64      FNV-1a 64 over bytes [0, 32+P) */
#include <math.h>
#include <string.h>

#include "fmi2_glue.h"

static const unsigned char BLOB_MAGIC[8] = {'A', 'S', 'P', 'I', 'F', 'M', 'U', 'S'};
#define BLOB_VERSION 2u
#define BLOB_HEADER 32u
#define BLOB_GLUE_PART 48u
#define BLOB_TRAILER 8u

struct FmuStateObj {
    const void *owner;
    FmuStateObj *next;
    GlueState glue;
    unsigned char data[]; /* model data_size bytes, copied with memcpy only */
};

/* ------------------------------------------------------------- the store ----- */

static FmuStateObj *find_state(const Instance *inst, fmi2FMUstate s)
{
    FmuStateObj *p;
    for (p = inst->states; p; p = p->next)
        if ((void *)p == s) return p;
    return NULL;
}

/* *FMUstate is NULL (allocate) or a state of this instance (reuse); else NULL + error. */
static FmuStateObj *target_state(Instance *inst, const char *fn, fmi2FMUstate *FMUstate)
{
    FmuStateObj *s;
    if (*FMUstate != NULL) {
        s = find_state(inst, *FMUstate);
        if (!s) glue_fail(inst, fn, "*FMUstate is neither NULL nor an FMU state of this instance");
        return s;
    }
    s = (FmuStateObj *)inst->cb.allocateMemory(1, sizeof(FmuStateObj) + inst->model->data_size);
    if (!s) {
        glue_fail(inst, fn, "out of memory");
        return NULL;
    }
    s->owner = inst;
    s->next = inst->states;
    inst->states = s;
    return s;
}

void glue_free_states(Instance *inst)
{
    while (inst->states) {
        FmuStateObj *s = inst->states;
        inst->states = s->next;
        inst->cb.freeMemory(s);
    }
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FmuStateObj *s;
    ENTER(fmi2GetFMUstate);
    if (!FMUstate) return glue_fail(inst, __func__, "FMUstate is NULL");
    s = target_state(inst, __func__, FMUstate);
    if (!s) return fmi2Error;
    s->glue = inst->g;
    memcpy(s->data, inst->data, inst->model->data_size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    FmuStateObj *s;
    ENTER(fmi2SetFMUstate);
    if (!FMUstate) return glue_fail(inst, __func__, "FMUstate is NULL");
    s = find_state(inst, FMUstate);
    if (!s)
        return glue_fail(inst, __func__, "not an FMU state of this instance (freed, or from another instance)");
    inst->g = s->glue;
    memcpy(inst->data, s->data, inst->model->data_size);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FmuStateObj **pp;
    ENTER(fmi2FreeFMUstate);
    if (!FMUstate) return glue_fail(inst, __func__, "FMUstate is NULL");
    if (*FMUstate == NULL) return fmi2OK; /* freeing nothing is allowed */
    for (pp = &inst->states; *pp; pp = &(*pp)->next) {
        if ((void *)*pp == *FMUstate) {
            FmuStateObj *s = *pp;
            *pp = s->next;
            inst->cb.freeMemory(s);
            *FMUstate = NULL;
            return fmi2OK;
        }
    }
    return glue_fail(inst, __func__, "not an FMU state of this instance (already freed?)");
}

/* -------------------------------------------------------------- the codec ----- */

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

#define FNV_OFFSET 0xcbf29ce484222325ULL

static uint64_t fnv1a(uint64_t h, const unsigned char *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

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

static void encode_glue(unsigned char *g, const GlueState *s)
{
    put_u32(g + 0, s->state);
    put_u32(g + 4, (uint32_t)s->last_step_status);
    put_f64(g + 8, s->time);
    put_f64(g + 16, s->last_successful);
    put_f64(g + 24, s->start_time);
    put_f64(g + 32, s->stop_time);
    put_u32(g + 40, (uint32_t)s->stop_defined);
    put_u32(g + 44, (uint32_t)s->initialized);
}

static void decode_glue(const unsigned char *g, GlueState *s)
{
    memset(s, 0, sizeof *s);
    s->state = get_u32(g + 0);
    s->last_step_status = (int)get_u32(g + 4);
    s->time = get_f64(g + 8);
    s->last_successful = get_f64(g + 16);
    s->start_time = get_f64(g + 24);
    s->stop_time = get_f64(g + 32);
    s->stop_defined = (int)get_u32(g + 40);
    s->initialized = (int)get_u32(g + 44);
}

/* The glue invariants of docs/fmu-state.md; NULL or the first one violated. */
static const char *glue_state_problem(const GlueState *s)
{
    int before_init = s->state == ST_INSTANTIATED || s->state == ST_INIT_MODE;
    if ((s->state & ST_ANY) == 0 || (s->state & (s->state - 1u)) != 0) return "machine state is not one state";
    if (s->last_step_status != fmi2OK && s->last_step_status != fmi2Warning && s->last_step_status != fmi2Error)
        return "last step status is not OK, Warning or Error";
    if ((unsigned)s->initialized > 1u || (unsigned)s->stop_defined > 1u)
        return "initialized or stop time defined flag is not 0 or 1";
    if (before_init ? s->initialized : (!s->initialized && s->state != ST_ERROR))
        return "initialized flag contradicts the machine state";
    if (!isfinite(s->time) || !isfinite(s->start_time) || !isfinite(s->stop_time) || !isfinite(s->last_successful))
        return "a time is not finite";
    if (s->last_successful != s->time || s->time < s->start_time) return "times are not ordered";
    if (!s->initialized && (s->time != s->start_time || s->last_step_status != fmi2OK))
        return "time or step status moved before initialization";
    if (s->stop_defined ? !(s->start_time <= s->stop_time && s->time <= s->stop_time + glue_time_tolerance(s->stop_time))
                        : s->stop_time != 0.0)
        return "time or start time beyond the stop time";
    return NULL;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ENTER(fmi2SerializedFMUstateSize);
    if (!size) return glue_fail(inst, __func__, "size is NULL");
    if (!FMUstate || !find_state(inst, FMUstate))
        return glue_fail(inst, __func__, "not an FMU state of this instance");
    *size = blob_size(inst->model);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    const ModelInterface *m;
    const FmuStateObj *s;
    unsigned char *b = (unsigned char *)serializedState;
    size_t payload;
    ENTER(fmi2SerializeFMUstate);
    m = inst->model;
    if (!FMUstate || !(s = find_state(inst, FMUstate)))
        return glue_fail(inst, __func__, "not an FMU state of this instance");
    if (!serializedState) return glue_fail(inst, __func__, "serializedState is NULL");
    if (size < blob_size(m))
        return glue_fail(inst, __func__, "buffer of %zu bytes is too small (%zu needed)", size, blob_size(m));
    payload = BLOB_GLUE_PART + m->data_size;
    memcpy(b, BLOB_MAGIC, sizeof BLOB_MAGIC);
    put_u32(b + 8, BLOB_VERSION);
    put_u32(b + 12, m->state_version);
    put_u64(b + 16, model_hash(m));
    put_u64(b + 24, (uint64_t)payload);
    encode_glue(b + BLOB_HEADER, &s->glue);
    memcpy(b + BLOB_HEADER + BLOB_GLUE_PART, s->data, m->data_size);
    put_u64(b + BLOB_HEADER + payload, fnv1a(FNV_OFFSET, b, BLOB_HEADER + payload));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    const ModelInterface *m;
    const unsigned char *b = (const unsigned char *)serializedState, *data;
    const ModelVariable *bad;
    const char *problem;
    size_t payload;
    GlueState glue;
    FmuStateObj *s;
    ENTER(fmi2DeSerializeFMUstate);
    m = inst->model;
    payload = BLOB_GLUE_PART + m->data_size;
    if (!serializedState || !FMUstate) return glue_fail(inst, __func__, "serializedState or FMUstate is NULL");
    if (size < BLOB_HEADER + BLOB_TRAILER)
        return glue_fail(inst, __func__, "blob of %zu bytes is truncated (an %s state has %zu bytes)", size,
                         m->identifier, blob_size(m));
    if (memcmp(b, BLOB_MAGIC, sizeof BLOB_MAGIC) != 0)
        return glue_fail(inst, __func__, "not a serialized FMU state of this project (bad magic)");
    if (get_u32(b + 8) != BLOB_VERSION)
        return glue_fail(inst, __func__, "blob format version %u is not supported (expected %u)", get_u32(b + 8),
                         BLOB_VERSION);
    if (get_u64(b + 16) != model_hash(m))
        return glue_fail(inst, __func__, "the state belongs to another model or GUID than %s", m->identifier);
    if (get_u32(b + 12) != m->state_version)
        return glue_fail(inst, __func__, "model state version %u is not %u (state saved by another version of %s)",
                         get_u32(b + 12), m->state_version, m->identifier);
    if (get_u64(b + 24) != (uint64_t)payload || size != blob_size(m))
        return glue_fail(inst, __func__, "size mismatch: blob of %zu bytes with payload %llu, expected %zu bytes "
                         "with payload %zu", size, (unsigned long long)get_u64(b + 24), blob_size(m), payload);
    if (get_u64(b + BLOB_HEADER + payload) != fnv1a(FNV_OFFSET, b, BLOB_HEADER + payload))
        return glue_fail(inst, __func__, "checksum mismatch: the blob is corrupted");
    decode_glue(b + BLOB_HEADER, &glue);
    problem = glue_state_problem(&glue);
    if (problem) return glue_fail(inst, __func__, "inconsistent glue state in the blob: %s", problem);
    /* validated on the scratch copy (the blob's bytes need not be aligned for the struct);
     * nothing the instance uses is touched before the blob is accepted */
    data = b + BLOB_HEADER + BLOB_GLUE_PART;
    memcpy(inst->scratch, data, m->data_size);
    bad = glue_invalid_value(inst, inst->scratch);
    if (bad)
        return glue_fail(inst, __func__, "inconsistent model state in the blob: variable %s (vr %u) holds %s",
                         bad->name, bad->vr, bad->type == MV_REAL ? "a value that is not finite"
                                                                  : "a Boolean that is neither 0 nor 1");
    inst->msg[0] = '\0';
    if (glue.initialized && m->validate_state(inst->scratch, glue.start_time, glue.time, inst->msg,
                                             sizeof inst->msg) != MODEL_OK)
        return glue_fail(inst, __func__, "inconsistent model state in the blob: %s",
                         inst->msg[0] ? inst->msg : "refused by the model");
    s = target_state(inst, __func__, FMUstate);
    if (!s) return fmi2Error;
    s->glue = glue;
    memcpy(s->data, inst->scratch, m->data_size);
    *FMUstate = s;
    return fmi2OK;
}
