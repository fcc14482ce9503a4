/* inverse.c: the analytic PI inverse (docs/model.md §3) and the exact per-step ASPI
 * inverse (docs/model.md §4).
 *
 * Why a bracketed segment step on Pi_k: with the memory of the previous step frozen,
 * Pi_k(v) is continuous and piecewise linear plus the quadratic -g1 v^2, so a step that
 * solves the quadratic of the segment it starts on (segment_step) lands on the root when
 * that segment holds it, and one evaluation confirms it. Far from it, the step is kept
 * inside a sign-change bracket and replaced by bisection when it leaves the bracket or
 * stalls, so the iteration count is bounded by ASPI_INVERSE_MAX_ITER whatever the input.
 * The first point is the last committed v, whose value and slope the commit cached
 * (aspi_commit_cached): typical steps evaluate Pi_k once or twice. A fixed-point iteration v <- P^-1[u_d - H(v)]
 * would diverge after reversals (docs/model.md §4); this solver does not iterate
 * on H at all.
 *
 * Out of reach / non-monotone models: the solver only trusts a sign change of
 * f(v) = Pi_k(v) - u_d. If none is found in [v_min, v_max] (u_d out of reach), v is
 * the bound whose |f| is smaller (status BELOW when f > 0 there, ABOVE when f < 0),
 * and the residual f(v) is reported. If the model is non-monotone inside the bracket,
 * any root found is returned (there may be several). v is never NaN and never leaves
 * [v_min, v_max]. */
#include "inverse.h"

#include <float.h>
#include <math.h>

void aspi_pi_inverse(const AspiParams *prm, double *p0_inv, double *p_inv, double *r_inv)
{
    double S_prev = prm->p0; /* S_{i-1} */
    int i, j;
    *p0_inv = 1.0 / prm->p0;
    for (i = 0; i < prm->nPlay; ++i) {
        double S = S_prev + prm->p[i];
        double ri = prm->r[i] * prm->p0;
        for (j = 0; j < i; ++j) ri += prm->p[j] * (prm->r[i] - prm->r[j]);
        r_inv[i] = ri;
        p_inv[i] = -prm->p[i] / (S * S_prev);
        S_prev = S;
    }
}

/* The step d that solves the segment through x exactly: on a piece where no operator switches
 * and H is not saturated, Pi_k(x + d) - u_d = f + s d - g1 d^2 (plays and shifts are linear
 * there, g is the only curvature), so d is that quadratic's root nearest 0, in the form that
 * does not cancel; g1 = 0 or no real root: the Newton step -f/s. NaN when s is 0 or not
 * finite (the caller bisects then). One evaluation then confirms the root, where Newton
 * needs two or three more on the g(v) piece. */
