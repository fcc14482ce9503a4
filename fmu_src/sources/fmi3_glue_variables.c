/* fmi3_glue_variables.c: the FMI 3.0 variables over the variable table (fmi3_glue.h): the
 * array map, and fmi3Get / fmi3Set of Float64, Int32 and Boolean through the FMI 2.0
 * glue's get and set (which check states, rules and values, and set atomically). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_glue.h"

#define NO_ELEMENT ((fmi2ValueReference)-1)

/* The element index k of a row "base[k]" (and the length of base), or 0 for a scalar. */
static size_t element_index(const char *name, size_t *base_len)
{
    size_t len = strlen(name), i, k = 0;
    const char *open;
    if (len < 4 || name[len - 1] != ']' || !(open = strrchr(name, '['))) return 0;
    for (i = (size_t)(open - name) + 1; i + 1 < len; i++) {
        if (name[i] < '0' || name[i] > '9' || k > 100000) return 0;
        k = 10 * k + (size_t)(name[i] - '0');
    }
    *base_len = (size_t)(open - name);
    return k;
}

/* Fills the elements of the array whose row "base[1]" is table row `first`. */
static const char *map_array(Fmi3Instance *w, size_t first, size_t base_len, size_t next, size_t *n_out,
                             char *buf, size_t n)
{
    const ModelInterface *m = w->inner->model;
    const ModelVariable *a = &m->variables[first];
    size_t j, k, len, count = 0, highest = 0;
    for (j = 0; j < m->n_variables; j++) {
        const ModelVariable *v = &m->variables[j];
        if (strncmp(v->name, a->name, base_len) != 0 || (k = element_index(v->name, &len)) == 0 || len != base_len)
            continue;
        if (v->type != a->type || v->causality != a->causality || v->variability != a->variability ||
            strcmp(v->unit, a->unit) != 0 || next + k > m->n_variables || w->map.element_vr[next + k - 1] != NO_ELEMENT) {
            snprintf(buf, n, "%s does not belong to the array %.*s (type, causality, variability, unit and "
                     "unique indices 1..n must agree)", v->name, (int)base_len, a->name);
            return buf;
        }
        w->map.element_vr[next + k - 1] = v->vr;
        count++;
        highest = k > highest ? k : highest;
    }
    if (count != highest) {
        snprintf(buf, n, "the array %.*s has %zu elements but index %zu", (int)base_len, a->name, count, highest);
        return buf;
    }
    *n_out = count;
    return NULL;
}

const char *fmi3_build_map(Fmi3Instance *w, char *buf, size_t n)
{
    const ModelInterface *m = w->inner->model;
    size_t i, next = 0, base_len = 0, count = 0;
    const char *problem;
    w->map.element_vr = (fmi2ValueReference *)malloc((m->n_variables ? m->n_variables : 1) * sizeof *w->map.element_vr);
    if (!w->map.element_vr) return "out of memory";
    for (i = 0; i < m->n_variables; i++) w->map.element_vr[i] = NO_ELEMENT;
    for (i = 0; i < m->n_variables; i++) {
        const ModelVariable *v = &m->variables[i];
        size_t k = element_index(v->name, &base_len);
        if (k > 1) continue;  /* counted with its array's first element */
        if (k == 0) {
            w->map.element_vr[next] = v->vr;
            count = 1;
        } else if ((problem = map_array(w, i, base_len, next, &count, buf, n)) != NULL) {
            return problem;
        }
        w->map.first[v->type][v->vr] = (unsigned short)(1 + next);
        w->map.count[v->type][v->vr] = (unsigned short)count;
        next += count;
    }
    if (next != m->n_variables) {
        snprintf(buf, n, "%zu rows are array elements of an array without element [1]", m->n_variables - next);
        return buf;
    }
    return NULL;
}

static const char *const FMI3_TYPE_NAMES[3] = {"Float64", "Int32", "Boolean"};

/* Expands vr[0..nvr) of type t into w->vr_buf; time (Float64 only, allow_time) is expanded
 * as NO_ELEMENT. Returns 1, or logs why not and returns 0. */
