/* The C floor of the co-simulation benchmark (python -m aspifmu.bench): the closed loop of
 * the README (a controller FMU, then a plant FMU, Gauss-Seidel, fixed step) written by hand
 * in C. It loads both FMU binaries itself, instantiates and initialises them, and then
 * makes per macro step the fmi2 calls aspifmu.cosim makes:
 *
 *   controller: fmi2SetReal(x, xd, dxd), fmi2DoStep, fmi2GetReal/Integer/Boolean(outputs)
 *   plant:      fmi2SetReal(v), fmi2DoStep, fmi2GetReal(outputs)
 *
 * recording every output in one row of doubles per communication point. Only the stepping
 * loop is timed. Compiled at benchmark time into a shared library called through ctypes. */
#if !defined(_WIN32)
#define _POSIX_C_SOURCE 200809L
#endif

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#if defined(_WIN32)
#include <windows.h>
#define EXPORT __declspec(dllexport)
typedef HMODULE library_t;
static library_t open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library_t lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void close_library(library_t lib) { FreeLibrary(lib); }
static double now(void)
{
    LARGE_INTEGER f, c;
    QueryPerformanceFrequency(&f);
    QueryPerformanceCounter(&c);
    return (double)c.QuadPart / (double)f.QuadPart;
}
#else
#include <dlfcn.h>
#include <time.h>
#define EXPORT __attribute__((visibility("default")))
typedef void *library_t;
static library_t open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_t lib, const char *name) { return dlsym(lib, name); }
static void close_library(library_t lib) { dlclose(lib); }
static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#endif

/* One FMU of the loop: where its binary is, how to instantiate it, its start values, the
 * Real inputs set every step (in this order) and the outputs read every step. */
typedef struct {
    const char *library, *guid, *resources, *name;
    size_t n_start;
    const unsigned *start_vr;
    const int *start_type; /* 0 Real, 1 Integer, 2 Boolean */
    const double *start_value;
    size_t n_in;
    const unsigned *in_vr;
    size_t n_real, n_int, n_bool;
    const unsigned *real_vr, *int_vr, *bool_vr;
} cloop_fmu;

typedef struct {
    library_t lib;
    fmi2Component c;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2DoStepTYPE *do_step;
} instance;

static void quiet_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                         fmi2String category, fmi2String message, ...)
{
    (void)env, (void)name, (void)status, (void)category, (void)message;
}

static int fail(char *err, size_t len, const char *what, const char *name)
{
    snprintf(err, len, "%s: %s failed", name, what);
    return -1;
}

#define LOAD(field, type, fname)                                                         \
    do {                                                                                 \
        *(void **)(&inst->field) = symbol(inst->lib, fname);                             \
        if (!inst->field)                                                                \
            return fail(err, len, "looking up " fname, f->name);                         \
    } while (0)

static int open_instance(const cloop_fmu *f, instance *inst, const fmi2CallbackFunctions *cb,
                         double stop, char *err, size_t len)
{
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    size_t j;
    memset(inst, 0, sizeof *inst);
    inst->lib = open_library(f->library);
    if (!inst->lib)
        return fail(err, len, "loading the binary", f->name);
    *(void **)(&instantiate) = symbol(inst->lib, "fmi2Instantiate");
    *(void **)(&setup) = symbol(inst->lib, "fmi2SetupExperiment");
    if (!instantiate || !setup)
        return fail(err, len, "looking up fmi2Instantiate/fmi2SetupExperiment", f->name);
    LOAD(free_instance, fmi2FreeInstanceTYPE, "fmi2FreeInstance");
    LOAD(set_real, fmi2SetRealTYPE, "fmi2SetReal");
    LOAD(set_integer, fmi2SetIntegerTYPE, "fmi2SetInteger");
    LOAD(set_boolean, fmi2SetBooleanTYPE, "fmi2SetBoolean");
    LOAD(get_real, fmi2GetRealTYPE, "fmi2GetReal");
    LOAD(get_integer, fmi2GetIntegerTYPE, "fmi2GetInteger");
    LOAD(get_boolean, fmi2GetBooleanTYPE, "fmi2GetBoolean");
    LOAD(do_step, fmi2DoStepTYPE, "fmi2DoStep");
    inst->c = instantiate(f->name, fmi2CoSimulation, f->guid, f->resources, cb, fmi2False,
                          fmi2False);
    if (!inst->c)
        return fail(err, len, "fmi2Instantiate", f->name);
    for (j = 0; j < f->n_start; j++) {
        fmi2Status st;
        fmi2Real r = f->start_value[j];
        fmi2Integer i = (fmi2Integer)f->start_value[j];
        if (f->start_type[j] == 0)
            st = inst->set_real(inst->c, &f->start_vr[j], 1, &r);
        else if (f->start_type[j] == 1)
            st = inst->set_integer(inst->c, &f->start_vr[j], 1, &i);
        else
            st = inst->set_boolean(inst->c, &f->start_vr[j], 1, &i);
        if (st > fmi2Warning)
            return fail(err, len, "setting a start value", f->name);
    }
    if (setup(inst->c, fmi2False, 0.0, 0.0, fmi2True, stop) > fmi2Warning)
        return fail(err, len, "fmi2SetupExperiment", f->name);
    return 0;
}

