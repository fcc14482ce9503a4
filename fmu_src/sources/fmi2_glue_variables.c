/* fmi2_glue_variables.c: the model's variable table: its check at instantiation, the O(1)
 * lookup, start values, and fmi2Get* / fmi2Set*. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2_glue.h"

const char *glue_type_name(ModelVarType t)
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

void glue_build_index(Instance *inst)
{
    const ModelInterface *m = inst->model;
    Lookup *lk = inst->lookup;
    size_t i;
    memset(lk, 0, sizeof *lk);
    memset(lk->offset, 0xff, sizeof lk->offset); /* every int -1 */
    for (i = 0; i < m->n_variables; i++) {
        const ModelVariable *v = &m->variables[i];
        lk->index[v->type][v->vr] = (short)(i + 1);
        lk->offset[v->type][v->vr] = (int)v->offset;
        lk->set_rule[v->type][v->vr] = (unsigned char)(
            v->causality == MV_OUTPUT || v->causality == MV_LOCAL ? SET_NEVER
            : v->causality == MV_PARAMETER && v->variability == MV_FIXED ? SET_BEFORE_STEPPING : SET_ALWAYS);
        if (v->type == MV_REAL && v->causality == MV_INPUT) {
            lk->input_offsets[lk->n_real_inputs] = v->offset;
            lk->real_inputs[lk->n_real_inputs++] = (unsigned short)i;
        }
        if (v->type == MV_REAL && v->causality == MV_OUTPUT) {
            lk->output_offsets[lk->n_real_outputs] = v->offset;
            lk->real_outputs[lk->n_real_outputs++] = (unsigned short)i;
        }
    }
}

static int *int_at(void *data, const ModelVariable *v) { return (int *)((char *)data + v->offset); }

/* The first of the n Real variables at offsets[] of data that is not finite (its index),
 * or n. Runs on every step: a plain loop over offsets. */
static size_t first_nonfinite(const void *data, const size_t *offsets, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!isfinite(*(const double *)((const char *)data + offsets[i]))) break;
    return i;
}

const ModelVariable *glue_nonfinite_output(const Instance *inst, const void *data)
{
    const Lookup *lk = inst->lookup;
    size_t i = first_nonfinite(data, lk->output_offsets, lk->n_real_outputs);
    return i < lk->n_real_outputs ? &inst->model->variables[lk->real_outputs[i]] : NULL;
}

const ModelVariable *glue_nonfinite_input(const Instance *inst, const void *data)
{
    const Lookup *lk = inst->lookup;
    size_t i = first_nonfinite(data, lk->input_offsets, lk->n_real_inputs);
    return i < lk->n_real_inputs ? &inst->model->variables[lk->real_inputs[i]] : NULL;
}

const ModelVariable *glue_invalid_value(const Instance *inst, const void *data)
{
    size_t i;
    for (i = 0; i < inst->model->n_variables; i++) {
        const ModelVariable *v = &inst->model->variables[i];
        if (v->type == MV_REAL ? !isfinite(*glue_real_at((void *)data, v))
                               : v->type == MV_BOOLEAN && (unsigned)*int_at((void *)data, v) > 1u)
            return v;
    }
    return NULL;
}

void glue_write_start_values(Instance *inst)
{
    const ModelInterface *m = inst->model;
    size_t i;
    memset(inst->data, 0, m->data_size);
    for (i = 0; i < m->n_variables; i++) {
        const ModelVariable *v = &m->variables[i];
        if (v->type == MV_REAL) *glue_real_at(inst->data, v) = v->start;
        else if (v->type == MV_INTEGER) *int_at(inst->data, v) = (int)v->start;
        else *int_at(inst->data, v) = v->start != 0.0;
    }
    m->reset(inst->data);
}

const char *glue_check_table(const ModelInterface *m, char *buf, size_t n)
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
                         w->name, v->name, glue_type_name(v->type));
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
        glue_fail(inst, fn, "cannot compute initial values: %s", inst->msg);
        *ok = 0;
    } else {
        const ModelVariable *bad = glue_nonfinite_output(inst, inst->scratch);
        if (bad) {
            glue_fail(inst, fn, "cannot compute initial values: output %s (vr %u) would be %g "
                      "(check the start values of the inputs and parameters)", bad->name, bad->vr,
                      *glue_real_at(inst->scratch, bad));
            *ok = 0;
        }
    }
    return inst->scratch;
}

/* The offsets of vr[0..nvr) in the data (lk->offset[type]), after a check that every one
 * names a variable of the type: NULL (with the error logged) when one does not. */
static const int *known_offsets(Instance *inst, const char *fn, ModelVarType type, const fmi2ValueReference vr[],
                                size_t nvr)
{
    const int *off = inst->lookup->offset[type];
    size_t i;
    for (i = 0; i < nvr; i++)
        if (vr[i] >= MAX_VR || off[vr[i]] < 0) {
            glue_fail(inst, fn, "unknown value reference %u (no %s variable has it)", vr[i], glue_type_name(type));
            return NULL;
        }
    return off;
}

