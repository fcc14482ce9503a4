/* closed_loop.c: the README's closed loop (paper model, x(0) = 1.8 um, xd = 5 sin t, 45 s at
 * h = 1e-3, Gauss-Seidel: controller then actuator) calling both FMUs' fmi2 functions
 * directly, for counting the instructions of fmi2DoStep under callgrind (tools/step_budget.py).
 *
 *   closed_loop ACT.so CTRL.so SENSOR MEASURE [CANDIDATES]
 *
 * SENSOR 1 sets the experiment's sensor (sensorResolution 0.03553, noiseStd 0.01). MEASURE is
 * "none" (native run: prints, per step, the controller's inverseEvaluations), "actuator" or
 * "controller": callgrind collects only inside that FMU's fmi2DoStep (client requests), and
 * the steps listed in CANDIDATES (one index per line) are dumped one by one. */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <valgrind/callgrind.h>

#include "fmi2Functions.h"

typedef struct {
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2DoStepTYPE *do_step;
    fmi2FreeInstanceTYPE *free_instance;
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    fprintf(stderr, "[%s] %d %s: %s\n", name, (int)status, category, message);
}

static void *sym(void *lib, const char *name)
{
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "closed_loop: %s not found\n", name);
        exit(2);
    }
    return p;
}

static void load(Fmu *f, const char *path, const char *guid)
{
    static const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        fprintf(stderr, "closed_loop: %s\n", dlerror());
        exit(2);
    }
    f->instantiate = (fmi2InstantiateTYPE *)sym(f->lib, "fmi2Instantiate");
    f->setup = (fmi2SetupExperimentTYPE *)sym(f->lib, "fmi2SetupExperiment");
    f->enter = (fmi2EnterInitializationModeTYPE *)sym(f->lib, "fmi2EnterInitializationMode");
    f->exit_init = (fmi2ExitInitializationModeTYPE *)sym(f->lib, "fmi2ExitInitializationMode");
    f->set_real = (fmi2SetRealTYPE *)sym(f->lib, "fmi2SetReal");
    f->get_real = (fmi2GetRealTYPE *)sym(f->lib, "fmi2GetReal");
    f->get_integer = (fmi2GetIntegerTYPE *)sym(f->lib, "fmi2GetInteger");
    f->do_step = (fmi2DoStepTYPE *)sym(f->lib, "fmi2DoStep");
    f->free_instance = (fmi2FreeInstanceTYPE *)sym(f->lib, "fmi2FreeInstance");
    f->c = f->instantiate("loop", fmi2CoSimulation, guid, "", &cb, fmi2False, fmi2False);
    if (!f->c) exit(2);
}

static void check(fmi2Status s, const char *what, long k)
{
    if (s > fmi2Warning) {
        fprintf(stderr, "closed_loop: %s failed at step %ld\n", what, k);
        exit(1);
    }
}

int main(int argc, char **argv)
{
    /* value references (fmu_src/<Id>/model.c) */
    const fmi2ValueReference A_V = 0, A_X = 10, A_TAU = 600, A_X0 = 601, A_RES = 602, A_NOISE = 603;
    const fmi2ValueReference C_IN[3] = {0, 1, 2}, C_V = 10, C_EVALS = 10;
    const double h = 1e-3, T = 45.0;
    const long n = (long)(T / h + 0.5);
    Fmu act, ctrl;
    int sensor, measure;
    char *is_candidate;
    long k;
    double x;
    if (argc < 5) {
        fprintf(stderr, "usage: closed_loop ACT.so CTRL.so SENSOR none|actuator|controller [CANDIDATES]\n");
        return 2;
    }
    sensor = atoi(argv[3]);
    measure = strcmp(argv[4], "actuator") == 0 ? 1 : (strcmp(argv[4], "controller") == 0 ? 2 : 0);
    is_candidate = calloc((size_t)n, 1);
    if (argc > 5) {
        FILE *fp = fopen(argv[5], "r");
        long i;
        while (fp && fscanf(fp, "%ld", &i) == 1)
            if (i >= 0 && i < n) is_candidate[i] = 1;
        if (fp) fclose(fp);
    }
    load(&act, argv[1], "{b7d3c2a4-6e1f-4a58-9c0d-2f8e7a1b3c95}");
    load(&ctrl, argv[2], "{5f0c6b7e-2d1a-4c8e-9a37-3c1e6d0b2a41}");
    {
        const fmi2ValueReference vr[4] = {A_TAU, A_X0, A_RES, A_NOISE};
        const fmi2Real val[4] = {0.1, 1.8, sensor ? 0.03553 : 0.0, sensor ? 0.01 : 0.0};
        check(act.set_real(act.c, vr, 4, val), "actuator start values", -1);
    }
    check(act.setup(act.c, fmi2False, 0.0, 0.0, fmi2True, T), "actuator setup", -1);
    check(act.enter(act.c), "actuator enter", -1);
    check(act.exit_init(act.c), "actuator exit", -1);
    check(act.get_real(act.c, &A_X, 1, &x), "actuator x", -1);
    {
        const fmi2Real in[3] = {x, 0.0, 5.0};
        check(ctrl.set_real(ctrl.c, C_IN, 3, in), "controller inputs", -1);
    }
    check(ctrl.setup(ctrl.c, fmi2False, 0.0, 0.0, fmi2True, T), "controller setup", -1);
    check(ctrl.enter(ctrl.c), "controller enter", -1);
    check(ctrl.exit_init(ctrl.c), "controller exit", -1);
    for (k = 0; k < n; k++) {
        const double t = k * h;
        const fmi2Real in[3] = {x, 5.0 * sin(t), 5.0 * cos(t)};
        double v;
        int cand = measure && is_candidate[k];
        check(ctrl.set_real(ctrl.c, C_IN, 3, in), "controller inputs", k);
        if (cand && measure == 2) CALLGRIND_DUMP_STATS_AT("bulk");
        if (measure == 2) CALLGRIND_TOGGLE_COLLECT;
        check(ctrl.do_step(ctrl.c, t, h, fmi2True), "controller step", k);
        if (measure == 2) CALLGRIND_TOGGLE_COLLECT;
        if (cand && measure == 2) CALLGRIND_DUMP_STATS_AT("candidate");
        check(ctrl.get_real(ctrl.c, &C_V, 1, &v), "controller v", k);
        if (measure == 0) {
            fmi2Integer evals;
            check(ctrl.get_integer(ctrl.c, &C_EVALS, 1, &evals), "controller evaluations", k);
            printf("%ld %d\n", k, (int)evals);
        }
        check(act.set_real(act.c, &A_V, 1, &v), "actuator v", k);
        if (cand && measure == 1) CALLGRIND_DUMP_STATS_AT("bulk");
        if (measure == 1) CALLGRIND_TOGGLE_COLLECT;
        check(act.do_step(act.c, t, h, fmi2True), "actuator step", k);
        if (measure == 1) CALLGRIND_TOGGLE_COLLECT;
        if (cand && measure == 1) CALLGRIND_DUMP_STATS_AT("candidate");
        check(act.get_real(act.c, &A_X, 1, &x), "actuator x", k);
    }
    if (measure) CALLGRIND_DUMP_STATS_AT("bulk");
    act.free_instance(act.c);
    ctrl.free_instance(ctrl.c);
    free(is_candidate);
    return 0;
}
