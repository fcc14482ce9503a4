/* fmi2_loop.c: the closed loop of fmi2_loop.h (loading, instantiation, start values,
 * initialisation and the Gauss-Seidel step), for Linux, macOS and Windows. */
#if !defined(_WIN32)
#define _POSIX_C_SOURCE 200809L
#endif

#include "fmi2_loop.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#if defined(_WIN32)
#include <windows.h>
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *lib, const char *name)
{
    return (void *)(size_t)GetProcAddress((HMODULE)lib, name);
}
static void close_library(void *lib) { FreeLibrary((HMODULE)lib); }
#else
#include <dlfcn.h>
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *lib, const char *name) { return dlsym(lib, name); }
static void close_library(void *lib) { dlclose(lib); }
#endif

void fmi2_loop_quiet_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                            fmi2String category, fmi2String message, ...)
{
    (void)env, (void)name, (void)status, (void)category, (void)message;
}

void fmi2_loop_stderr_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                             fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static int fail(fmi2_loop *loop, const fmi2_loop_fmu *f, const char *what)
{
    snprintf(loop->err, loop->err_len, "%s: %s failed", f->name, what);
    return -1;
}

/* ISO C has no conversion from void * to a function pointer; POSIX and Windows guarantee
 * that a symbol's address survives one through the object representation. */
#define LOAD(field, fname)                                                                 \
    do {                                                                                   \
        *(void **)(&inst->field) = symbol(inst->library, fname);                           \
        if (!inst->field)                                                                  \
            return fail(loop, f, "looking up " fname);                                     \
    } while (0)

/* Up to fmi2EnterInitializationMode: the binary, its functions, the instance, the start
 * values (before fmi2SetupExperiment, as aspifmu.cosim sets them) and the experiment. */
static int open_instance(fmi2_loop *loop, fmi2_loop_instance *inst, const fmi2_loop_fmu *f,
                         const fmi2CallbackFunctions *cb, double stop)
{
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    size_t j;
    inst->fmu = f;
    inst->library = open_library(f->library);
    if (!inst->library)
        return fail(loop, f, "loading the binary");
    LOAD(free_instance, "fmi2FreeInstance");
    LOAD(set_real, "fmi2SetReal");
    LOAD(set_integer, "fmi2SetInteger");
    LOAD(set_boolean, "fmi2SetBoolean");
    LOAD(get_real, "fmi2GetReal");
    LOAD(get_integer, "fmi2GetInteger");
    LOAD(get_boolean, "fmi2GetBoolean");
    LOAD(do_step, "fmi2DoStep");
    LOAD(enter_init, "fmi2EnterInitializationMode");
    LOAD(exit_init, "fmi2ExitInitializationMode");
    *(void **)(&instantiate) = symbol(inst->library, "fmi2Instantiate");
    *(void **)(&setup) = symbol(inst->library, "fmi2SetupExperiment");
    if (!instantiate || !setup)
        return fail(loop, f, "looking up fmi2Instantiate/fmi2SetupExperiment");
    inst->c = instantiate(f->name, fmi2CoSimulation, f->guid, f->resources, cb, fmi2False,
                          fmi2False);
    if (!inst->c)
        return fail(loop, f, "fmi2Instantiate");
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
            return fail(loop, f, "setting a start value");
    }
    if (setup(inst->c, fmi2False, 0.0, 0.0, fmi2True, stop) > fmi2Warning)
        return fail(loop, f, "fmi2SetupExperiment");
    if (inst->enter_init(inst->c) > fmi2Warning)
        return fail(loop, f, "fmi2EnterInitializationMode");
    return 0;
}

/* Every output of the instance into row (Reals, then Integers, then Booleans as doubles). */
static int read_outputs(fmi2_loop *loop, const fmi2_loop_instance *inst, double *row)
{
    const fmi2_loop_fmu *f = inst->fmu;
    size_t j;
    if (inst->get_real(inst->c, f->real_vr, f->n_real, row) > fmi2Warning)
        return -1;
    if (f->n_int && inst->get_integer(inst->c, f->int_vr, f->n_int, loop->ibuf) > fmi2Warning)
        return -1;
    if (f->n_bool
        && inst->get_boolean(inst->c, f->bool_vr, f->n_bool, loop->ibuf + f->n_int) > fmi2Warning)
        return -1;
    for (j = 0; j < f->n_int + f->n_bool; j++)
        row[f->n_real + j] = (double)loop->ibuf[j];
    return 0;
}

/* fmi2ExitInitializationMode with the inputs in (NULL: their start values), then the
 * initial outputs into row. */
static int finish_init(fmi2_loop *loop, const fmi2_loop_instance *inst, const double *in,
                       double *row)
{
    const fmi2_loop_fmu *f = inst->fmu;
    if ((in && inst->set_real(inst->c, f->in_vr, f->n_in, in) > fmi2Warning)
        || inst->exit_init(inst->c) > fmi2Warning)
        return fail(loop, f, "fmi2ExitInitializationMode");
    if (read_outputs(loop, inst, row))
        return fail(loop, f, "reading the initial outputs");
    return 0;
}

