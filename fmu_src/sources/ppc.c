/* ppc.c: the prescribed performance adaptive law (see ppc.h and docs/model.md §8). */
#include "ppc.h"

#include <math.h>
#include <stdio.h>

#define FAIL(...) do { if (msg && msg_size) snprintf(msg, msg_size, __VA_ARGS__); return 1; } while (0)

int ppc_params_check(const PpcParams *prm, char *msg, size_t msg_size)
{
    const struct { const char *name; double value; } all[] = {
        {"k1", prm->k1}, {"etaZeta", prm->etaZeta}, {"GammaA", prm->GammaA},
        {"etaD", prm->etaD}, {"rho0", prm->rho0}, {"rhoInf", prm->rhoInf},
        {"lambda", prm->lambda}, {"Mlow", prm->Mlow}, {"Mup", prm->Mup},
        {"zeta0", prm->zeta0}, {"a0", prm->a0}, {"D0", prm->D0},
        {"zetaMin", prm->zetaMin}, {"zetaMax", prm->zetaMax}, {"DMax", prm->DMax},
        {"satWidth", prm->satWidth}, {"vMin", prm->vMin}, {"vMax", prm->vMax},
    };
    size_t i;
    for (i = 0; i < sizeof all / sizeof all[0]; i++)
        if (!isfinite(all[i].value) || fabs(all[i].value) > ASPI_PPC_LIMIT)
            FAIL("%s = %g: must be a finite number within +-%g", all[i].name, all[i].value,
                 ASPI_PPC_LIMIT);
    /* gains (a gain of 0 switches that part of the law off) */
    for (i = 0; i < 4; i++)
        if (all[i].value < 0.0)
            FAIL("%s = %g: gains must be >= 0", all[i].name, all[i].value);
    if (prm->rhoInf <= 0.0)
        FAIL("rhoInf = %g: the steady-state funnel width must be > 0", prm->rhoInf);
    if (prm->rho0 < prm->rhoInf)
        FAIL("rho0 = %g: must be >= rhoInf = %g (rho decreases from rho0 to rhoInf)",
             prm->rho0, prm->rhoInf);
    if (prm->lambda < 0.0)
        FAIL("lambda = %g: the decay rate of rho must be >= 0", prm->lambda);
    if (prm->Mlow >= 0.0)
        FAIL("Mlow = %g: must be < 0 (funnel Mlow rho < e < Mup rho)", prm->Mlow);
    if (prm->Mup <= 0.0)
        FAIL("Mup = %g: must be > 0 (funnel Mlow rho < e < Mup rho)", prm->Mup);
    if (!isfinite(prm->Mup - prm->Mlow))
        FAIL("Mup = %g: Mup - Mlow must be finite", prm->Mup);
    if (prm->zetaMin <= 0.0)
        FAIL("zetaMin = %g: must be > 0 (zetaHat estimates 1/b_p > 0)", prm->zetaMin);
    if (prm->zetaMax < prm->zetaMin)
        FAIL("zetaMax = %g: must be >= zetaMin = %g", prm->zetaMax, prm->zetaMin);
    if (prm->zeta0 < prm->zetaMin || prm->zeta0 > prm->zetaMax)
        FAIL("zeta0 = %g: must lie in [zetaMin, zetaMax] = [%g, %g]", prm->zeta0,
             prm->zetaMin, prm->zetaMax);
    if (prm->DMax < 0.0)
        FAIL("DMax = %g: must be >= 0", prm->DMax);
    if (prm->D0 < 0.0 || prm->D0 > prm->DMax)
        FAIL("D0 = %g: must lie in [0, DMax] = [0, %g]", prm->D0, prm->DMax);
    if (prm->satWidth <= 0.0)
        FAIL("satWidth = %g: the boundary layer of sat(z1) must be > 0", prm->satWidth);
    if (prm->vMin >= prm->vMax)
        FAIL("vMin = %g: must be < vMax = %g", prm->vMin, prm->vMax);
    if (msg && msg_size)
        msg[0] = '\0';
    return 0;
}

#undef FAIL

void ppc_reset(const PpcParams *prm, PpcState *st)
{
    st->aHat = prm->a0;
    st->zetaHat = prm->zeta0;
    st->DHat = prm->D0;
    st->inFunnel = 1;
    st->warned = 0;
}

