/* closed_loop_host.c: a minimal FMI 2.0 co-simulation master for the binary-portability
 * test (tests/test_windows_wine.py). It loads the controller and the actuator binaries
 * given on the command line, runs the README's closed loop (x_d = 5 sin t, ideal sensor)
 * with a fixed step and prints t, x, v, e per step with 17 significant digits. The same
 * source is compiled natively (linux64 binaries) and for x86_64-windows-gnu (run under
 * wine with the win64 DLLs); the test compares the two outputs.
 *
 * usage: closed_loop_host CONTROLLER_LIB CONTROLLER_GUID PLANT_LIB PLANT_GUID STOP STEP
 *        VR_CX VR_CXD VR_CDXD VR_CV VR_CE VR_CMODE VR_PV VR_PX VR_PX0
 * (value references: controller x, xd, dxd, v, e, mode; plant v, x, x0) */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

#if defined(_WIN32)
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(Library lib, const char *name) { return (void *)(size_t)GetProcAddress(lib, name); }
#else
#include <dlfcn.h>
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(Library lib, const char *name) { return dlsym(lib, name); }
#endif

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2Component c;
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void fail(const char *what)
{
    fprintf(stderr, "closed_loop_host: %s\n", what);
    exit(1);
}

#define LOAD(f, field, name)                                   \
    do {                                                       \
        *(void **)(&(f)->field) = symbol(lib, name);           \
        if (!(f)->field) fail("missing function " name);       \
    } while (0)

static void load(Fmu *f, const char *path, const char *guid, const char *instance,
                 const fmi2CallbackFunctions *cb)
{
    Library lib = open_library(path);
    if (!lib) fail(path);
    LOAD(f, instantiate, "fmi2Instantiate");
    LOAD(f, setup_experiment, "fmi2SetupExperiment");
    LOAD(f, enter_init, "fmi2EnterInitializationMode");
    LOAD(f, exit_init, "fmi2ExitInitializationMode");
    LOAD(f, set_real, "fmi2SetReal");
    LOAD(f, set_integer, "fmi2SetInteger");
    LOAD(f, get_real, "fmi2GetReal");
    LOAD(f, do_step, "fmi2DoStep");
    LOAD(f, terminate, "fmi2Terminate");
    LOAD(f, free_instance, "fmi2FreeInstance");
    f->c = f->instantiate(instance, fmi2CoSimulation, guid, "file:///", cb, fmi2False, fmi2False);
    if (!f->c) fail("fmi2Instantiate failed");
}

static void check(fmi2Status s, const char *what)
{
    if (s > fmi2Warning) fail(what);
}

int main(int argc, char **argv)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    Fmu ctrl, plant;
    fmi2ValueReference vr[9];
    double stop, h, t = 0.0, x, v, e, in[3];
    long k, n;
    int i;
    fmi2Integer mode = 1;

    if (argc != 16) fail("usage: CONTROLLER_LIB GUID PLANT_LIB GUID STOP STEP and 9 value references");
    stop = atof(argv[5]);
    h = atof(argv[6]);
    for (i = 0; i < 9; i++) vr[i] = (fmi2ValueReference)strtoul(argv[7 + i], NULL, 10);
    load(&ctrl, argv[1], argv[2], "controller", &cb);
    load(&plant, argv[3], argv[4], "plant", &cb);

    x = 1.8; /* the README's start: plant x0 = controller x = 1.8 um */
    check(ctrl.setup_experiment(ctrl.c, fmi2False, 0.0, 0.0, fmi2True, stop), "controller setup");
    check(plant.setup_experiment(plant.c, fmi2False, 0.0, 0.0, fmi2True, stop), "plant setup");
    check(ctrl.enter_init(ctrl.c), "controller enter init");
    check(plant.enter_init(plant.c), "plant enter init");
    check(ctrl.set_integer(ctrl.c, &vr[5], 1, &mode), "controller mode");
    check(plant.set_real(plant.c, &vr[8], 1, &x), "plant x0");
    in[0] = x; in[1] = 0.0; in[2] = 5.0; /* x, xd = 5 sin 0, dxd = 5 cos 0 */
    check(ctrl.set_real(ctrl.c, vr, 3, in), "controller inputs");
    check(ctrl.exit_init(ctrl.c), "controller exit init");
    check(ctrl.get_real(ctrl.c, &vr[3], 1, &v), "controller v");
    check(plant.set_real(plant.c, &vr[6], 1, &v), "plant v");
    check(plant.exit_init(plant.c), "plant exit init");

    n = (long)floor(stop / h + 0.5);
    for (k = 0; k < n; k++) {
        t = k * h;
        check(plant.get_real(plant.c, &vr[7], 1, &x), "plant x");
        in[0] = x; in[1] = 5.0 * sin(t); in[2] = 5.0 * cos(t);
        check(ctrl.set_real(ctrl.c, vr, 3, in), "controller inputs");
        check(ctrl.do_step(ctrl.c, t, h, fmi2True), "controller step");
        check(ctrl.get_real(ctrl.c, &vr[3], 1, &v), "controller v");
        check(ctrl.get_real(ctrl.c, &vr[4], 1, &e), "controller e");
        check(plant.set_real(plant.c, &vr[6], 1, &v), "plant v");
        check(plant.do_step(plant.c, t, h, fmi2True), "plant step");
        printf("%.17g,%.17g,%.17g,%.17g\n", t + h, x, v, e);
    }
    ctrl.terminate(ctrl.c);
    plant.terminate(plant.c);
    ctrl.free_instance(ctrl.c);
    plant.free_instance(plant.c);
    return 0;
}
