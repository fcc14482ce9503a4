/* inverse.h: the analytic PI inverse (docs/model.md §3) and the exact per-step
 * ASPI inverse v = Pi^-1[u_d] (docs/model.md §4). */
#ifndef ASPI_INVERSE_H
#define ASPI_INVERSE_H

#include "hysteresis.h"

/* Upper bound on iterations of aspi_inverse_solve, whatever the input: the
 * worst-case cost of one step is this many evaluations of Pi_k. */
#define ASPI_INVERSE_MAX_ITER 64

/* Krejci-Kuhnen inverse of the PI part: P^-1[u] = p0_inv u + sum p_inv[i] F_{r_inv[i]}[u].
 * p_inv and r_inv have prm->nPlay entries. */
void aspi_pi_inverse(const AspiParams *prm, double *p0_inv, double *p_inv, double *r_inv);

typedef enum {
    ASPI_INV_EXACT = 0,        /* Pi_k(v) = u_d to rounding */
    ASPI_INV_BELOW = 1,        /* u_d below Pi_k(v_min): v = v_min */
    ASPI_INV_ABOVE = 2,        /* u_d above Pi_k(v_max): v = v_max */
    ASPI_INV_NOT_CONVERGED = 3 /* iteration bound hit: best bracketed v */
} AspiInverseStatus;

typedef struct {
    double v;          /* the solution, always inside [v_min, v_max], never NaN */
    double residual;   /* Pi_k(v) - u_d */
    int iterations;    /* evaluations used, <= ASPI_INVERSE_MAX_ITER */
    AspiInverseStatus status;
} AspiInverseResult;

/* Solves Pi_k(v) = u_d on [v_min, v_max] with the memory frozen (not committed). */
AspiInverseResult aspi_inverse_solve(const AspiParams *prm, const AspiMemory *mem,
                                     double ud, double v_min, double v_max);

/* Solves as above, then commits the memory at the solution. */
AspiInverseResult aspi_inverse_step(const AspiParams *prm, AspiMemory *mem,
                                    double ud, double v_min, double v_max);

#endif
