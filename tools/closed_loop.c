/* closed_loop.c: the README's closed loop (paper model, x(0) = 1.8 um, xd = 5 sin t, 45 s at
 * h = 1e-3, Gauss-Seidel: controller then actuator) over the loop every C host shares
 * (python/aspifmu/bench/fmi2_loop.c), for counting the instructions of fmi2DoStep under
 * callgrind (tools/step_budget.py).
 *
 *   closed_loop ACT.so CTRL.so SENSOR MEASURE [CANDIDATES]
 *
 * SENSOR 1 sets the experiment's sensor (sensorResolution 0.03553, noiseStd 0.01). MEASURE is
 * "none" (native run: prints, per step, the controller's inverseEvaluations), "actuator" or
 * "controller": callgrind collects only inside that FMU's fmi2DoStep (client requests in the
 * loop's hooks, so the host's own work is never collected), and the steps listed in
 * CANDIDATES (one index per line) are dumped one by one. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <valgrind/callgrind.h>

#include "fmi2_loop.h"

typedef struct {
    int measure; /* 0 none, 1 the actuator (the loop's plant), 2 the controller */
    const char *is_candidate;
} Budget;

/* Collection on exactly over the measured FMU's fmi2DoStep; a candidate step gets a dump of
 * its own ("candidate"), the steps since the last one go into a "bulk" dump. */
static void around_step(void *user, int plant, int after, size_t k)
{
    const Budget *b = user;
    if (b->measure != (plant ? 1 : 2))
        return;
    if (!after && b->is_candidate[k])
        CALLGRIND_DUMP_STATS_AT("bulk");
    CALLGRIND_TOGGLE_COLLECT;
    if (after && b->is_candidate[k])
        CALLGRIND_DUMP_STATS_AT("candidate");
}

/* the row: the controller's v and inverseEvaluations, then the actuator's x */
static void print_evaluations(void *user, const fmi2_loop *loop, size_t k, const double *row)
{
    (void)user, (void)loop;
    printf("%lu %d\n", (unsigned long)k, (int)row[1]);
}

int main(int argc, char **argv)
{
    /* value references (fmu_src/<Id>/modelDescription.xml) */
    const unsigned A_V = 0, A_X = 10, A_START[4] = {600, 601, 602, 603}; /* tau x0 res noise */
    const unsigned C_IN[3] = {0, 1, 2}, C_V = 10, C_EVALS = 10;
    const int A_START_TYPE[4] = {0, 0, 0, 0};
    const double h = 1e-3, T = 45.0, x0 = 1.8;
    const size_t n = (size_t)(T / h + 0.5);
    fmi2CallbackFunctions cb = {fmi2_loop_stderr_logger, calloc, free, NULL, NULL};
    fmi2_loop_fmu act, ctrl;
    fmi2_loop_hooks hooks = {NULL, around_step, NULL};
    fmi2_loop loop;
    Budget budget;
    double a_start[4], *xd, *dxd;
    char *is_candidate, err[256];
    size_t k;
    int sensor, rc;
    if (argc < 5) {
        fprintf(stderr, "usage: closed_loop ACT.so CTRL.so SENSOR none|actuator|controller [CANDIDATES]\n");
        return 2;
    }
    sensor = atoi(argv[3]);
    budget.measure = strcmp(argv[4], "actuator") == 0 ? 1 : (strcmp(argv[4], "controller") == 0 ? 2 : 0);
    is_candidate = calloc(n, 1);
    xd = malloc((n + 1) * sizeof *xd);
    dxd = malloc((n + 1) * sizeof *dxd);
    if (!is_candidate || !xd || !dxd) {
        fprintf(stderr, "closed_loop: out of memory\n");
        return 2;
    }
    if (argc > 5) {
        FILE *fp = fopen(argv[5], "r");
        long i;
        while (fp && fscanf(fp, "%ld", &i) == 1)
            if (i >= 0 && (size_t)i < n) is_candidate[i] = 1;
        if (fp) fclose(fp);
    }
    budget.is_candidate = is_candidate;
    hooks.user = &budget;
    if (!budget.measure)
        hooks.after_step = print_evaluations;
    for (k = 0; k <= n; k++)
        xd[k] = 5.0 * sin(h * (double)k), dxd[k] = 5.0 * cos(h * (double)k);

    a_start[0] = 0.1, a_start[1] = x0;
    a_start[2] = sensor ? 0.03553 : 0.0, a_start[3] = sensor ? 0.01 : 0.0;
    memset(&act, 0, sizeof act);
    act.library = argv[1], act.guid = "{b7d3c2a4-6e1f-4a58-9c0d-2f8e7a1b3c95}", act.resources = "";
    act.name = "actuator";
    act.n_start = 4, act.start_vr = A_START, act.start_type = A_START_TYPE, act.start_value = a_start;
    act.n_in = 1, act.in_vr = &A_V;
    act.n_real = 1, act.real_vr = &A_X;
    memset(&ctrl, 0, sizeof ctrl);
    ctrl.library = argv[2], ctrl.guid = "{5f0c6b7e-2d1a-4c8e-9a37-3c1e6d0b2a41}", ctrl.resources = "";
    ctrl.name = "controller";
    ctrl.n_in = 3, ctrl.in_vr = C_IN;
    ctrl.n_real = 1, ctrl.real_vr = &C_V;
    ctrl.n_int = 1, ctrl.int_vr = &C_EVALS;

    /* the actuator leaves initialisation first (plant_first): the order these counts have
     * always been measured in, so that they stay comparable */
    rc = fmi2_loop_open(&loop, &ctrl, &act, 0, 0, &cb, T, 1, x0, xd[0], dxd[0], err, sizeof err);
    if (rc == 0)
        rc = fmi2_loop_run(&loop, n, h, xd, dxd, NULL, &hooks);
    if (budget.measure)
        CALLGRIND_DUMP_STATS_AT("bulk");
    fmi2_loop_close(&loop);
    free(is_candidate);
    free(xd);
    free(dxd);
    if (rc)
        fprintf(stderr, "closed_loop: %s\n", err);
    return rc ? 1 : 0;
}