static int expand(Fmi3Instance *w, const char *fn, ModelVarType t, const fmi3ValueReference vr[], size_t nvr,
                  size_t nValues, int allow_time)
{
    size_t i, k, pos = 0;
    if (nvr > 0 && !vr) return glue_fail(w->inner, fn, "vr is NULL"), 0;
    for (i = 0; i < nvr; i++) {
        fmi3ValueReference r = vr[i];
        size_t first = 0, count = 1;
        if (r == FMI3_VR_TIME && t == MV_REAL) {
            if (!allow_time)
                return glue_fail(w->inner, fn, "time (value reference %u) is the independent variable and "
                                 "cannot be set", (unsigned)r), 0;
        } else {
            unsigned int scalar = r - (unsigned int)t * FMI3_VR_STRIDE;
            if (r < (unsigned int)t * FMI3_VR_STRIDE || scalar >= MAX_VR || !w->map.first[t][scalar])
                return glue_fail(w->inner, fn, "no %s variable has value reference %u", FMI3_TYPE_NAMES[t],
                                 (unsigned)r), 0;
            first = w->map.first[t][scalar] - 1u;
            count = w->map.count[t][scalar];
        }
        if (pos + count > nValues || pos + count > FMI3_MAX_VALUES)
            return glue_fail(w->inner, fn, "nValues = %zu is less than the %zu values of the value references",
                             nValues, pos + count), 0;
        for (k = 0; k < count; k++)
            w->vr_buf[pos + k] = r == FMI3_VR_TIME && t == MV_REAL ? NO_ELEMENT : w->map.element_vr[first + k];
        pos += count;
    }
    if (pos != nValues)
        return glue_fail(w->inner, fn, "nValues = %zu, but the value references hold %zu values", nValues, pos), 0;
    return 1;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    size_t start = 0, i;
    fmi2Status s = fmi2OK, si;
    ENTER3;
    if (!expand(w, __func__, MV_REAL, vr, nvr, nValues, 1)) return fmi3Error;
    /* runs of table variables in one fmi2GetReal, time in between */
    for (i = 0; i <= nValues; i++) {
        if (i < nValues && w->vr_buf[i] != NO_ELEMENT) continue;
        if (i > start && (si = fmi2GetReal(w->inner, w->vr_buf + start, i - start, values + start)) != fmi2OK) {
            if (si > fmi2Warning) return (fmi3Status)si;
            s = si;
        }
        if (i < nValues) values[i] = w->inner->g.time;
        start = i + 1;
    }
    return (fmi3Status)s;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    ENTER3;
    if (!expand(w, __func__, MV_REAL, vr, nvr, nValues, 0)) return fmi3Error;
    return (fmi3Status)fmi2SetReal(w->inner, w->vr_buf, nValues, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues)
{
    fmi2Status s;
    size_t i;
    ENTER3;
    if (!expand(w, __func__, MV_INTEGER, vr, nvr, nValues, 0)) return fmi3Error;
    s = fmi2GetInteger(w->inner, w->vr_buf, nValues, w->int_buf);
    if (s <= fmi2Warning)
        for (i = 0; i < nValues; i++) values[i] = (fmi3Int32)w->int_buf[i];
    return (fmi3Status)s;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues)
{
    size_t i;
    ENTER3;
    if (!expand(w, __func__, MV_INTEGER, vr, nvr, nValues, 0)) return fmi3Error;
    for (i = 0; i < nValues; i++) w->int_buf[i] = (fmi2Integer)values[i];
    return (fmi3Status)fmi2SetInteger(w->inner, w->vr_buf, nValues, w->int_buf);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    fmi2Status s;
    size_t i;
    ENTER3;
    if (!expand(w, __func__, MV_BOOLEAN, vr, nvr, nValues, 0)) return fmi3Error;
    s = fmi2GetBoolean(w->inner, w->vr_buf, nValues, w->int_buf);
    if (s <= fmi2Warning)
        for (i = 0; i < nValues; i++) values[i] = w->int_buf[i] != fmi2False;
    return (fmi3Status)s;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    size_t i;
    ENTER3;
    if (!expand(w, __func__, MV_BOOLEAN, vr, nvr, nValues, 0)) return fmi3Error;
    for (i = 0; i < nValues; i++) w->int_buf[i] = values[i] ? fmi2True : fmi2False;
    return (fmi3Status)fmi2SetBoolean(w->inner, w->vr_buf, nValues, w->int_buf);
}