int fmi2_loop_open(fmi2_loop *loop, const fmi2_loop_fmu *ctrl, const fmi2_loop_fmu *plant,
                   size_t v_index, size_t x_index, const fmi2CallbackFunctions *callbacks,
                   double stop, int plant_first, double x0, double xd0, double dxd0,
                   char *err, size_t err_len)
{
    double v;
    memset(loop, 0, sizeof *loop);
    loop->err = err, loop->err_len = err_len;
    loop->v_index = v_index, loop->x_index = x_index;
    loop->n_ctrl = ctrl->n_real + ctrl->n_int + ctrl->n_bool;
    loop->width = loop->n_ctrl + plant->n_real;
    /* the loop feeds x, xd, dxd to the controller and v to the plant, and reads only Reals
     * of the plant; the scratch row bounds the rest */
    if (ctrl->n_in != 3 || plant->n_in != 1 || plant->n_int + plant->n_bool > 0
        || loop->width > FMI2_LOOP_MAX_OUTPUTS || v_index >= ctrl->n_real
        || x_index >= plant->n_real) {
        snprintf(err, err_len, "fmi2_loop: unexpected FMU interface");
        return -1;
    }
    if (open_instance(loop, &loop->ctrl, ctrl, callbacks, stop)
        || open_instance(loop, &loop->plant, plant, callbacks, stop))
        return -1;
    loop->ctrl_in[0] = x0, loop->ctrl_in[1] = xd0, loop->ctrl_in[2] = dxd0;
    if (plant_first) {
        if (finish_init(loop, &loop->plant, NULL, loop->row + loop->n_ctrl))
            return -1;
        loop->ctrl_in[0] = loop->row[loop->n_ctrl + x_index];
        return finish_init(loop, &loop->ctrl, loop->ctrl_in, loop->row);
    }
    if (finish_init(loop, &loop->ctrl, loop->ctrl_in, loop->row))
        return -1;
    v = loop->row[v_index];
    return finish_init(loop, &loop->plant, &v, loop->row + loop->n_ctrl);
}

/* One FMU's half of a macro step: its Real inputs, fmi2DoStep between the host's hooks,
 * every output into row. */
static int step_instance(fmi2_loop *loop, const fmi2_loop_instance *inst, const double *in,
                         double t, double h, double *row, const fmi2_loop_hooks *hooks,
                         int plant, size_t k)
{
    if (inst->set_real(inst->c, inst->fmu->in_vr, inst->fmu->n_in, in) > fmi2Warning)
        return -1;
    if (hooks && hooks->around_step)
        hooks->around_step(hooks->user, plant, 0, k);
    if (inst->do_step(inst->c, t, h, fmi2True) > fmi2Warning)
        return -1;
    if (hooks && hooks->around_step)
        hooks->around_step(hooks->user, plant, 1, k);
    return read_outputs(loop, inst, row);
}

static int step_failed(fmi2_loop *loop, const fmi2_loop_instance *inst, size_t k)
{
    snprintf(loop->err, loop->err_len, "%s: step %lu failed", inst->fmu->name, (unsigned long)k);
    return -1;
}

int fmi2_loop_run(fmi2_loop *loop, size_t n, double h, const double *xd, const double *dxd,
                  double *record, const fmi2_loop_hooks *hooks)
{
    const size_t nc = loop->n_ctrl;
    double x = loop->row[nc + loop->x_index], v;
    size_t k;
    for (k = 0; k < n; k++) {
        double t = h * (double)k, *row = record ? record + (k + 1) * loop->width : loop->row;
        loop->ctrl_in[0] = x, loop->ctrl_in[1] = xd[k], loop->ctrl_in[2] = dxd[k];
        if (step_instance(loop, &loop->ctrl, loop->ctrl_in, t, h, row, hooks, 0, k))
            return step_failed(loop, &loop->ctrl, k);
        v = row[loop->v_index];
        if (step_instance(loop, &loop->plant, &v, t, h, row + nc, hooks, 1, k))
            return step_failed(loop, &loop->plant, k);
        if (hooks && hooks->after_step)
            hooks->after_step(hooks->user, loop, k, row);
        x = row[nc + loop->x_index];
    }
    return 0;
}

void fmi2_loop_close(fmi2_loop *loop)
{
    fmi2_loop_instance *inst[2];
    int j;
    inst[0] = &loop->plant, inst[1] = &loop->ctrl;
    for (j = 0; j < 2; j++) {
        if (inst[j]->c)
            inst[j]->free_instance(inst[j]->c);
        if (inst[j]->library)
            close_library(inst[j]->library);
        inst[j]->c = NULL, inst[j]->library = NULL;
    }
}
