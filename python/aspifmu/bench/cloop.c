/* The C floor of the co-simulation benchmark (python -m aspifmu.bench): the closed loop of
 * fmi2_loop.h, which makes the fmi2 calls aspifmu.cosim makes, with every output recorded
 * in one row of doubles per communication point and only the stepping loop timed (a
 * monotonic clock around fmi2_loop_run). Compiled at benchmark time, with fmi2_loop.c,
 * into a shared library called through ctypes (cloop.py). */
#if !defined(_WIN32)
#define _POSIX_C_SOURCE 200809L
#endif

#include <stdlib.h>
#include <string.h>

#include "fmi2_loop.h"

#if defined(_WIN32)
#include <windows.h>
#define EXPORT __declspec(dllexport)
static double now(void)
{
    LARGE_INTEGER f, c;
    QueryPerformanceFrequency(&f);
    QueryPerformanceCounter(&c);
    return (double)c.QuadPart / (double)f.QuadPart;
}
#else
#include <time.h>
#define EXPORT __attribute__((visibility("default")))
static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#endif

/* The closed loop over n steps of h from t = 0: ctrl's Real inputs are (x, xd, dxd), the
 * plant's (v); v is ctrl's Real output v_index, x the plant's Real output x_index; x0 is
 * the controller's x before the plant has stepped. record: (n + 1) rows of all of ctrl's
 * outputs, then the plant's. Returns 0, or -1 with err filled; *loop_seconds: the
 * stepping loop's wall time. */
EXPORT int cloop_closed_loop(const fmi2_loop_fmu *ctrl, const fmi2_loop_fmu *plant,
                             size_t v_index, size_t x_index, double x0, size_t n, double h,
                             const double *xd, const double *dxd, double *record,
                             double *loop_seconds, char *err, size_t len)
{
    fmi2CallbackFunctions cb = {fmi2_loop_quiet_logger, calloc, free, NULL, NULL};
    fmi2_loop loop;
    double start;
    int rc = fmi2_loop_open(&loop, ctrl, plant, v_index, x_index, &cb, h * (double)n, 0, x0,
                            xd[0], dxd[0], err, len);
    if (rc == 0) {
        memcpy(record, loop.row, loop.width * sizeof *record);
        start = now();
        rc = fmi2_loop_run(&loop, n, h, xd, dxd, record, NULL);
        *loop_seconds = now() - start;
    }
    fmi2_loop_close(&loop);
    return rc;
}
