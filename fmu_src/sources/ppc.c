/* ppc.c: the prescribed performance adaptive law (see ppc.h and docs/model.md §8). */
#include "ppc.h"

#include <math.h>
#include <stdio.h>

#define FAIL(...) do { if (msg && msg_size) snprintf(msg, msg_size, __VA_ARGS__); return 1; } while (0)

static double centre_slope(const PpcParams *prm);

/* The parameters in effect (ppc_scale) and the loop gain built from them must be finite, so
 * that no output of the law is an infinity or a NaN: each refusal names the parameter whose
 * value is the extreme one (ppc_params_check has checked every value is within the limit). */
static int scaled_check(const PpcParams *prm, char *msg, size_t msg_size)
{
    PpcParams eff;
    const double *v = &eff.tauModel;
    double slope, robust;
    size_t i, n = sizeof eff / sizeof eff.tauModel;
    ppc_scale(prm, &eff);
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            break;
    if (i < n || !(eff.zetaMin > 0.0))
        FAIL("tauModel = %g: too small: the scale S = %g s / tauModel makes a parameter in effect (*Eff) "
             "infinite or zetaMinEff zero", prm->tauModel, ASPI_PPC_TAU_REF);
    slope = centre_slope(&eff);
    if (!isfinite(slope))
        FAIL("%s = %g: too close to 0: the funnel's slope 1/|Mlow| + 1/Mup is not finite",
             -prm->Mlow < prm->Mup ? "Mlow" : "Mup", -prm->Mlow < prm->Mup ? prm->Mlow : prm->Mup);
    robust = eff.DMax * slope / eff.satWidth;
    if (!isfinite(robust))
        FAIL("satWidth = %g: too small for DMaxEff = %g and Mlow = %g, Mup = %g: DMaxEff (1/|Mlow| + 1/Mup) / "
             "(2 satWidth) is not finite", prm->satWidth, eff.DMax, prm->Mlow, prm->Mup);
    if (!isfinite(ppc_loop_gain(&eff)))
        FAIL("rhoInf = %g: too small: the loop gain k1Eff + DMaxEff (1/|Mlow| + 1/Mup) / (2 satWidth rhoInf) "
             "is not finite", prm->rhoInf);
    if (msg && msg_size)
        msg[0] = '\0';
    return 0;
}

