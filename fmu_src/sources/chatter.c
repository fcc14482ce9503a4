/* chatter.c: the chatter monitor of a sampled command (see chatter.h). */
#include "chatter.h"

#include <math.h>
#include <stdio.h>

/* commands before the first average: dv_k - dv_{k-2} needs four */
#define FIRST_MOMENT 4
#define SAMPLES_CAP (CHATTER_WINDOW + FIRST_MOMENT - 1)

void chatter_reset(ChatterMonitor *m)
{
    m->vLast = m->dv1 = m->dv2 = 0.0;
    m->twoStep = m->second = m->lagTwo = m->weight = 0.0;
    m->samples = 0;
    m->chattering = 0;
    m->episodes = 0;
}

int chatter_update(ChatterMonitor *m, double v, double range, double *value)
{
    const double a = 1.0 / CHATTER_WINDOW, keep = 1.0 - a;
    double dv = v - m->vLast, c;
    int begins = 0;
    m->vLast = v;
    if (m->samples < SAMPLES_CAP)
        m->samples++;
    if (m->samples == 1) {
        *value = 0.0;                  /* no dv yet */
        return 0;
    }
    if (m->samples >= FIRST_MOMENT) {
        double sum = dv + m->dv1, diff = dv - m->dv1, lag = dv - m->dv2;
        m->twoStep = keep * m->twoStep + a * sum * sum;
        m->second = keep * m->second + a * diff * diff;
        m->lagTwo = keep * m->lagTwo + a * lag * lag;
        m->weight = keep * m->weight + a;
    }
    m->dv2 = m->dv1;
    m->dv1 = dv;
    c = *value = chatter_value(m, range);
    if (m->chattering) {
        m->chattering = c >= CHATTER_OFF;
    } else if (c >= CHATTER_ON && m->samples == SAMPLES_CAP) {
        m->chattering = 1;               /* warmed up: CHATTER_WINDOW steps averaged */
        if (m->episodes < 2147483647)
            m->episodes++;
        begins = 1;
    }
    return begins;
}

double chatter_value(const ChatterMonitor *m, double range)
{
    /* the floor is scaled by the weight like the averages (both not yet divided by it) */
    double floor = CHATTER_FLOOR * range;
    double c = (m->second - 1.5 * m->lagTwo) /
               (m->twoStep + m->second + 4.0 * floor * floor * m->weight);
    if (!(m->weight > 0.0) || !(c > 0.0))
        return 0.0;                      /* also NaN-safe */
    return c < 1.0 ? c : 1.0;
}

double chatter_dv_rms(const ChatterMonitor *m)
{
    return m->weight > 0.0 ? sqrt(0.25 * (m->twoStep + m->second) / m->weight) : 0.0;
}

#define FAIL(...) do { if (msg && msg_size) snprintf(msg, msg_size, __VA_ARGS__); return 1; } while (0)

int chatter_check(const ChatterMonitor *m, double vMin, double vMax, char *msg, size_t msg_size)
{
    /* every dv lies within +-range, so every average of a square of two dv within
     * 4 range^2 times the weight (with a rounding allowance) */
    double range = vMax - vMin, bound = 4.0 * range * range * m->weight * (1.0 + 1e-9);
    if (m->samples < 0 || m->samples > SAMPLES_CAP)
        FAIL("chatter: %d commands counted, outside 0..%d", m->samples, SAMPLES_CAP);
    if ((m->chattering != 0 && m->chattering != 1) || m->episodes < 0 ||
        m->episodes < m->chattering)
        FAIL("chatter: episode flag %d and count %d inconsistent", m->chattering, m->episodes);
    if (m->samples > 0 && !(m->vLast >= vMin && m->vLast <= vMax))
        FAIL("chatter: last command %g outside [vMin, vMax] = [%g, %g]", m->vLast, vMin, vMax);
    if (!(fabs(m->dv1) <= range && fabs(m->dv2) <= range))
        FAIL("chatter: last steps' dv %g, %g exceed vMax - vMin = %g", m->dv1, m->dv2, range);
    if (!(m->weight >= 0.0 && m->weight <= 1.0) ||
        (m->samples < FIRST_MOMENT) != (m->weight == 0.0))
        FAIL("chatter: average weight %g inconsistent with %d commands", m->weight, m->samples);
    if (!(m->twoStep >= 0.0 && m->twoStep <= bound && m->second >= 0.0 && m->second <= bound &&
          m->lagTwo >= 0.0 && m->lagTwo <= bound))
        FAIL("chatter: averages %g, %g, %g outside [0, 4 (vMax - vMin)^2] per unit weight",
             m->twoStep, m->second, m->lagTwo);
    if (m->chattering && m->samples < SAMPLES_CAP)
        FAIL("chatter: an episode before the warm-up of %d steps", CHATTER_WINDOW);
    if (msg && msg_size)
        msg[0] = '\0';
    return 0;
}

#undef FAIL
