/* chatter.h: how much of a sampled command's step-to-step motion is a period-2 oscillation
 * (docs/model.md §8.7).
 *
 * With dv_k = v_k - v_{k-1}, the motion is taken as the sum of three parts: a period-2
 * oscillation (power P in dv), the difference of white measurement noise (power N) and
 * slow tracking (power S). Three averages of squares separate them:
 *
 *     A = E[(dv_k + dv_{k-1})^2] = 4 S + N        (v_k - v_{k-2}: the oscillation cancels)
 *     B = E[(dv_k - dv_{k-1})^2] = 4 P + 3 N      (second difference: tracking cancels)
 *     C = E[(dv_k - dv_{k-2})^2] = 2 N            (both the oscillation and tracking cancel)
 *
 * so P = (B - 3 C / 2) / 4, E[dv^2] = P + N + S = (A + B) / 4 and the oscillating fraction is
 *
 *     chatter = P / E[dv^2] = (B - 3 C / 2) / (A + B)   clipped to [0, 1]
 *
 * (= (3 rho2 - 2 rho1 - 1) / 4 in the autocorrelations of dv): 1 for a pure period-2
 * oscillation, 0 for differenced white noise and for smooth tracking, and < 0 (read 0) for
 * positively correlated noise. Sums of squares rather than the products dv_k dv_{k-j}
 * keep the estimate at or below B / (A + B) <= 1 at every step, also where the motion is
 * not stationary: a decaying start-up transient, whose lag-2 difference C is large, reads 0. A + B gets a floor
 * 4 (CHATTER_FLOOR (vMax - vMin))^2 so that rounding-level motion of a resting command
 * reads 0. The averages are exponentially weighted over CHATTER_WINDOW steps (weight
 * 1/CHATTER_WINDOW per step) and bias-corrected by the same average of 1, so dvRms =
 * sqrt((A + B) / 4) is the rms of dv per step over about the last CHATTER_WINDOW steps.
 *
 * An episode begins when chatter reaches CHATTER_ON after the monitor has seen
 * averaged CHATTER_WINDOW steps (warm-up), and ends when chatter falls below CHATTER_OFF.
 *
 * Plain data, no allocation, no globals: the monitor sits in the FMU's data struct and
 * is serialised with it. */
#ifndef ASPI_CHATTER_H
#define ASPI_CHATTER_H

#include <stddef.h>

/* Memory of the averages in steps; also the warm-up (steps averaged before a warning). */
#define CHATTER_WINDOW 512
/* Episode thresholds: begins at chatter >= CHATTER_ON, ends at chatter < CHATTER_OFF. */
#define CHATTER_ON 0.3
#define CHATTER_OFF 0.15
/* rms dv below this fraction of the command's range counts as rest, not as chatter. */
#define CHATTER_FLOOR 1e-6

typedef struct {
    double vLast;          /* the last command v */
    double dv1, dv2;       /* the last two dv */
    double twoStep;        /* the averages A, B, C above (A^2), not yet divided by weight */
    double second;
    double lagTwo;
    double weight;         /* the same average of 1: 1 - (1 - 1/CHATTER_WINDOW)^averaged */
    int samples;           /* commands seen, counted up to CHATTER_WINDOW + 3 */
    int chattering;        /* 1 while an episode lasts */
    int episodes;          /* episodes begun */
} ChatterMonitor;

/* Nothing seen. */
void chatter_reset(ChatterMonitor *m);

/* Takes the command v of one step (range = vMax - vMin > 0, |v| within it) and writes the
 * measure after it (chatter_value) into *value. Returns 1 when this step begins an episode
 * (the caller warns), else 0. */
int chatter_update(ChatterMonitor *m, double v, double range, double *value);

/* The measure in [0, 1]; 0 before the first average. */
double chatter_value(const ChatterMonitor *m, double range);

/* rms of dv per step (A), bias-corrected; 0 before the first average. */
double chatter_dv_rms(const ChatterMonitor *m);

/* 0 when m is a state chatter_update reaches for commands in [vMin, vMax]; otherwise
 * non-zero and msg begins with "chatter" and names the field. */
int chatter_check(const ChatterMonitor *m, double vMin, double vMax, char *msg, size_t msg_size);

#endif
