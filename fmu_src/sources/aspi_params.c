/* aspi_params.c: validation of an ASPI parameter set and the paper's identified actuator. */
#include "aspi_params.h"

#include <math.h>
#include <stdio.h>

static int fail(char *msg, size_t n, const char *name, int index, double value, const char *why)
{
    if (msg && n > 0) {
        if (index > 0)
            snprintf(msg, n, "%s[%d] = %g: %s", name, index, value, why);
        else
            snprintf(msg, n, "%s = %g: %s", name, value, why);
    }
    return 1;
}

#define FAIL(name, index, value, why) fail(msg, msg_size, name, index, value, why)

/* finite, within +-ASPI_PARAM_LIMIT and at least lo (> lo when strict) */
static int in_range(double value, double lo, int strict)
{
    return isfinite(value) && fabs(value) <= ASPI_PARAM_LIMIT && (strict ? value > lo : value >= lo);
}

int aspi_params_check(const AspiParams *prm, char *msg, size_t msg_size)
{
    char why[200];
    int i;
    if (msg && msg_size > 0) msg[0] = '\0';
    if (prm->nPlay < 0 || prm->nPlay > ASPI_MAX_PLAY)
        return FAIL("nPlay", 0, (double)prm->nPlay, "number of plays must be in 0..16");
    if (prm->nShift < 0 || prm->nShift > ASPI_MAX_SHIFT)
        return FAIL("nShift", 0, (double)prm->nShift, "number of shifts must be in 0..8");
    if (!in_range(prm->p0, 0.0, 1))
        return FAIL("p0", 0, prm->p0, "the linear weight must be finite, > 0 and <= 1e12");
    for (i = 0; i < prm->nPlay; ++i) {
        if (!in_range(prm->p[i], 0.0, 0))
            return FAIL("p", i + 1, prm->p[i], "play weights must be finite, >= 0 and <= 1e12");
        if (!in_range(prm->r[i], 0.0, 0))
            return FAIL("r", i + 1, prm->r[i], "play thresholds must be finite, >= 0 and <= 1e12");
        if (i > 0 && prm->r[i] < prm->r[i - 1]) {
            /* name the neighbour and nPlay too: either threshold may be the wrong one, or
             * nPlay may take in unset slots (thresholds 0) */
            snprintf(why, sizeof why, "play thresholds must be sorted (non-decreasing), but r[%d] = %g is "
                     "larger (thresholds r[1..%d] are in use: nPlay = %d)", i, prm->r[i - 1], prm->nPlay,
                     prm->nPlay);
            return FAIL("r", i + 1, prm->r[i], why);
        }
    }
    for (i = 0; i < prm->nShift; ++i) {
        if (!in_range(prm->q[i], 0.0, 0))
            return FAIL("q", i + 1, prm->q[i], "shift weights must be finite, >= 0 and <= 1e12");
        if (!in_range(prm->c[i], 0.0, 1))
            return FAIL("c", i + 1, prm->c[i], "shift slopes must be finite, > 0 and <= 1e12");
    }
    if (!in_range(prm->g1, 0.0, 0))
        return FAIL("g1", 0, prm->g1, "must be finite, >= 0 and <= 1e12 (g(v) = -g1 v^2 + g2 is concave)");
    if (!in_range(prm->g2, 0.0, 0))
        return FAIL("g2", 0, prm->g2, "must be finite, >= 0 and <= 1e12");
    if (!in_range(prm->R1, 0.0, 1))
        return FAIL("R1", 0, prm->R1, "the saturation bound must be finite, > 0 and <= 1e12");
    return 0;
}

void aspi_params_paper(AspiParams *prm)
{
    static const double r[8] = {0.1000, 1.2726, 1.5657, 1.8589, 2.1520, 2.7383, 3.0314, 3.6177};
    static const double p[8] = {0.8593, 0.1166, 0.1348, 0.2873, 0.1529, 0.1704, 0.0348, 0.3617};
    static const double c[3] = {1.1, 1.2, 1.8};
    static const double q[3] = {0.0567, 0.0391, 0.2777};
    int i;
    for (i = 0; i < ASPI_MAX_PLAY; ++i) prm->p[i] = prm->r[i] = 0.0;
    for (i = 0; i < ASPI_MAX_SHIFT; ++i) { prm->q[i] = 0.0; prm->c[i] = 1.0; }
    prm->nPlay = 8;
    prm->nShift = 3;
    prm->p0 = 0.0284;
    for (i = 0; i < 8; ++i) { prm->p[i] = p[i]; prm->r[i] = r[i]; }
    for (i = 0; i < 3; ++i) { prm->q[i] = q[i]; prm->c[i] = c[i]; }
    prm->g1 = 0.0497;
    prm->g2 = 0.6205;
    prm->R1 = 100.0;
}