int ppc_params_check(const PpcParams *prm, char *msg, size_t msg_size)
{
    const struct { const char *name; double value; } all[] = {
        {"k1", prm->k1}, {"etaZeta", prm->etaZeta}, {"GammaA", prm->GammaA},
        {"etaD", prm->etaD}, {"rho0", prm->rho0}, {"rhoInf", prm->rhoInf},
        {"lambda", prm->lambda}, {"Mlow", prm->Mlow}, {"Mup", prm->Mup},
        {"zeta0", prm->zeta0}, {"a0", prm->a0}, {"D0", prm->D0},
        {"zetaMin", prm->zetaMin}, {"zetaMax", prm->zetaMax}, {"DMax", prm->DMax},
        {"satWidth", prm->satWidth}, {"vMin", prm->vMin}, {"vMax", prm->vMax},
        {"tauModel", prm->tauModel}, {"tauMin", prm->tauMin}, {"filterTau", prm->filterTau},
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
    if (prm->tauModel <= 0.0)
        FAIL("tauModel = %g: the model time constant must be > 0 (s)", prm->tauModel);
    if (prm->tauMin < 0.0 || prm->tauMin > prm->tauModel)
        FAIL("tauMin = %g: the smallest actuator time constant must lie in [0, tauModel] = "
             "[0, %g] s (0: tauModel)", prm->tauMin, prm->tauModel);
    if (prm->filterTau < 0.0)
        FAIL("filterTau = %g: the measurement filter's time constant must be >= 0 (0: off)",
             prm->filterTau);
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
    return scaled_check(prm, msg, msg_size);
}

int ppc_state_check(const PpcParams *prm, const PpcState *st, char *msg, size_t msg_size)
{
    if (!(st->zetaHat >= prm->zetaMin && st->zetaHat <= prm->zetaMax))
        FAIL("zetaHat = %g: outside [zetaMinEff, zetaMaxEff] = [%g, %g]", st->zetaHat,
             prm->zetaMin, prm->zetaMax);
    if (!(st->DHat >= 0.0 && st->DHat <= prm->DMax))
        FAIL("DHat = %g: outside [0, DMaxEff] = [0, %g]", st->DHat, prm->DMax);
    if (!(fabs(st->aHat) <= ASPI_PPC_LIMIT))
        FAIL("aHat = %g: must be finite, |aHat| <= %g", st->aHat, ASPI_PPC_LIMIT);
    if (!(st->rho0 >= prm->rhoInf && st->rho0 <= ASPI_PPC_LIMIT))
        FAIL("rho = %g: the re-initialised performance function must start in [rhoInf, %g]",
             st->rho0, ASPI_PPC_LIMIT);
    if (!(st->tReset >= 0.0 && isfinite(st->tReset)))
        FAIL("rho: re-initialisation time %g must be finite and >= 0", st->tReset);
    if (st->funnelResets < 0)
        FAIL("funnelResets = %d: must be >= 0", st->funnelResets);
    if (!(st->lastCut >= 0.0 && isfinite(st->lastCut)))
        FAIL("saturated: time of the last cut %g must be finite and >= 0", st->lastCut);
    if (st->saturations < 0)
        FAIL("saturated: episode count %d must be >= 0", st->saturations);
    if (st->saturated != 0 && st->saturated != 1)
        FAIL("saturated = %d: the internal flag must be 0 or 1", st->saturated);
    if (!(st->hChecked >= 0.0 && isfinite(st->hChecked)))
        FAIL("stepLimit: the step size last checked %g must be finite and >= 0", st->hChecked);
    if (st->filtered != 0 && st->filtered != 1)
        FAIL("e: the measurement filter's flag %d must be 0 or 1", st->filtered);
    if (!(fabs(st->xFilt) <= ASPI_PPC_LIMIT) || !(fabs(st->uFilt) <= ASPI_PPC_LIMIT) ||
        !(st->tFilt >= 0.0 && isfinite(st->tFilt)) ||
        (!st->filtered && (st->xFilt != 0.0 || st->uFilt != 0.0 || st->tFilt != 0.0)))
        FAIL("e: the measurement filter's state (x %g, u %g at t = %g) must be finite, at t >= 0, "
             "and 0 before its first sample", st->xFilt, st->uFilt, st->tFilt);
    if (msg && msg_size)
        msg[0] = '\0';
    return 0;
}

#undef FAIL

void ppc_scale(const PpcParams *prm, PpcParams *eff)
{
    double S = ASPI_PPC_TAU_REF / prm->tauModel;
    *eff = *prm;
    eff->k1 = prm->k1 * S;
    eff->GammaA = prm->GammaA * S * S;
    eff->etaD = prm->etaD * S * S;
    eff->etaZeta = prm->etaZeta / (S * S);
    eff->DMax = prm->DMax * S;
    eff->D0 = prm->D0 * S;
    eff->a0 = prm->a0 * S;
    eff->zeta0 = prm->zeta0 / S;
    eff->zetaMin = prm->zetaMin / S;
    eff->zetaMax = prm->zetaMax / S;
    eff->tauMin = prm->tauMin > 0.0 ? prm->tauMin : prm->tauModel;
    eff->filterTau = prm->filterTau / S;
}

/* dz1/ds at s = 0: z1 ~ c s near the funnel's centre */
static double centre_slope(const PpcParams *prm)
{
    return 0.5 * (1.0 / -prm->Mlow + 1.0 / prm->Mup);
}

double ppc_loop_gain(const PpcParams *eff)
{
    /* u_d1 = -k1 z1/r1 + e1 rho'/rho - DHat sat(z1/w) + ... linearised in e1 at s = 0:
     * z1/r1 ~ e1, e1 rho'/rho = -lambda (rho - rhoInf)/rho e1, DHat sat(z1/w) ~ DHat c/(w rho) e1;
     * the bracket is monotone in 1/rho, so its maximum is at rho = rhoInf or rho0. */
    double robust = eff->DMax * centre_slope(eff) / eff->satWidth;
    double at_inf = robust / eff->rhoInf;
    double at_0 = (eff->lambda * (eff->rho0 - eff->rhoInf) + robust) / eff->rho0;
    return eff->k1 + (at_inf > at_0 ? at_inf : at_0);
}

double ppc_zeta_cap(const PpcParams *eff, double h)
{
    double K = ppc_loop_gain(eff), q = expm1(h / eff->tauMin);
    if (!(h > 0.0) || !(K > 0.0) || !(q > 0.0))
        return ASPI_PPC_LIMIT;
    return 1.0 / (q * K);
}

/* zetaHat's upper projection bound at step h */
static double zeta_upper(const PpcParams *prm, double h)
{
    double cap = ppc_zeta_cap(prm, h);
    cap = cap < prm->zetaMax ? cap : prm->zetaMax;
    return cap > prm->zetaMin ? cap : prm->zetaMin;
}

/* The bound on the zetaHat loop's natural frequency at step h (ppc_eta_zeta). */
static double zeta_loop_bound(const PpcParams *prm, double h)
{
    double w = ASPI_PPC_ZETA_LOOP * prm->k1;
    if (h > 0.0 && ASPI_PPC_ZETA_SAMPLE / h < w)
        w = ASPI_PPC_ZETA_SAMPLE / h;
    return w;
}

/* Schur-Cohn: 1 when every root of sum_i c[i] z^i (degree n <= 7, c[n] != 0) lies strictly
 * inside the unit circle. Each reduction c'(z) = (c_n c(z) - c_0 c*(z)) / z keeps the count
 * of roots inside as long as |c_0| < |c_n|. */
static int schur_stable(double *c, int n)
{
    double next[8];
    int i;
    while (n > 0) {
        if (!(fabs(c[0]) < fabs(c[n])))
            return 0;
        for (i = 0; i < n; i++)
            next[i] = c[n] * c[i + 1] - c[0] * c[n - 1 - i];
        n--;
        for (i = 0; i <= n; i++)
            c[i] = next[i];
    }
    return 1;
}

/* c := c * (z - r), c of degree n (coefficients c[0..n], ascending); returns n + 1 */
static int times_root(double *c, int n, double r)
{
    int i;
    c[n + 1] = c[n];
    for (i = n; i > 0; i--)
        c[i] = c[i - 1] - r * c[i];
    c[0] = -r * c[0];
    return n + 1;
}

/* c := c + g z^k r, r of degree m (c has room for degree k + m) */
static void add_scaled(double *c, const double *r, int m, int k, double g)
{
    int i;
    for (i = 0; i <= m; i++)
        c[i + k] += g * r[i];
}

/* The loop of docs/timescale.md §4 at one point: plant (1 - phi)/(z - phi) behind z^-d;
 * the filter's estimate y (z - q) = L z e + m u, q = (1 - L) phim, m = (1 - L)(1 - phim)
 * (L = 1: y = e); the controller u = -(G + B/(z - 1)) y (without the zetaHat loop u = -G y).
 * Characteristic polynomial (z - q) D z^d (z - phi) + N (L (1 - phi) z + m z^d (z - phi)),
 * N/D = (G (z - 1) + B)/(z - 1) or G/1. */
static int loop_point_stable(double phi, double phim, double L, double G, double B, int delayed,
                             int adapt)
{
    double c[8] = {1.0}, r[8] = {1.0}, s[8] = {0.0};
    double q = (1.0 - L) * phim, m = (1.0 - L) * (1.0 - phim);
    int n = 0, nr = 0, i;
    /* c = (z - q) D z^d (z - phi) */
    n = times_root(c, n, q);
    if (adapt)
        n = times_root(c, n, 1.0);
    for (i = 0; i < delayed; i++)
        n = times_root(c, n, 0.0);
    n = times_root(c, n, phi);
    /* r = L (1 - phi) z + m z^d (z - phi) */
    for (i = 0; i < delayed; i++)
        nr = times_root(r, nr, 0.0);
    nr = times_root(r, nr, phi);
    for (i = 0; i <= nr; i++)
        r[i] *= m;
    r[1] += L * (1.0 - phi);
    /* s = N r, added to c */
    if (adapt) {
        add_scaled(s, r, nr, 1, G);
        add_scaled(s, r, nr, 0, B - G);
    } else {
        add_scaled(s, r, nr, 0, G);
    }
    add_scaled(c, s, nr + 1, 0, 1.0);
    return schur_stable(c, n);
}

int ppc_loop_stable(const PpcParams *eff, double h, int delayed)
{
    double K = ppc_loop_gain(eff), hi = zeta_upper(eff, h), w = zeta_loop_bound(eff, h);
    double L = eff->filterTau > 0.0 ? -expm1(-h / eff->filterTau) : 1.0;
    double phim = exp(-h / eff->tauModel);
    int adapt = eff->etaZeta > 0.0 && eff->k1 > 0.0, i, j;
    if (!(h > 0.0) || !(K > 0.0))
        return 1;
    for (i = 0; i < ASPI_PPC_GRID_TAU; i++) {
        double tau = eff->tauMin + (eff->tauModel - eff->tauMin) * i / (ASPI_PPC_GRID_TAU - 1);
        double phi = exp(-h / tau);
        for (j = 0; j < ASPI_PPC_GRID_ZETA; j++) {
            double zeta = eff->zetaMin + (hi - eff->zetaMin) * j / (ASPI_PPC_GRID_ZETA - 1);
            /* the zetaHat loop at its bound: eta (c u_d1 / rho)^2 = w^2 zetaHat */
            if (!loop_point_stable(phi, phim, L, zeta * K, h * zeta * w * w, delayed, adapt))
                return 0;
        }
    }
    return 1;
}

double ppc_step_limit(const PpcParams *eff, int delayed)
{
    double K = ppc_loop_gain(eff), limit, h, lo, hi;
    int i;
    if (!(eff->zeta0 * K > 0.0))
        return ASPI_PPC_LIMIT;
    /* zetaCap(h) >= zeta0 <=> h <= tauMin ln(1 + 1/(zeta0 K)) */
    limit = eff->tauMin * log1p(1.0 / (eff->zeta0 * K));
    if (!(limit / 1024.0 > 0.0) || !(limit < ASPI_PPC_LIMIT))
        return limit < ASPI_PPC_LIMIT ? limit : ASPI_PPC_LIMIT;  /* absurd gains: no scan */
    /* the first unstable step from limit/1024 up, then the boundary by bisection */
    lo = 0.0;
    for (h = limit / 1024.0; h < limit; h *= ASPI_PPC_SCAN) {
        if (!ppc_loop_stable(eff, h, delayed))
            break;
        lo = h;
    }
    if (h < limit) {
        hi = h;
        for (i = 0; i < 40; i++) {
            h = 0.5 * (lo + hi);
            if (ppc_loop_stable(eff, h, delayed))
                lo = h;
            else
                hi = h;
        }
        limit = lo;
    }
    return limit < ASPI_PPC_LIMIT ? limit : ASPI_PPC_LIMIT;
}

void ppc_reset(const PpcParams *prm, PpcState *st)
{
    st->aHat = prm->a0;
    st->zetaHat = prm->zeta0;
    st->DHat = prm->D0;
    st->rho0 = prm->rho0;
    st->tReset = 0.0;
    st->funnelResets = 0;
    st->lastCut = 0.0;
    st->saturated = 0;
    st->saturations = 0;
    st->hChecked = 0.0;
    st->xFilt = 0.0;
    st->uFilt = 0.0;
    st->tFilt = 0.0;
    st->filtered = 0;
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

double ppc_rho(const PpcParams *prm, const PpcState *st, double t, double *drho)
{
    double dt = t > st->tReset ? t - st->tReset : 0.0;
    double decay = (st->rho0 - prm->rhoInf) * exp(-prm->lambda * dt);
    if (drho)
        *drho = -prm->lambda * decay;   /* finite or -inf, never NaN */
    return decay + prm->rhoInf;         /* >= rhoInf > 0 */
}

/* The x the law uses at t: the measured one, or with filterTau > 0 the model's prediction
 * from the last sample corrected by a fraction of the innovation (ppc.h). */
static double filtered_x(const PpcParams *prm, const PpcState *st, double t, double x)
{
    double dt = t - st->tFilt, keep, p;
    if (!(prm->filterTau > 0.0) || !st->filtered)
        return x;
    if (!(dt > 0.0))
        return st->xFilt;
    keep = exp(-dt / prm->tauModel);      /* the actuator model's zero-order hold */
    p = keep * st->xFilt + (1.0 - keep) * st->uFilt;
    return p - expm1(-dt / prm->filterTau) * (x - p);
}

void ppc_evaluate(const PpcParams *prm, const PpcState *st, double t, double h, double x,
                  double xd, double dxd, PpcSample *out)
{
    double width = prm->Mup - prm->Mlow;
    double edge = ASPI_PPC_EDGE * width;
    double lo = prm->Mlow + edge, hi = prm->Mup - edge;
    double rho, drho, e_raw, e1, s_raw, s, dl, du, z1, r1, sat, ud1, zeta, cap;

    rho = ppc_rho(prm, st, t, &drho);
    e_raw = bounded(x - xd);              /* x - xd may overflow for absurd inputs */
    x = bounded(filtered_x(prm, st, t, x));
    e1 = prm->filterTau > 0.0 ? bounded(x - xd) : e_raw;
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
    cap = zeta_upper(prm, h);
    zeta = st->zetaHat < cap ? st->zetaHat : cap;

    ud1 = bounded(-prm->k1 * z1 / r1) + bounded(dxd) + bounded(s_raw * drho)
          - bounded(st->aHat * x) - bounded(st->DHat * sat);
    ud1 = bounded(ud1);

    out->t = t;
    out->e1 = bounded(e1);
    out->eRaw = e_raw;
    out->rho = rho;
    out->drho = bounded(drho);
    out->funnelLow = prm->Mlow * rho;
    out->funnelUp = prm->Mup * rho;
    out->s = s;
    out->z1 = z1;
    out->r1 = r1;
    out->ud1 = ud1;
    out->ud = bounded(zeta * ud1);
    out->aHat = st->aHat;
    out->zetaHat = zeta;
    out->zetaCap = cap;
    out->DHat = st->DHat;
    out->x = x;
}

void ppc_reinit(const PpcParams *prm, PpcState *st, double t, double e1, double zetaCap)
{
    /* the adapted estimates to the pair of unit static gain at zetaHat's upper bound (an
     * estimate whose adaptation is switched off keeps its value) */
    if (prm->etaZeta > 0.0)
        st->zetaHat = zetaCap;
    if (prm->GammaA > 0.0)
        st->aHat = -1.0 / st->zetaHat;
    double side = e1 >= 0.0 ? prm->Mup : -prm->Mlow;
    double rho0 = bounded(fabs(e1) / (ASPI_PPC_RESET_POSITION * side));
    st->rho0 = rho0 > prm->rhoInf ? rho0 : prm->rhoInf;
    st->tReset = t;
    if (st->funnelResets < 2147483647)
        st->funnelResets++;
}

double ppc_eta_zeta(const PpcParams *prm, const PpcSample *smp, double h)
{
    /* Linearised at s = 0 with u_d1 slowly varying, e1 and the estimate's error zeta~
     * form  e1' = -k1 e1 + b_p zeta~ u_d1,  zeta~' = -eta (c/rho)^2 u_d1 e1: natural
     * frequency w^2 = eta b_p (c u_d1 / rho)^2, damping k1 / (2 w). Keeping w at or below
     * W = min(ASPI_PPC_ZETA_LOOP k1, ASPI_PPC_ZETA_SAMPLE / h) bounds eta by
     * (W rho)^2 / (b_p c^2 u_d1^2), with b_p = 1 / zetaHat. */
    double c = centre_slope(prm), q = c * smp->ud1, w = zeta_loop_bound(prm, h), bound;
    if (!(prm->k1 > 0.0) || q == 0.0)
        return prm->etaZeta;
    bound = w * w * smp->rho * smp->rho * smp->zetaHat / (q * q);
    return bound < prm->etaZeta ? bound : prm->etaZeta;
}

void ppc_observe(const PpcParams *prm, PpcState *st, const PpcSample *smp, double u)
{
    if (!(prm->filterTau > 0.0))
        return;
    st->xFilt = smp->x;
    st->uFilt = bounded(u);
    st->tFilt = smp->t;
    st->filtered = 1;
}

void ppc_adapt(const PpcParams *prm, PpcState *st, const PpcSample *smp, double h,
               int saturated)
{
    double rz, da, dzeta, dD;
    if (smp->clipped)
        return;  /* z1, r1 are those of the clipped s: the laws' derivation does not hold */
    /* The right-hand sides are constant over [t, t + h) (x, x_d, dx_d sampled at t and
     * held, as is the control they produce), so h times the right-hand side is the exact
     * integral; with a constant right-hand side the projected ODE's exact solution is the
     * clamp of that to the bounds. */
    rz = smp->r1 * smp->z1;
    da = bounded(h * prm->GammaA * rz * smp->x);
    dzeta = bounded(-h * ppc_eta_zeta(prm, smp, h) * rz * smp->ud1);
    dD = bounded(h * prm->etaD * smp->r1 * fabs(smp->z1));
    if (saturated) {
        /* conditional integration: the command is cut at the limit, so the error the
         * laws see is not the law's; integrating it would wind the estimates up */
        da = dzeta = dD = 0.0;
    }
    st->aHat = bounded(st->aHat + da);
    st->zetaHat = clamp(smp->zetaHat + dzeta, prm->zetaMin, smp->zetaCap);
    st->DHat = clamp(st->DHat + dD, 0.0, prm->DMax);
}