/* One pass per call outside Initialization Mode, which reads each value as it checks its
 * reference (a refused get changes nothing in the instance; value is then undefined). */
static fmi2Status get_values(Instance *inst, const char *fn, ModelVarType type,
                             const fmi2ValueReference vr[], size_t nvr, void *value)
{
    const int *off = inst->lookup->offset[type];
    const char *data;
    size_t i;
    int ok, x;
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return glue_fail(inst, fn, "vr or value array is NULL (nvr = %zu)", nvr);
    if (inst->g.state == ST_INIT_MODE && !known_offsets(inst, fn, type, vr, nvr)) return fmi2Error;
    data = (const char *)data_for_get(inst, fn, type, vr, nvr, &ok);
    if (!ok) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= MAX_VR || off[vr[i]] < 0) break;
        if (type == MV_REAL) {
            memcpy((fmi2Real *)value + i, data + off[vr[i]], sizeof(fmi2Real));
        } else {
            memcpy(&x, data + off[vr[i]], sizeof x);
            ((fmi2Integer *)value)[i] = type == MV_INTEGER ? x : (x ? fmi2True : fmi2False);
        }
    }
    return i == nvr || known_offsets(inst, fn, type, vr, nvr) ? fmi2OK : fmi2Error;
}

/* Why variable v may not be set now (logged, fmi2Error); v is settable otherwise. */
static fmi2Status set_refused(Instance *inst, const char *fn, const ModelVariable *v)
{
    if (v->causality == MV_OUTPUT || v->causality == MV_LOCAL)
        return glue_fail(inst, fn, "variable %s (vr %u) is %s and cannot be set", v->name, v->vr,
                         v->causality == MV_OUTPUT ? "an output" : "a local variable");
    return glue_fail(inst, fn, "variable %s (vr %u) is a fixed parameter and cannot be set after "
                     "initialization", v->name, v->vr);
}

static fmi2Status set_values(Instance *inst, const char *fn, ModelVarType type,
                             const fmi2ValueReference vr[], size_t nvr, const void *value)
{
    const unsigned char *rule = inst->lookup->set_rule[type];
    /* SET_BEFORE_STEPPING refused after initialization, SET_NEVER always */
    const unsigned refused_from = inst->g.state == ST_STEP_COMPLETE ? SET_BEFORE_STEPPING : SET_NEVER;
    const int *off;
    char *data = (char *)inst->data;
    size_t i;
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return glue_fail(inst, fn, "vr or value array is NULL (nvr = %zu)", nvr);
    /* check everything first, so that a refused call changes nothing */
    off = known_offsets(inst, fn, type, vr, nvr);
    if (!off) return fmi2Error;
    for (i = 0; i < nvr; i++)
        if (rule[vr[i]] >= refused_from) return set_refused(inst, fn, find_var(inst, type, vr[i]));
    if (type == MV_REAL) {
        const fmi2Real *in = (const fmi2Real *)value;
        /* a parameter is never NaN or infinite, in use or not (an unused array slot too):
         * refused here, so that every state the FMU can be in serializes to a blob it accepts
         * (docs/fmu-state.md, V1); inputs are checked at the step that uses them */
        for (i = 0; i < nvr; i++)
            if (!isfinite(in[i]) && find_var(inst, type, vr[i])->causality == MV_PARAMETER) {
                const ModelVariable *v = find_var(inst, type, vr[i]);
                return glue_fail(inst, fn, "%s = %g: a parameter must be a finite number (vr %u); nothing was set",
                                 v->name, in[i], v->vr);
            }
        for (i = 0; i < nvr; i++) memcpy(data + off[vr[i]], &in[i], sizeof in[i]);
    } else if (type == MV_INTEGER) {
        const fmi2Integer *in = (const fmi2Integer *)value;
        for (i = 0; i < nvr; i++) memcpy(data + off[vr[i]], &in[i], sizeof in[i]);
    } else {
        const fmi2Boolean *in = (const fmi2Boolean *)value;
        for (i = 0; i < nvr; i++) {
            int x = in[i] != fmi2False;
            memcpy(data + off[vr[i]], &x, sizeof x);
        }
    }
    return fmi2OK;
}

/* The model has no String variables: any value reference is unknown. */
static fmi2Status no_strings(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr)
{
    if (nvr == 0) return fmi2OK;
    return glue_fail(inst, fn, "unknown value reference %u (the model has no String variables)", vr ? vr[0] : 0u);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    ENTER(fmi2GetReal);
    return get_values(inst, __func__, MV_REAL, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    ENTER(fmi2GetInteger);
    return get_values(inst, __func__, MV_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    ENTER(fmi2GetBoolean);
    return get_values(inst, __func__, MV_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    ENTER(fmi2GetString);
    (void)value;
    return no_strings(inst, __func__, vr, nvr);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    ENTER(fmi2SetReal);
    return set_values(inst, __func__, MV_REAL, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    ENTER(fmi2SetInteger);
    return set_values(inst, __func__, MV_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    ENTER(fmi2SetBoolean);
    return set_values(inst, __func__, MV_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    ENTER(fmi2SetString);
    (void)value;
    return no_strings(inst, __func__, vr, nvr);
}