static int finish_init(const cloop_fmu *f, instance *inst, const double *in, char *err,
                       size_t len)
{
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *leave;
    *(void **)(&enter) = symbol(inst->lib, "fmi2EnterInitializationMode");
    *(void **)(&leave) = symbol(inst->lib, "fmi2ExitInitializationMode");
    if (!enter || !leave || enter(inst->c) > fmi2Warning)
        return fail(err, len, "fmi2EnterInitializationMode", f->name);
    if (inst->set_real(inst->c, f->in_vr, f->n_in, in) > fmi2Warning || leave(inst->c) > fmi2Warning)
        return fail(err, len, "fmi2ExitInitializationMode", f->name);
    return 0;
}

/* Reads every output of f into row (Reals, then Integers, then Booleans as doubles); ibuf
 * holds at least n_int + n_bool ints. */
static int read_outputs(const cloop_fmu *f, instance *inst, double *row, fmi2Integer *ibuf)
{
    size_t j;
    if (inst->get_real(inst->c, f->real_vr, f->n_real, row) > fmi2Warning)
        return -1;
    if (f->n_int && inst->get_integer(inst->c, f->int_vr, f->n_int, ibuf) > fmi2Warning)
        return -1;
    if (f->n_bool
        && inst->get_boolean(inst->c, f->bool_vr, f->n_bool, ibuf + f->n_int) > fmi2Warning)
        return -1;
    for (j = 0; j < f->n_int + f->n_bool; j++)
        row[f->n_real + j] = (double)ibuf[j];
    return 0;
}

/* The closed loop over n steps of h from t = 0: ctrl's Real inputs are (x, xd, dxd), the
 * plant's (v); v is ctrl's Real output v_index, x the plant's Real output x_index; x0 is
 * the controller's x before the plant has stepped. record: (n + 1) rows of all of ctrl's
 * outputs, then the plant's. Returns 0, or -1 with err filled; *loop_seconds: the
 * stepping loop's wall time. */
EXPORT int cloop_closed_loop(const cloop_fmu *ctrl, const cloop_fmu *plant, size_t v_index,
                             size_t x_index, double x0, size_t n, double h, const double *xd,
                             const double *dxd, double *record, double *loop_seconds,
                             char *err, size_t len)
{
    fmi2CallbackFunctions cb = {quiet_logger, calloc, free, NULL, NULL};
    instance ic, ip;
    fmi2Integer ibuf[64];
    size_t width = ctrl->n_real + ctrl->n_int + ctrl->n_bool + plant->n_real;
    size_t k, nc = ctrl->n_real + ctrl->n_int + ctrl->n_bool;
    double in_c[3], v, x = x0, start;
    int rc = -1;
    memset(&ic, 0, sizeof ic);
    memset(&ip, 0, sizeof ip);
    if (ctrl->n_int + ctrl->n_bool > 64 || plant->n_int + plant->n_bool > 0
        || ctrl->n_in != 3 || plant->n_in != 1) {
        snprintf(err, len, "cloop: unexpected FMU interface");
        return -1;
    }
    if (open_instance(ctrl, &ic, &cb, h * (double)n, err, len)
        || open_instance(plant, &ip, &cb, h * (double)n, err, len))
        goto done;
    in_c[0] = x, in_c[1] = xd[0], in_c[2] = dxd[0];
    if (finish_init(ctrl, &ic, in_c, err, len) || read_outputs(ctrl, &ic, record, ibuf))
        goto done;
    v = record[v_index];
    if (finish_init(plant, &ip, &v, err, len) || read_outputs(plant, &ip, record + nc, ibuf))
        goto done;
    x = record[nc + x_index];
    start = now();
    for (k = 0; k < n; k++) {
        double t = h * (double)k, *row = record + (k + 1) * width;
        in_c[0] = x, in_c[1] = xd[k], in_c[2] = dxd[k];
        if (ic.set_real(ic.c, ctrl->in_vr, 3, in_c) > fmi2Warning
            || ic.do_step(ic.c, t, h, fmi2True) > fmi2Warning
            || read_outputs(ctrl, &ic, row, ibuf)) {
            fail(err, len, "a step", ctrl->name);
            goto done;
        }
        v = row[v_index];
        if (ip.set_real(ip.c, plant->in_vr, 1, &v) > fmi2Warning
            || ip.do_step(ip.c, t, h, fmi2True) > fmi2Warning
            || read_outputs(plant, &ip, row + nc, ibuf)) {
            fail(err, len, "a step", plant->name);
            goto done;
        }
        x = row[nc + x_index];
    }
    *loop_seconds = now() - start;
    rc = 0;
done:
    if (ip.c)
        ip.free_instance(ip.c);
    if (ic.c)
        ic.free_instance(ic.c);
    if (ip.lib)
        close_library(ip.lib);
    if (ic.lib)
        close_library(ic.lib);
    return rc;
}
