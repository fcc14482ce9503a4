/* hysteresis.c: the ASPI model Pi[v] = p0 v + sum p_i F_ri[v] + H[v] (docs/model.md §2).
 *
 * One internal routine evaluates Pi_k(v) with the memory frozen, optionally its right
 * derivative and optionally the memory it would move to; eval, slope and commit all go
 * through it, so the value committed is bit-identical to the value the inverse solved for. */
#include "hysteresis.h"

#include <math.h>
#include <stdio.h>

void aspi_memory_reset(AspiMemory *mem)
{
    int i;
    for (i = 0; i < ASPI_MAX_PLAY; ++i) mem->w[i] = 0.0;
    for (i = 0; i < ASPI_MAX_SHIFT; ++i) mem->s[i] = 0.0;
    mem->v = mem->u = mem->slope = 0.0;
    mem->cached = 0;
}

/* Inlined into each caller, which passes constant NULLs for what it does not need, so that
 * the compiler drops those branches from the per-operator loops (the per-step cost). */
#if defined(__GNUC__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

int aspi_memory_check(const AspiParams *prm, const AspiMemory *mem, char *msg, size_t msg_size)
{
    const char *what = NULL;
    double value = mem->v;
    int i, index = 0;
    if (!isfinite(mem->v) || fabs(mem->v) > ASPI_PARAM_LIMIT) what = "last committed input v";
    /* committed memories are fixed points of their operator at v (the same operations as commit) */
    for (i = 0; !what && i < ASPI_MAX_PLAY; ++i)
        if (i < prm->nPlay ? aspi_play(mem->w[i], mem->v, prm->r[i]) != mem->w[i] : mem->w[i] != 0.0) {
            what = "play memory w";
            index = i + 1;
            value = mem->w[i];
        }
    for (i = 0; !what && i < ASPI_MAX_SHIFT; ++i)
        if (i < prm->nShift ? aspi_shift(mem->s[i], mem->v, prm->c[i]) != mem->s[i] : mem->s[i] != 0.0) {
            what = "shift memory s";
            index = i + 1;
            value = mem->s[i];
        }
    if (!what && mem->cached != 0) {
        double slope, u = aspi_eval_slope(prm, mem, mem->v, &slope);
        if (mem->cached != 1 || mem->u != u || mem->slope != slope) {
            what = "cached value and slope at the last committed input v";
            value = mem->u;
        }
    } else if (!what && (mem->u != 0.0 || mem->slope != 0.0)) {
        what = "unused cache (value) at the last committed input v";
        value = mem->u;
    }
    if (!what) return 0;
    if (msg && msg_size > 0) {
        if (index)
            snprintf(msg, msg_size, "hysteresis %s[%d] = %g is not a memory the model reaches with its last "
                     "input v = %g", what, index, value, mem->v);
        else
            snprintf(msg, msg_size, "hysteresis %s = %g is not finite, beyond 1e12 or not Pi there", what,
                     value);
    }
    return 1;
}

/* Right derivative of Psi_c at v with memory s: of max(c v, min(v, s)). */
static ALWAYS_INLINE double shift_slope(double s, double v, double c)
{
    double m = v < s ? v : s;
    double cv = c * v;
    double dm = v < s ? 1.0 : 0.0;
    return cv > m ? c : (cv < m ? dm : (c > dm ? c : dm));
}

/* Right derivative of a play at v with memory w: it moves with v when pushed by its lower
 * edge (w <= v - r) or held by its upper edge (w > v + r). */
static ALWAYS_INLINE int play_moves(double w, double lo, double hi)
{
    return w <= lo || w > hi;
}

/* Shift part before saturation: sum q_j Psi_j + g(v), its right derivative (slope), the
 * memory it moves to (next) and the right derivative at v with that memory (next_slope). */
