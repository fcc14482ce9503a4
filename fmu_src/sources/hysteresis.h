/* hysteresis.h: play and shift operators and the ASPI model (docs/model.md §1, §2).
 *
 * The model is split into its memory (play and shift states) and pure functions:
 * "evaluate with frozen memory" gives Pi_k(v), the scalar function the exact inverse
 * solves, and "commit" advances the memory to v. No allocation, no globals. */
#ifndef ASPI_HYSTERESIS_H
#define ASPI_HYSTERESIS_H

#include <stddef.h>

#include "aspi_params.h"

typedef struct {
    double w[ASPI_MAX_PLAY];   /* play memories, initially 0 */
    double s[ASPI_MAX_SHIFT];  /* shift memories, initially 0 */
    double v;                  /* last committed input (warm start of the inverse) */
    double u, slope;           /* with cached: Pi and its right derivative at v with this
                                  memory (the inverse's first point, not evaluated again) */
    int cached;                /* 1 after aspi_commit_cached, else 0 (u, slope 0) */
} AspiMemory;

/* Play F_r: w <- max(v - r, min(v + r, w)); returns the new w. */
static inline double aspi_play(double w, double v, double r)
{
    double lo = v - r, hi = v + r;
    return w < lo ? lo : (w > hi ? hi : w);
}

/* Shift Psi_c: s <- max(c v, min(v, s)); returns the new s. */
static inline double aspi_shift(double s, double v, double c)
{
    double m = v < s ? v : s;
    double cv = c * v;
    return cv > m ? cv : m;
}

/* Stop E_r (for the compensation error): e_r(v) = min(r, max(-r, v)). */
static inline double aspi_stop(double v, double r)
{
    return v > r ? r : (v < -r ? -r : v);
}

/* 0 when mem is a memory the model can reach (docs/fmu-state.md, invariant A2): every
 * play in use within r_i of the last committed input v, every shift in use at its fixed
 * point for v, the slots beyond nPlay/nShift 0, |v| <= ASPI_PARAM_LIMIT. Otherwise 1 and
 * msg names the first inconsistent memory. prm must have passed aspi_params_check. */
int aspi_memory_check(const AspiParams *prm, const AspiMemory *mem, char *msg, size_t msg_size);

/* All memories to 0 (the initial state of the paper). */
void aspi_memory_reset(AspiMemory *mem);

/* Pi_k(v): the model output if the input moved to v now, memory left unchanged. */
double aspi_eval(const AspiParams *prm, const AspiMemory *mem, double v);

/* Same, also writing the right derivative dPi_k/dv at v into *slope. */
double aspi_eval_slope(const AspiParams *prm, const AspiMemory *mem, double v, double *slope);

/* H part alone with frozen memory: R1 sat((sum q_j Psi_j + g(v)) / R1). */
double aspi_eval_shift_part(const AspiParams *prm, const AspiMemory *mem, double v);

/* Moves the memory to v and returns Pi[v] (= aspi_eval at v before the move). */
double aspi_commit(const AspiParams *prm, AspiMemory *mem, double v);

/* Same, and caches Pi and its right derivative at v with the new memory in it (u, slope,
 * cached): aspi_inverse_solve then starts from them without evaluating Pi there. */
double aspi_commit_cached(const AspiParams *prm, AspiMemory *mem, double v);

/* Regressor row of docs/model.md §6 at the committed memory (call after
 * aspi_commit(prm, mem, v)): out = [v, F_r1..F_rn, Psi_c1..Psi_cm, -v^2, 1],
 * length 1 + nPlay + nShift + 2. Returns that length. */
int aspi_regressors(const AspiParams *prm, const AspiMemory *mem, double v, double *out);

#endif