/* Finite and within [-ASPI_PPC_LIMIT, ASPI_PPC_LIMIT]; NaN (only from absurd but finite
 * inputs, e.g. inf * 0 after an overflow) becomes 0. */
static double bounded(double v)
{
    if (v != v)
        return 0.0;
    return v > ASPI_PPC_LIMIT ? ASPI_PPC_LIMIT : (v < -ASPI_PPC_LIMIT ? -ASPI_PPC_LIMIT : v);
}

static double clamp(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

double ppc_rho(const PpcParams *prm, double t, double *drho)
{
    double decay = (prm->rho0 - prm->rhoInf) * exp(-prm->lambda * (t > 0.0 ? t : 0.0));
    if (drho)
        *drho = -prm->lambda * decay;   /* finite or -inf, never NaN */
    return decay + prm->rhoInf;         /* >= rhoInf > 0 */
}

void ppc_evaluate(const PpcParams *prm, const PpcState *st, double t, double x, double xd,
                  double dxd, PpcSample *out)
{
    double width = prm->Mup - prm->Mlow;
    double edge = ASPI_PPC_EDGE * width;
    double lo = prm->Mlow + edge, hi = prm->Mup - edge;
    double rho, drho, e1, s_raw, s, dl, du, z1, r1, sat, ud1;

    rho = ppc_rho(prm, t, &drho);
    e1 = x - xd;                          /* may overflow to +-inf for absurd inputs */
    s_raw = e1 / rho;
    out->clipped = !(s_raw > lo && s_raw < hi);
    s = out->clipped ? (s_raw >= hi ? hi : lo) : s_raw;
    if (s != s)
        s = 0.0;
    dl = s - prm->Mlow;                   /* >= edge > 0 */
    du = prm->Mup - s;                    /* >= edge > 0 */
    z1 = 0.5 * log(dl / du);
    r1 = bounded(0.5 / rho * (1.0 / dl + 1.0 / du));
    sat = clamp(z1 / prm->satWidth, -1.0, 1.0);

    ud1 = bounded(-prm->k1 * z1 / r1) + bounded(dxd) + bounded(s_raw * drho)
          - bounded(st->aHat * x) - bounded(st->DHat * sat);
    ud1 = bounded(ud1);

    out->e1 = bounded(e1);
    out->rho = rho;
    out->drho = bounded(drho);
    out->funnelLow = prm->Mlow * rho;
    out->funnelUp = prm->Mup * rho;
    out->s = s;
    out->z1 = z1;
    out->r1 = r1;
    out->ud1 = ud1;
    out->ud = bounded(st->zetaHat * ud1);
    out->aHat = st->aHat;
    out->zetaHat = st->zetaHat;
    out->DHat = st->DHat;
    out->x = x;
}

void ppc_monitor(PpcState *st, const PpcSample *smp)
{
    if (smp->clipped)
        st->inFunnel = 0;
}

int ppc_adapt(const PpcParams *prm, PpcState *st, const PpcSample *smp, double h)
{
    double rz, da, dzeta, dD;
    if (smp->clipped) {
        /* z1 and r1 are those of the clipped s, not of the error: the laws' derivation
         * does not hold, so the estimates are held until the error is back inside. */
        st->inFunnel = 0;
        if (!st->warned) {
            st->warned = 1;
            return 1;
        }
        return 0;
    }
    /* The right-hand sides are constant over [t, t + h) (x, x_d, dx_d sampled at t and
     * held, as is the control they produce), so h times the right-hand side is the exact
     * integral; with a constant right-hand side the projected ODE's exact solution is the
     * clamp of that to the bounds. */
    rz = smp->r1 * smp->z1;
    da = bounded(h * prm->GammaA * rz * smp->x);
    dzeta = bounded(-h * prm->etaZeta * rz * smp->ud1);
    dD = bounded(h * prm->etaD * smp->r1 * fabs(smp->z1));
    st->aHat = bounded(st->aHat + da);
    st->zetaHat = clamp(st->zetaHat + dzeta, prm->zetaMin, prm->zetaMax);
    st->DHat = clamp(st->DHat + dD, 0.0, prm->DMax);
    return 0;
}
