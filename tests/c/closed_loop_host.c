/* closed_loop_host.c: a minimal FMI 2.0 co-simulation master for the binary-portability
 * test (tests/test_windows_wine.py). It loads the controller and the actuator binaries
 * given on the command line, runs the README's closed loop (x_d = 5 sin t, ideal sensor,
 * x(0) = 1.8 um) with a fixed step over the loop every C host shares
 * (python/aspifmu/bench/fmi2_loop.c) and prints t + h, x, v, e per step h from t with 17
 * significant digits (x: the controller's input of the step). The same sources are
 * compiled natively (linux64 binaries) and for x86_64-windows-gnu (run under wine with the
 * win64 DLLs); the test compares the two outputs.
 *
 * usage: closed_loop_host CONTROLLER_LIB CONTROLLER_GUID PLANT_LIB PLANT_GUID STOP STEP
 *        VR_CX VR_CXD VR_CDXD VR_CV VR_CE VR_CMODE VR_PV VR_PX VR_PX0
 * (value references: controller x, xd, dxd, v, e, mode; plant v, x, x0) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2_loop.h"

/* the row: the controller's Reals v, e, then the plant's x */
static void print_step(void *user, const fmi2_loop *loop, size_t k, const double *row)
{
    const double *h = user;
    printf("%.17g,%.17g,%.17g,%.17g\n", *h * (double)k + *h, loop->ctrl_in[0], row[0], row[1]);
}

int main(int argc, char **argv)
{
    const double x0 = 1.8; /* the README's start: plant x0 = controller x = 1.8 um */
    const int real = 0, integer = 1;
    const double mode = 1.0;
    fmi2CallbackFunctions cb = {fmi2_loop_stderr_logger, calloc, free, NULL, NULL};
    unsigned vr[9];
    fmi2_loop_fmu ctrl = {0}, plant = {0};
    fmi2_loop_hooks hooks = {NULL, NULL, print_step};
    fmi2_loop loop;
    char err[256];
    double stop, h, *xd, *dxd;
    size_t k, n;
    int i, rc;

    if (argc != 16) {
        fprintf(stderr, "closed_loop_host: usage: CONTROLLER_LIB GUID PLANT_LIB GUID STOP STEP "
                        "and 9 value references\n");
        return 1;
    }
    stop = atof(argv[5]);
    h = atof(argv[6]);
    for (i = 0; i < 9; i++)
        vr[i] = (unsigned)strtoul(argv[7 + i], NULL, 10);
    ctrl.library = argv[1], ctrl.guid = argv[2], ctrl.resources = "file:///";
    ctrl.name = "controller";
    ctrl.n_start = 1, ctrl.start_vr = &vr[5], ctrl.start_type = &integer, ctrl.start_value = &mode;
    ctrl.n_in = 3, ctrl.in_vr = &vr[0];
    ctrl.n_real = 2, ctrl.real_vr = &vr[3]; /* v, e */
    plant.library = argv[3], plant.guid = argv[4], plant.resources = "file:///";
    plant.name = "plant";
    plant.n_start = 1, plant.start_vr = &vr[8], plant.start_type = &real, plant.start_value = &x0;
    plant.n_in = 1, plant.in_vr = &vr[6];
    plant.n_real = 1, plant.real_vr = &vr[7]; /* x */

    n = (size_t)floor(stop / h + 0.5);
    xd = malloc((n + 1) * sizeof *xd);
    dxd = malloc((n + 1) * sizeof *dxd);
    if (!xd || !dxd) {
        fprintf(stderr, "closed_loop_host: out of memory\n");
        return 1;
    }
    for (k = 0; k <= n; k++)
        xd[k] = 5.0 * sin(h * (double)k), dxd[k] = 5.0 * cos(h * (double)k);
    hooks.user = &h;
    rc = fmi2_loop_open(&loop, &ctrl, &plant, 0, 0, &cb, stop, 0, x0, xd[0], dxd[0], err, sizeof err);
    if (rc == 0)
        rc = fmi2_loop_run(&loop, n, h, xd, dxd, NULL, &hooks);
    fmi2_loop_close(&loop);
    free(xd);
    free(dxd);
    if (rc)
        fprintf(stderr, "closed_loop_host: %s\n", err);
    return rc ? 1 : 0;
}
