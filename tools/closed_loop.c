/* closed_loop.c: the README's closed loop (paper model, xd = A sin(w t), Gauss-Seidel:
 * controller then actuator) over the loop every C host shares
 * (python/aspifmu/bench/fmi2_loop.c), for counting the instructions of fmi2DoStep under
 * callgrind (tools/step_budget.py).
 *
 *   closed_loop ACT.so CTRL.so RUN MEASURE [CANDIDATES]
 *
 * RUN is "T,x0,A,w,sensorResolution,noiseStd" (stop time s, x(0) um, the reference's amplitude
 * um and angular frequency rad/s, the sensor um): tools/step_budget.py passes the paper's run
 * of aspifmu.run; the step, tau and the GUIDs are the FMUs' defaults (aspi_defaults.h). MEASURE is
 * "none" (native run: prints, per step, the controller's inverseEvaluations), "actuator" or
 * "controller": callgrind collects only inside that FMU's fmi2DoStep (client requests in the
 * loop's hooks, so the host's own work is never collected), and the steps listed in
 * CANDIDATES (one index per line) are dumped one by one. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <valgrind/callgrind.h>

#include "aspi_defaults.h"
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
    const double h = ASPI_DEFAULT_STEP;
    double T, x0, amplitude, omega, resolution, noise;
    size_t n;
    fmi2CallbackFunctions cb = {fmi2_loop_stderr_logger, calloc, free, NULL, NULL};
    fmi2_loop_fmu act, ctrl;
    fmi2_loop_hooks hooks = {NULL, around_step, NULL};
    fmi2_loop loop;
    Budget budget;
    double a_start[4], *xd, *dxd;
    char *is_candidate, err[256];
    size_t k;
    int rc;
    if (argc < 5 || sscanf(argv[3], "%lf,%lf,%lf,%lf,%lf,%lf", &T, &x0, &amplitude, &omega,
                           &resolution, &noise) != 6 || !(T > 0.0)) {
        fprintf(stderr, "usage: closed_loop ACT.so CTRL.so T,x0,A,w,sensorResolution,noiseStd "
                "none|actuator|controller [CANDIDATES]\n");
        return 2;
    }
    n = (size_t)(T / h + 0.5);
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
        xd[k] = amplitude * sin(omega * h * (double)k),
        dxd[k] = amplitude * omega * cos(omega * h * (double)k);

    a_start[0] = ASPI_DEFAULT_TAU, a_start[1] = x0;
    a_start[2] = resolution, a_start[3] = noise;
    memset(&act, 0, sizeof act);
    act.library = argv[1], act.guid = ASPI_ACTUATOR_GUID, act.resources = "";
    act.name = "actuator";
    act.n_start = 4, act.start_vr = A_START, act.start_type = A_START_TYPE, act.start_value = a_start;
    act.n_in = 1, act.in_vr = &A_V;
    act.n_real = 1, act.real_vr = &A_X;
    memset(&ctrl, 0, sizeof ctrl);
    ctrl.library = argv[2], ctrl.guid = ASPI_CONTROLLER_GUID, ctrl.resources = "";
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