static ALWAYS_INLINE double shift_sum(const AspiParams *prm, const AspiMemory *mem, double v, double *slope,
                                      AspiMemory *next, double *next_slope)
{
    double y = prm->g2 - prm->g1 * v * v;
    double dy = -2.0 * prm->g1 * v, ndy = dy;
    int j;
    for (j = 0; j < prm->nShift; ++j) {
        double s = mem->s[j], c = prm->c[j];
        double m = v < s ? v : s;
        double cv = c * v;
        double psi = cv > m ? cv : m;
        if (slope) dy += prm->q[j] * shift_slope(s, v, c);
        if (next_slope) ndy += prm->q[j] * shift_slope(psi, v, c);
        if (next) next->s[j] = psi;
        y += prm->q[j] * psi;
    }
    if (slope) *slope = dy;
    if (next_slope) *next_slope = ndy;
    return y;
}

/* R1 sat(y / R1) and its right derivative given dy. */
static ALWAYS_INLINE double saturate(double R1, double y, double dy, double *slope)
{
    if (y >= R1) {
        if (slope) *slope = (y == R1 && dy < 0.0) ? dy : 0.0;
        return R1;
    }
    if (y <= -R1) {
        if (slope) *slope = (y == -R1 && dy > 0.0) ? dy : 0.0;
        return -R1;
    }
    if (slope) *slope = dy;
    return y;
}

/* Pi_k(v) with the memory mem, and optionally its right derivative (slope), the memory it
 * moves to (next, which may be mem itself: each memory is read before it is written) and,
 * with cache, Pi and its right derivative at v with that new memory stored in next (the
 * warm start of the next inverse; the same operations as evaluating them afresh). */
static ALWAYS_INLINE double evaluate(const AspiParams *prm, const AspiMemory *mem, double v, double *slope,
                                     AspiMemory *next, int cache)
{
    double y = prm->p0 * v;
    double dy = prm->p0, ndy = prm->p0;
    double hy, dhy = 0.0, ndhy = 0.0, h, dh = 0.0, ndh = 0.0;
    int i;
    for (i = 0; i < prm->nPlay; ++i) {
        double w = mem->w[i], r = prm->r[i];
        double lo = v - r, hi = v + r;
        double f = w < lo ? lo : (w > hi ? hi : w);
        if (slope && play_moves(w, lo, hi)) dy += prm->p[i];
        if (cache && play_moves(f, lo, hi)) ndy += prm->p[i];
        if (next) next->w[i] = f;
        y += prm->p[i] * f;
    }
    hy = shift_sum(prm, mem, v, slope ? &dhy : 0, next, cache ? &ndhy : 0);
    h = saturate(prm->R1, hy, dhy, slope ? &dh : 0);
    if (slope) *slope = dy + dh;
    if (next) {
        next->v = v;
        next->cached = 0;
    }
    if (cache) {
        saturate(prm->R1, hy, ndhy, &ndh);
        next->u = y + h;
        next->slope = ndy + ndh;
        next->cached = 1;
    }
    return y + h;
}

double aspi_eval(const AspiParams *prm, const AspiMemory *mem, double v)
{
    return evaluate(prm, mem, v, 0, 0, 0);
}

double aspi_eval_slope(const AspiParams *prm, const AspiMemory *mem, double v, double *slope)
{
    return evaluate(prm, mem, v, slope, 0, 0);
}

double aspi_eval_shift_part(const AspiParams *prm, const AspiMemory *mem, double v)
{
    return saturate(prm->R1, shift_sum(prm, mem, v, 0, 0, 0), 0.0, 0);
}

double aspi_commit(const AspiParams *prm, AspiMemory *mem, double v)
{
    return evaluate(prm, mem, v, 0, mem, 0); /* in place */
}

double aspi_commit_cached(const AspiParams *prm, AspiMemory *mem, double v)
{
    return evaluate(prm, mem, v, 0, mem, 1);
}

int aspi_regressors(const AspiParams *prm, const AspiMemory *mem, double v, double *out)
{
    int i, k = 0;
    out[k++] = v;
    for (i = 0; i < prm->nPlay; ++i) out[k++] = mem->w[i];
    for (i = 0; i < prm->nShift; ++i) out[k++] = mem->s[i];
    out[k++] = -v * v;
    out[k++] = 1.0;
    return k;
}