static double segment_step(double f, double s, double g1)
{
    double disc;
    if (!(s != 0.0 && isfinite(s))) return NAN;
    disc = s * s + 4.0 * g1 * f;
    if (g1 > 0.0 && disc >= 0.0 && isfinite(disc)) {
        double q = s > 0.0 ? s + sqrt(disc) : s - sqrt(disc);
        return -2.0 * f / q;
    }
    return -f / s;
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

AspiInverseResult aspi_inverse_solve(const AspiParams *prm, const AspiMemory *mem, double ud,
                                     double v_min, double v_max)
{
    AspiInverseResult res;
    /* rounding level of Pi_k near the target: below this |f| is as good as zero */
    const double tol = 16.0 * DBL_EPSILON * (1.0 + fabs(ud));
    double x, fx, dfx;
    double neg = 0.0, pos = 0.0, fneg = 0.0, fpos = 0.0; /* f(neg) < 0 < f(pos) */
    int have_neg = 0, have_pos = 0, bounds_done = 0, slow = 0;
    double best = 0.0, fbest = INFINITY, fprev = INFINITY;
    int n = 0;

    if (!(v_min <= v_max)) { /* NaN or reversed bracket: degenerate, stay at v_min */
        double lo = isfinite(v_min) ? v_min : 0.0;
        res.v = lo;
        res.residual = aspi_eval(prm, mem, lo) - ud;
        res.iterations = 1;
        res.status = ASPI_INV_NOT_CONVERGED;
        return res;
    }

    x = clampd(isfinite(mem->v) ? mem->v : 0.0, v_min, v_max); /* warm start */
    if (mem->cached && x == mem->v) { /* Pi and its slope there, cached by the last commit */
        fx = mem->u - ud;
        dfx = mem->slope;
    } else {
        fx = aspi_eval_slope(prm, mem, x, &dfx) - ud;
    }
    n = 1;
    for (;;) {
        double xn;
        if (fabs(fx) < fabs(fbest)) { best = x; fbest = fx; }
        if (fabs(fx) <= tol) { res.status = ASPI_INV_EXACT; break; }
        if (fx < 0.0) { neg = x; fneg = fx; have_neg = 1; }
        else { pos = x; fpos = fx; have_pos = 1; }
        if (n >= ASPI_INVERSE_MAX_ITER) { res.status = ASPI_INV_NOT_CONVERGED; break; }

        xn = x + segment_step(fx, dfx, prm->g1);
        if (have_neg && have_pos) {
            double lo = neg < pos ? neg : pos, hi = neg < pos ? pos : neg;
            if (hi - lo <= 2.0 * DBL_EPSILON * fmax(fabs(lo), fabs(hi))) {
                res.status = ASPI_INV_EXACT; /* root located to the last bit */
                break;
            }
            /* Newton that failed to halve |f| four times in a row is replaced by one bisection */
            slow = (fabs(fx) > 0.5 * fabs(fprev)) ? slow + 1 : 0;
            if (slow >= 4 || !(xn > lo && xn < hi)) { xn = 0.5 * (lo + hi); slow = 0; }
        } else if (!(xn >= v_min && xn <= v_max) || !(fabs(fx) < fabs(fprev))) {
            /* no sign change yet, and Newton points outside the limits or stalls */
            if (!bounds_done) {
                double fl = aspi_eval(prm, mem, v_min) - ud;
                double fh = aspi_eval(prm, mem, v_max) - ud;
                n += 2;
                bounds_done = 1;
                if (fabs(fl) < fabs(fbest)) { best = v_min; fbest = fl; }
                if (fabs(fh) < fabs(fbest)) { best = v_max; fbest = fh; }
                if (fl < 0.0) { if (!have_neg || fl > fneg) { neg = v_min; fneg = fl; have_neg = 1; } }
                else if (fl > 0.0) { if (!have_pos || fl < fpos) { pos = v_min; fpos = fl; have_pos = 1; } }
                if (fh < 0.0) { if (!have_neg || fh > fneg) { neg = v_max; fneg = fh; have_neg = 1; } }
                else if (fh > 0.0) { if (!have_pos || fh < fpos) { pos = v_max; fpos = fh; have_pos = 1; } }
                if (fl == 0.0 || fh == 0.0 || fabs(fbest) <= tol) { res.status = ASPI_INV_EXACT; break; }
                if (!(have_neg && have_pos)) {
                    /* no sign change anywhere seen: u_d out of reach of [v_min, v_max];
                     * v is the bound with the smaller |f| (on a tie: v_min below, v_max above) */
                    res.status = fl > 0.0 ? ASPI_INV_BELOW : ASPI_INV_ABOVE;
                    if (fabs(fl) < fabs(fh) || (fabs(fl) == fabs(fh) && res.status == ASPI_INV_BELOW)) {
                        best = v_min; fbest = fl;
                    } else {
                        best = v_max; fbest = fh;
                    }
                    break;
                }
                xn = 0.5 * (neg + pos);
            } else {
                res.status = fbest > 0.0 ? ASPI_INV_BELOW : ASPI_INV_ABOVE;
                break;
            }
        }
        fprev = fx;
        x = xn;
        fx = aspi_eval_slope(prm, mem, x, &dfx) - ud;
        ++n;
    }
    res.v = best;
    res.residual = fbest;
    res.iterations = n;
    if (res.status == ASPI_INV_EXACT && fabs(fbest) > tol && !(have_neg && have_pos))
        res.status = ASPI_INV_NOT_CONVERGED;
    return res;
}

AspiInverseResult aspi_inverse_step(const AspiParams *prm, AspiMemory *mem, double ud,
                                    double v_min, double v_max)
{
    AspiInverseResult res = aspi_inverse_solve(prm, mem, ud, v_min, v_max);
    aspi_commit_cached(prm, mem, res.v);
    return res;
}
