/* _fmi3_shim.h: fmi2-signature functions through which the master's stepping loops (the
 * compiled one in _loop.pyx and the Python one, through ctypes) call an FMI 3.0 instance,
 * so that both loops drive FMI 2.0 and FMI 3.0 FMUs with the same code. The "component"
 * these functions receive is an AspiFmi3Shim: the fmi3Instance and the FMU's fmi3
 * functions (aspifmu.cosim.fmu3 fills it; its ctypes mirror is fmu3._Shim). The master
 * moves scalar variables only, so nValues = nValueReferences. */
#ifndef ASPI_FMI3_SHIM_H
#define ASPI_FMI3_SHIM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    void *instance;
    int (*do_step)(void *, double, double, bool, bool *, bool *, bool *, double *);
    int (*set_f64)(void *, const unsigned int *, size_t, const double *, size_t);
    int (*get_f64)(void *, const unsigned int *, size_t, double *, size_t);
    int (*set_i32)(void *, const unsigned int *, size_t, const int32_t *, size_t);
    int (*get_i32)(void *, const unsigned int *, size_t, int32_t *, size_t);
    int (*set_bool)(void *, const unsigned int *, size_t, const bool *, size_t);
    int (*get_bool)(void *, const unsigned int *, size_t, bool *, size_t);
    int (*get_state)(void *, void **);
    int (*set_state)(void *, void *);
    int (*free_state)(void *, void **);
} AspiFmi3Shim;

#define ASPI_SHIM_CHUNK 256 /* Booleans converted per call */

static int aspi_fmi3_do_step(void *c, double t, double h, int no_set_prior)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    bool event = false, terminate = false, early = false;
    double last = t;
    return s->do_step(s->instance, t, h, no_set_prior != 0, &event, &terminate, &early, &last);
}

static int aspi_fmi3_set_real(void *c, const unsigned int *vr, size_t n, const double *v)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    return s->set_f64(s->instance, vr, n, v, n);
}

static int aspi_fmi3_get_real(void *c, const unsigned int *vr, size_t n, double *v)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    return s->get_f64(s->instance, vr, n, v, n);
}

/* fmi2Integer is int, fmi3Int32 int32_t: the same type on every platform the FMUs name */
static int aspi_fmi3_set_integer(void *c, const unsigned int *vr, size_t n, const int *v)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    return s->set_i32(s->instance, vr, n, (const int32_t *)v, n);
}

static int aspi_fmi3_get_integer(void *c, const unsigned int *vr, size_t n, int *v)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    return s->get_i32(s->instance, vr, n, (int32_t *)v, n);
}

static int aspi_fmi3_set_boolean(void *c, const unsigned int *vr, size_t n, const int *v)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    bool b[ASPI_SHIM_CHUNK];
    size_t i, k, m;
    int st, worst = 0;
    for (i = 0; i < n; i += m) {
        m = n - i < ASPI_SHIM_CHUNK ? n - i : ASPI_SHIM_CHUNK;
        for (k = 0; k < m; k++) b[k] = v[i + k] != 0;
        st = s->set_bool(s->instance, vr + i, m, b, m);
        if (st > worst) worst = st;
        if (st > 1) break;
    }
    return worst;
}

static int aspi_fmi3_get_boolean(void *c, const unsigned int *vr, size_t n, int *v)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    bool b[ASPI_SHIM_CHUNK];
    size_t i, k, m;
    int st, worst = 0;
    for (i = 0; i < n; i += m) {
        m = n - i < ASPI_SHIM_CHUNK ? n - i : ASPI_SHIM_CHUNK;
        st = s->get_bool(s->instance, vr + i, m, b, m);
        if (st > worst) worst = st;
        if (st > 1) break;
        for (k = 0; k < m; k++) v[i + k] = b[k] ? 1 : 0;
    }
    return worst;
}

static int aspi_fmi3_get_state(void *c, void **state)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    return s->get_state(s->instance, state);
}

static int aspi_fmi3_set_state(void *c, void *state)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    return s->set_state(s->instance, state);
}

static int aspi_fmi3_free_state(void *c, void **state)
{
    const AspiFmi3Shim *s = (const AspiFmi3Shim *)c;
    return s->free_state(s->instance, state);
}

#endif
