/* fmi2_loop.h: the README's closed loop (a controller FMU, then a plant FMU, Gauss-Seidel,
 * fixed step) over the FMUs' own binaries, written once for every C host of the project:
 *
 *   cloop.c                      the benchmark's C floor (a shared library for ctypes)
 *   tests/c/closed_loop_host.c   the win64-under-wine test's program
 *   tools/closed_loop.c          tools/step_budget.py's program (callgrind)
 *
 * It lives beside cloop.c because the benchmark compiles it from the installed package
 * (package data of aspifmu.bench); the other two hosts compile it from there too.
 *
 * fmi2_loop_open loads both binaries and makes the calls aspifmu.cosim makes before its
 * loop: for each FMU fmi2Instantiate, the start values, fmi2SetupExperiment and
 * fmi2EnterInitializationMode; then the controller's inputs (x0, xd[0], dxd[0]),
 * fmi2ExitInitializationMode and its outputs, the plant's input v and
 * fmi2ExitInitializationMode and its outputs (or the plant first: plant_first below).
 * fmi2_loop_run then makes per macro step
 *
 *   controller: fmi2SetReal(x, xd, dxd), fmi2DoStep, fmi2GetReal/Integer/Boolean(outputs)
 *   plant:      fmi2SetReal(v), fmi2DoStep, fmi2GetReal(outputs)
 *
 * What differs between the hosts (what is read, what is kept, what happens around each
 * fmi2DoStep) is data and callbacks, so the loop holds no global state and no clock. */
#ifndef ASPIFMU_FMI2_LOOP_H
#define ASPIFMU_FMI2_LOOP_H

#include <stddef.h>

#include "fmi2FunctionTypes.h"

/* The outputs of one row (both FMUs); a host's scratch row has this many doubles. */
#define FMI2_LOOP_MAX_OUTPUTS 64

/* One FMU of the loop: where its binary is, how to instantiate it, its start values, the
 * Real inputs set every step (in this order) and the outputs read every step. The
 * benchmark fills it from Python (cloop.py mirrors this layout field for field). */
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
} fmi2_loop_fmu;

/* One loaded and instantiated FMU (library is the platform's module handle). */
typedef struct {
    const fmi2_loop_fmu *fmu;
    void *library;
    fmi2Component c;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2DoStepTYPE *do_step;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
} fmi2_loop_instance;

/* The loop. A row of outputs is the controller's (Reals, Integers, Booleans, as doubles),
 * then the plant's Reals: width doubles. v is the controller's Real output v_index, x the
 * plant's Real output x_index. */
typedef struct {
    fmi2_loop_instance ctrl, plant;
    size_t v_index, x_index, n_ctrl, width;
    double ctrl_in[3];                       /* x, xd, dxd of the step being made */
    double row[FMI2_LOOP_MAX_OUTPUTS];       /* the latest row when nothing is recorded */
    fmi2Integer ibuf[FMI2_LOOP_MAX_OUTPUTS]; /* Integer and Boolean outputs as read */
    char *err;
    size_t err_len;
} fmi2_loop;

/* What a host does around the loop's calls; any callback may be NULL. */
typedef struct {
    void *user;
    /* right before (after = 0) and right after (after = 1) the fmi2DoStep of macro step k
     * of the controller (plant = 0) or of the plant (plant = 1) */
    void (*around_step)(void *user, int plant, int after, size_t k);
    /* after macro step k: the row of outputs at t = (k + 1) h; loop->ctrl_in holds the
     * controller's inputs of the step */
    void (*after_step)(void *user, const fmi2_loop *loop, size_t k, const double *row);
} fmi2_loop_hooks;

/* Loads, instantiates and initialises both FMUs for a run to stop; the initial outputs
 * are in loop->row. plant_first 0 is aspifmu.cosim's order (the controller leaves
 * initialisation first, with x = x0, then the plant with the controller's v);
 * plant_first 1 lets the plant leave it first with its start inputs and gives the
 * controller the plant's initial x instead of x0 (tools/step_budget.py's order, kept so
 * that its instruction counts stay comparable with the ones it printed before). Returns 0,
 * or -1 with err (err_len bytes) saying what failed; call fmi2_loop_close in either case. */
int fmi2_loop_open(fmi2_loop *loop, const fmi2_loop_fmu *ctrl, const fmi2_loop_fmu *plant,
                   size_t v_index, size_t x_index, const fmi2CallbackFunctions *callbacks,
                   double stop, int plant_first, double x0, double xd0, double dxd0,
                   char *err, size_t err_len);

/* n macro steps of h from t = 0 with the reference xd[k], dxd[k]; x of the first step is
 * the plant's initial output. record: NULL, or rows 1..n of a (n + 1) x width array
 * (row 0 is the caller's: loop->row after fmi2_loop_open). hooks may be NULL. Returns 0,
 * or -1 with the error. */
int fmi2_loop_run(fmi2_loop *loop, size_t n, double h, const double *xd, const double *dxd,
                  double *record, const fmi2_loop_hooks *hooks);

/* Frees both instances and unloads both binaries (safe after a failed open). */
void fmi2_loop_close(fmi2_loop *loop);

/* Loggers for fmi2CallbackFunctions: one that drops every message (timed runs), one that
 * prints each to stderr (the standalone hosts). */
void fmi2_loop_quiet_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                            fmi2String category, fmi2String message, ...);
void fmi2_loop_stderr_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                             fmi2String category, fmi2String message, ...);

#endif
