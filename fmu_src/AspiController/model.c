/* model.c of the AspiController FMU: the exact inverse compensator v = Pi^-1[u_d] of the
 * estimated ASPI model (docs/model.md §4) and the prescribed performance adaptive law
 * (docs/model.md §8, ppc.h) with its gains scaled to tauModel (docs/timescale.md), or
 * (mode 2) the inverse + feedforward + PI baseline (pi_baseline.h), behind the glue's
 * model interface (model.h).
 *
 * Timing (sampled data): doStep(t, h) reads the inputs x, xd, dxd as samples at t,
 * computes u_d and v = Pi^-1[u_d] for the step [t, t + h), exposes them as outputs after
 * the step and then integrates the adaptive estimates to t + h. In a Gauss-Seidel loop
 * "controller.doStep(t, h); plant.v = controller.v; plant.doStep(t, h)" the plant holds
 * this v over the same step. The outputs are one consistent snapshot of sample t
 * (zetaHat, aHat, DHat are the estimates u_d was computed with). At
 * fmi2ExitInitializationMode the outputs are computed for t0 from the inputs then set,
 * without moving the inverse's memory or the estimates (the first doStep recomputes
 * the same values when the inputs are unchanged). */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "aspi_defaults.h"
#include "aspi_params.h"
#include "aspi_variables.h"
#include "chatter.h"
#include "hysteresis.h"
#include "inverse.h"
#include "model.h"
#include "pi_baseline.h"
#include "ppc.h"

typedef struct {
    /* parameters */
    AspiParams est;     /* the estimated model Pi^ used by the inverse */
    PpcParams ppc;      /* as set: the gains at the paper's time scale (ASPI_PPC_TAU_REF) */
    int mode;           /* 0: compensator only, 1: prescribed performance adaptive control,
                         * 2: inverse + feedforward + PI baseline (pi_baseline.h) */
    double piSpeed;     /* mode 2: closed-loop time constant tauModel / piSpeed */
    /* inputs */
    double x, xd, dxd;
    /* outputs */
    double v, ud, e, rho, funnelLow, funnelUp, z1, zetaHat, aHat, DHat, inverseResidual;
    double zetaCap;     /* upper bound of zetaHat at this step */
    double xHat;        /* the x the law used (the filter's estimate) */
    double stepLimit, stepLimitDelayed;
    double chatter, dvRms; /* the chatter monitor's outputs (chatter.h) */
    int inFunnel;
    int saturated;
    int funnelResets;
    int inverseEvaluations;
    /* internal state */
    PpcParams eff;      /* the law's parameters: ppc scaled to ppc.tauModel (outputs *Eff) */
    AspiMemory mem;     /* memory of Pi^ at the last committed v */
    PpcState st;
    PiState pi;         /* mode 2: the integral and the gains in effect (zero otherwise) */
    ChatterMonitor mon; /* of the command v, one value per step */
    double t0;          /* start time: rho is a function of t - t0 */
} ControllerData;

/* Relative difference below which a step size is the one already checked. */
#define ASPI_STEP_SAME 1e-6

#define MODEL_DATA ControllerData
/* fixed for the run: computed at initialisation from the parameters */
#define EFFECTIVE(name, field, vr, unit, desc) \
    MODEL_ROW(name, MV_REAL, vr, MV_OUTPUT, MV_DISCRETE, 0.0, unit, desc, field)
static const ModelVariable variables[] = {
    REAL_INPUT("x", x, 0, 0.0, "um", "measured displacement"),
    REAL_INPUT("xd", xd, 1, 0.0, "um", "reference displacement x_d"),
    REAL_INPUT("dxd", dxd, 2, 0.0, "um/s", "time derivative of the reference"),

    REAL_OUTPUT("v", v, 10, "A", "current command to the actuator, held over the step"),
    REAL_OUTPUT("ud", ud, 11, "um", "desired hysteresis output u_d (= xd in mode 0)"),
    REAL_OUTPUT("e", e, 12, "um", "tracking error x - xd as measured (never filtered)"),
    REAL_OUTPUT("rho", rho, 13, "um", "performance function rho(t)"),
    REAL_OUTPUT("funnelLow", funnelLow, 14, "um", "lower funnel bound Mlow rho(t)"),
    REAL_OUTPUT("funnelUp", funnelUp, 15, "um", "upper funnel bound Mup rho(t)"),
    REAL_OUTPUT("z1", z1, 16, "", "transformed error (of the clipped s outside the funnel)"),
    REAL_OUTPUT("zetaHat", zetaHat, 17, "s", "adaptive estimate zetaHat of 1/b_p used at this sample"),
    REAL_OUTPUT("aHat", aHat, 18, "1/s", "adaptive estimate aHat of the plant's a used at this sample"),
    REAL_OUTPUT("DHat", DHat, 19, "um/s", "adaptive disturbance bound DHat used at this sample"),
    REAL_OUTPUT("inverseResidual", inverseResidual, 20, "um",
        "Pi^_k(v) - u_d left by the inverse (0 when u_d is reachable in [vMin, vMax])"),
    REAL_OUTPUT("zetaCap", zetaCap, 21, "s",
        "upper bound of zetaHat at this step: zetaMaxEff or less (sampled-loop bound)"),
    EFFECTIVE("k1Eff", eff.k1, 22, "1/s", "k1 in effect: k1 S, S = 0.1 s / tauModel"),
    EFFECTIVE("etaZetaEff", eff.etaZeta, 23, "s", "etaZeta in effect: etaZeta / S^2"),
    EFFECTIVE("GammaAEff", eff.GammaA, 24, "1/s2", "GammaA in effect: GammaA S^2"),
    EFFECTIVE("etaDEff", eff.etaD, 25, "um2/s2", "etaD in effect: etaD S^2"),
    EFFECTIVE("DMaxEff", eff.DMax, 26, "um/s", "DMax in effect: DMax S"),
    EFFECTIVE("zeta0Eff", eff.zeta0, 27, "s", "zeta0 in effect: zeta0 / S"),
    EFFECTIVE("zetaMinEff", eff.zetaMin, 28, "s", "zetaMin in effect: zetaMin / S"),
    EFFECTIVE("zetaMaxEff", eff.zetaMax, 29, "s", "zetaMax in effect: zetaMax / S"),
    EFFECTIVE("a0Eff", eff.a0, 30, "1/s", "a0 in effect: a0 S"),
    EFFECTIVE("D0Eff", eff.D0, 31, "um/s", "D0 in effect: D0 S"),
    EFFECTIVE("stepLimit", stepLimit, 32, "s",
              "largest step of the documented range without a sample of delay (Gauss-Seidel)"),
    EFFECTIVE("stepLimitDelayed", stepLimitDelayed, 33, "s",
              "largest step of the documented range with one sample of delay (Jacobi)"),
    REAL_OUTPUT("piIntegral", pi.integral, 40, "um",
        "mode 2: integral action I of the PI, u_d = xd + tauFf dxd - piKp e - I (0 otherwise)"),
    REAL_OUTPUT("piKp", pi.gains.kp, 41, "",
        "mode 2: proportional gain of the next sample: that of the last step size (pole placement, pi_baseline.h; 0 otherwise)"),
    REAL_OUTPUT("piKi", pi.gains.ki, 42, "1/s",
        "mode 2: integral gain of the next sample (0 otherwise)"),
    REAL_OUTPUT("chatter", chatter, 50, "",
        "share of the command's step-to-step motion dv that is a period-2 oscillation of the sampled "
        "loop, not tracking or sensor noise (0..1; exponentially weighted over 512 steps; warning at 0.3)"),
    REAL_OUTPUT("dvRms", dvRms, 51, "A",
        "rms of the command's increment dv = v_k - v_k-1 per step, over the same 512 steps"),
    REAL_OUTPUT("xHat", xHat, 52, "um",
        "mode 1: the x the law used at this sample (the measurement filter's estimate; x without it)"),
    EFFECTIVE("tauMinEff", eff.tauMin, 53, "s", "tauMin in effect: tauMin, or tauModel when tauMin = 0"),
    EFFECTIVE("filterTauEff", eff.filterTau, 54, "s", "filterTau in effect: filterTau / S (0: no filter)"),
    BOOLEAN_OUTPUT("inFunnel", inFunnel, 0, 1.0,
                   "false at a sample at which the error had reached or left the funnel (modes 1 "
                   "and 2: the funnel was then re-initialised; in mode 2 it is only monitored)"),
    BOOLEAN_OUTPUT("saturated", saturated, 1, 0.0,
                   "true in a saturation episode: from a sample cut at vMin or vMax until the command has "
                   "stayed inside for tauModel"),
    INTEGER_OUTPUT("funnelResets", funnelResets, 11,
                   "re-initialisations of the performance function after a funnel exit"),
    INTEGER_OUTPUT("inverseEvaluations", inverseEvaluations, 10,
                   "evaluations of Pi^_k the inverse used at this sample (at most 64)"),

    INTEGER_PARAMETER("mode", mode, 0, 1.0,
                      "0 = compensator only (v = Pi^-1[xd]), 1 = prescribed performance adaptive control, "
                      "2 = baseline: v = Pi^-1[xd + tauFf dxd - piKp e - piIntegral] (inverse, feedforward, PI)"),
    REAL_PARAMETER("piSpeed", piSpeed, 640, 2.5, "",
                   "mode 2: the PI's closed-loop time constant is tauModel / piSpeed (>= 1; gains by "
                   "pole placement for the sampled first-order actuator, docs/model.md §8.6)"),

    /* the estimated model Pi^, default: the identified actuator (docs/model.md §2) */
    ASPI_MODEL_VARIABLES(est, "estimated model: "),

    /* the controller (docs/model.md §8; the paper's experiment values). The gains,
     * adaptation rates, bounds and initial estimates are given at the paper's time scale
     * tauModel = 0.1 s and scaled to tauModel (docs/timescale.md; in effect: *Eff). */
    REAL_PARAMETER("tauModel", ppc.tauModel, 618, ASPI_DEFAULT_TAU, "s",
                   "time constant of the actuator the gains are scaled to (the paper's: 0.1)"),
    REAL_PARAMETER("tauMin", ppc.tauMin, 619, ASPI_DEFAULT_TAU_MIN, "s",
                   "smallest time constant the actuator may have, <= tauModel; the step limits and "
                   "zetaCap cover [tauMin, tauModel] (0: tauMin = tauModel)"),
    REAL_PARAMETER("filterTau", ppc.filterTau, 620, 0.01, "s",
                   "measurement filter at tauModel = 0.1 s: the law uses the actuator model's prediction "
                   "of x corrected towards the measurement with this time constant (0: off; in effect: "
                   "filterTauEff)"),
    REAL_PARAMETER("vMin", ppc.vMin, 600, ASPI_DEFAULT_V_MIN, "A", "lower current limit of the inverse"),
    REAL_PARAMETER("vMax", ppc.vMax, 601, ASPI_DEFAULT_V_MAX, "A", "upper current limit of the inverse"),
    REAL_PARAMETER("k1", ppc.k1, 602, 45.0, "1/s", "feedback gain k1 at tauModel = 0.1 s (in effect: k1Eff)"),
    REAL_PARAMETER("etaZeta", ppc.etaZeta, 603, 1.0, "s", "adaptation gain eta_zeta of zetaHat at tauModel = 0.1 s (in effect: etaZetaEff)"),
    REAL_PARAMETER("GammaA", ppc.GammaA, 604, 1.0, "1/s2", "adaptation gain Gamma_a of aHat at tauModel = 0.1 s (in effect: GammaAEff)"),
    REAL_PARAMETER("etaD", ppc.etaD, 605, 40.0, "um2/s2", "adaptation gain eta_D of DHat at tauModel = 0.1 s (in effect: etaDEff)"),
    REAL_PARAMETER("rho0", ppc.rho0, 606, 1.0, "um", "performance function at t0: rho(t0)"),
    REAL_PARAMETER("rhoInf", ppc.rhoInf, 607, 0.07, "um", "steady-state performance function rho(inf) > 0"),
    REAL_PARAMETER("lambda", ppc.lambda, 608, 1.0, "1/s", "decay rate l of the performance function"),
    REAL_PARAMETER("Mlow", ppc.Mlow, 609, -10.0, "", "lower funnel factor (< 0): Mlow rho < e"),
    REAL_PARAMETER("Mup", ppc.Mup, 610, 10.0, "", "upper funnel factor (> 0): e < Mup rho"),
    REAL_PARAMETER("zeta0", ppc.zeta0, 611, 0.1, "s", "initial zetaHat at tauModel = 0.1 s (the paper's choice: tau; in effect: zeta0Eff)"),
    REAL_PARAMETER("a0", ppc.a0, 612, 0.0, "1/s", "initial aHat at tauModel = 0.1 s (in effect: a0Eff)"),
    REAL_PARAMETER("D0", ppc.D0, 613, 0.0, "um/s", "initial DHat at tauModel = 0.1 s (in effect: D0Eff)"),
    REAL_PARAMETER("zetaMin", ppc.zetaMin, 614, 0.01, "s", "projection: lower bound of zetaHat (> 0) at tauModel = 0.1 s (in effect: zetaMinEff)"),
    REAL_PARAMETER("zetaMax", ppc.zetaMax, 615, 0.3, "s", "projection: upper bound of zetaHat at tauModel = 0.1 s (in effect: zetaMaxEff)"),
    REAL_PARAMETER("DMax", ppc.DMax, 616, 20.0, "um/s", "projection: upper bound of DHat at tauModel = 0.1 s (in effect: DMaxEff)"),
    REAL_PARAMETER("satWidth", ppc.satWidth, 617, 1.0, "",
        "boundary layer of the robust term: sat(z1 / satWidth) (the paper: 1)"),
};

static void reset(void *data)
{
    ControllerData *d = (ControllerData *)data;
    aspi_memory_reset(&d->mem);
    ppc_reset(&d->ppc, &d->st);
    memset(&d->pi, 0, sizeof d->pi);
    chatter_reset(&d->mon);
    d->t0 = 0.0;
}

static int check_inputs(const ControllerData *d, char *msg, size_t msg_size)
{
    const struct { const char *name; double value; } in[] = {
        {"x", d->x}, {"xd", d->xd}, {"dxd", d->dxd},
    };
    size_t i;
    for (i = 0; i < sizeof in / sizeof in[0]; i++)
        if (!isfinite(in[i].value)) {
            return model_error(msg, msg_size, "%s = %g: input must be a finite number", in[i].name,
                               in[i].value);
        }
    return MODEL_OK;
}

/* Appends one warning to msg ("; " between warnings). */
static void note(char *msg, size_t msg_size, const char *fmt, ...)
{
    size_t used = strlen(msg);
    va_list args;
    if (used + 3 >= msg_size)
        return;
    if (used) {
        strcpy(msg + used, "; ");
        used += 2;
    }
    va_start(args, fmt);
    vsnprintf(msg + used, msg_size - used, fmt, args);
    va_end(args);
}

/* Takes the step's command into the chatter monitor and warns when an episode begins. */
static void monitor(ControllerData *d, double t, double h, char *msg, size_t msg_size)
{
    int begins = chatter_update(&d->mon, d->v, d->eff.vMax - d->eff.vMin, &d->chatter);
    d->dvRms = chatter_dv_rms(&d->mon);
    if (begins)
        note(msg, msg_size, "chatter: at t = %g the current v oscillates from step to step "
             "(chatter %.2f >= %g, rms dv %.3g A per step); likely causes: the step h = %g s is too "
             "large for the actuator's time constant, or tauModel = %g s overestimates it (the true "
             "tau is smaller); use a smaller step, set tauMin to the smallest tau the actuator "
             "may have (now %g s), or set tauModel to the actuator's tau (docs/model.md 8.7)",
             t, d->chatter, CHATTER_ON, d->dvRms, h, d->ppc.tauModel, d->eff.tauMin);
}

/* The law at sample t for the step h: fills the outputs; commits the inverse's memory,
 * re-initialises the funnel after an exit (mode 1) and adapts the estimates only when
 * advance is set, then appends what is to be reported to msg. */
static void sample(ControllerData *d, double t, double h, int advance, char *msg,
                   size_t msg_size)
{
    PpcSample smp;
    AspiInverseResult inv;
    double tl = t - d->t0;
    int exited, cut;
    ppc_evaluate(&d->eff, &d->st, tl, h, d->x, d->xd, d->dxd, &smp);
    exited = smp.clipped;
    if (advance && exited && d->mode != 0) {
        double zeta = d->st.zetaHat, a = d->st.aHat;
        note(msg, msg_size, "inFunnel: at t = %g the tracking error e = %g reached or left the "
             "funnel (%g, %g); the performance function is re-initialised from the error",
             t, smp.e1, smp.funnelLow, smp.funnelUp);
        ppc_reinit(&d->eff, &d->st, tl, smp.e1, smp.zetaCap);
        if (d->mode == 2) {
            /* mode 2 only monitors the funnel: re-initialised for counting, the estimates
             * (unused) left at their initial values */
            d->st.zetaHat = zeta;
            d->st.aHat = a;
        }
        ppc_evaluate(&d->eff, &d->st, tl, h, d->x, d->xd, d->dxd, &smp);
    }
    if (d->mode == 2)
        d->ud = pi_command(&d->pi, smp.e1, d->xd, d->dxd);
    else
        d->ud = d->mode == 1 ? smp.ud : d->xd;
    if (advance)
        inv = aspi_inverse_step(&d->est, &d->mem, d->ud, d->eff.vMin, d->eff.vMax);
    else
        inv = aspi_inverse_solve(&d->est, &d->mem, d->ud, d->eff.vMin, d->eff.vMax);
    cut = inv.status == ASPI_INV_BELOW || inv.status == ASPI_INV_ABOVE;
    d->v = inv.v;
    d->inverseResidual = inv.residual;
    d->inverseEvaluations = inv.iterations;
    d->e = smp.eRaw;
    d->xHat = smp.x;
    d->rho = smp.rho;
    d->funnelLow = smp.funnelLow;
    d->funnelUp = smp.funnelUp;
    d->z1 = smp.z1;
    d->zetaHat = smp.zetaHat;
    d->zetaCap = smp.zetaCap;
    d->aHat = smp.aHat;
    d->DHat = smp.DHat;
    d->inFunnel = !exited;
    if (advance) {
        /* an episode: cut samples less than tauModel apart (the loop's time scale), so
         * that a command grazing the limit is one episode and one warning */
        if (cut) {
            if (!d->st.saturated) {
                note(msg, msg_size, "saturated: at t = %g the command u_d = %g um is out of "
                     "reach; v is held at the limit %g A (%g um short); the adaptation is held "
                     "while the command is cut", t, d->ud, d->v, inv.residual);
                d->st.saturations++;
            }
            d->st.saturated = 1;
            d->st.lastCut = tl;
        } else if (d->st.saturated && tl - d->st.lastCut >= d->eff.tauModel) {
            d->st.saturated = 0;
        }
        if (d->mode == 1) {
            ppc_observe(&d->eff, &d->st, &smp, d->ud + inv.residual);
            ppc_adapt(&d->eff, &d->st, &smp, h, cut);
        } else if (d->mode == 2) {
            pi_integrate(&d->pi, smp.e1, h, inv.status == ASPI_INV_BELOW ? -1 : (cut ? 1 : 0));
            /* the next sample's gains are this step's (pi_baseline.h: the first doStep keeps
             * the outputs of initialisation) */
            if (d->pi.gains.h != h)
                d->pi.gains = pi_gains(d->eff.tauModel, d->piSpeed, h);
        }
        monitor(d, t, h, msg, msg_size);
    }
    d->saturated = advance ? d->st.saturated : cut;
    d->funnelResets = d->st.funnelResets;
}

/* The parameters and the inputs as fmi2ExitInitializationMode requires them. */
static int check_parameters(const ControllerData *d, char *msg, size_t msg_size)
{
    if (aspi_params_check(&d->est, msg, msg_size) != 0)
        return MODEL_ERROR;
    if (ppc_params_check(&d->ppc, msg, msg_size) != 0)
        return MODEL_ERROR;
    if (d->mode < 0 || d->mode > 2) {
        snprintf(msg, msg_size, "mode = %d: must be 0 (compensator only), 1 (adaptive control) or "
                 "2 (inverse + PI baseline)", d->mode);
        return MODEL_ERROR;
    }
    if (pi_params_check(d->piSpeed, msg, msg_size) != 0)
        return MODEL_ERROR;
    return check_inputs(d, msg, msg_size);
}

static void set_limits(ControllerData *d)
{
    ppc_scale(&d->ppc, &d->eff);
    d->stepLimit = ppc_step_limit(&d->eff, 0);
    d->stepLimitDelayed = ppc_step_limit(&d->eff, 1);
}

static int initialize(void *data, double t0, char *msg, size_t msg_size)
{
    ControllerData *d = (ControllerData *)data;
    if (check_parameters(d, msg, msg_size) != MODEL_OK)
        return MODEL_ERROR;
    if (!isfinite(t0)) {
        snprintf(msg, msg_size, "startTime = %g: must be finite", t0);
        return MODEL_ERROR;
    }
    set_limits(d);
    aspi_memory_reset(&d->mem);
    ppc_reset(&d->eff, &d->st);
    memset(&d->pi, 0, sizeof d->pi);
    chatter_reset(&d->mon);
    d->chatter = d->dvRms = 0.0;
    if (d->mode == 2)
        d->pi.gains = pi_gains(d->eff.tauModel, d->piSpeed, 0.0);
    d->t0 = t0;
    msg[0] = '\0';
    sample(d, t0, 0.0, 0, msg, msg_size);
    msg[0] = '\0';
    return MODEL_OK;
}

/* C8 of docs/fmu-state.md: the outputs of the last sample as the state determines them.
 * They are computed from the inputs at the sample (which may have been set again since) and
 * the estimates before the adaptation, so what can be recomputed is compared and the rest is
 * held to the relations the law keeps between them. */
static int outputs_of_the_state(const ControllerData *d, double t, char *msg, size_t msg_size)
{
    const PpcParams *p = &d->eff;
    (void)t;
    if (!(d->zetaCap >= p->zetaMin && d->zetaCap <= p->zetaMax && d->zetaHat <= d->zetaCap))
        return model_error(msg, msg_size, "zetaCap = %g: outside [zetaMinEff, zetaMaxEff] = [%g, %g] or below "
                           "zetaHat = %g", d->zetaCap, p->zetaMin, p->zetaMax, d->zetaHat);
    if (d->st.funnelResets == 0 && (d->st.rho0 != p->rho0 || d->st.tReset != 0.0))
        return model_error(msg, msg_size, "rho: the performance function starts at rho0 = %g at %g although "
                           "funnelResets = 0 (never re-initialised: rho0 = %g at 0)", d->st.rho0, d->st.tReset,
                           p->rho0);
    if (d->st.hChecked > 0.0 && d->mode == 1 && !d->inFunnel && d->st.funnelResets == 0)
        return model_error(msg, msg_size, "inFunnel = 0: in mode 1 a funnel exit re-initialises the funnel, "
                           "but funnelResets = 0");
    if (d->st.hChecked > 0.0 && d->v != d->mem.v)
        return model_error(msg, msg_size, "v = %.17g is not the command the inverse committed last (%.17g)",
                           d->v, d->mem.v);
    return MODEL_OK;
}

/* C9 of docs/fmu-state.md: the chatter monitor and its outputs (checked after C8, which
 * holds v to the inverse's last command). */
static int monitor_of_the_state(const ControllerData *d, char *msg, size_t msg_size)
{
    const PpcParams *p = &d->eff;
    if (chatter_check(&d->mon, p->vMin, p->vMax, msg, msg_size) != 0)
        return MODEL_ERROR;
    if ((d->mon.samples > 0 && d->mon.vLast != d->v) ||
        d->chatter != chatter_value(&d->mon, p->vMax - p->vMin) || d->dvRms != chatter_dv_rms(&d->mon))
        return model_error(msg, msg_size, "chatter = %g, dvRms = %g: not those of the monitor's state "
                           "and the command v = %g", d->chatter, d->dvRms, d->v);
    return MODEL_OK;
}

/* The invariants C1-C10 of docs/fmu-state.md. */
static int validate_state(const void *data, double t0, double t, char *msg, size_t msg_size)
{
    const ControllerData *d = (const ControllerData *)data;
    const PpcParams *p = &d->eff;
    ControllerData expect;
    PpcState initial;
    PiState zero;
    if (check_parameters(d, msg, msg_size) != MODEL_OK)
        return MODEL_ERROR;
    if (aspi_memory_check(&d->est, &d->mem, msg, msg_size) != 0)
        return MODEL_ERROR;
    /* the derived parameters are those of the parameters */
    expect = *d;
    set_limits(&expect);
    if (memcmp(&expect.eff, &d->eff, sizeof d->eff) != 0 || expect.stepLimit != d->stepLimit ||
        expect.stepLimitDelayed != d->stepLimitDelayed)
        return model_error(msg, msg_size, "k1Eff = %g: the effective parameters are not those of "
                           "tauModel = %g", d->eff.k1, d->ppc.tauModel);
    if (ppc_state_check(p, &d->st, msg, msg_size) != 0)
        return MODEL_ERROR;
    if (d->st.filtered && (d->mode != 1 || !(p->filterTau > 0.0)))
        return model_error(msg, msg_size, "filterTau = %g, mode = %d: the measurement filter has a "
                           "sample although only mode 1 with filterTau > 0 uses it", d->ppc.filterTau,
                           d->mode);
    ppc_reset(p, &initial);
    if (d->mode != 1 && (d->st.zetaHat != initial.zetaHat || d->st.aHat != initial.aHat ||
                         d->st.DHat != initial.DHat || (d->mode == 0 && d->st.funnelResets != 0)))
        return model_error(msg, msg_size, "mode = %d (no adaptation) but the estimates moved", d->mode);
    memset(&zero, 0, sizeof zero);
    if (d->mode == 2 ? pi_state_check(&d->pi, p->tauModel, d->piSpeed, msg, msg_size) != 0
                     : memcmp(&zero, &d->pi, sizeof zero) != 0)
        return d->mode == 2 ? MODEL_ERROR
                            : model_error(msg, msg_size, "mode = %d but the PI's integral or gains "
                                          "(piIntegral = %g) are not 0", d->mode, d->pi.integral);
    if (d->funnelResets != d->st.funnelResets || (unsigned)d->saturated > 1u ||
        (unsigned)d->inFunnel > 1u)
        return model_error(msg, msg_size, "funnelResets = %d, saturated = %d, inFunnel = %d: outputs "
                           "inconsistent with the state", d->funnelResets, d->saturated, d->inFunnel);
    if (d->t0 != t0)
        return model_error(msg, msg_size, "the performance function starts at %g, not at startTime = %g",
                           d->t0, t0);
    if (!(d->v >= p->vMin && d->v <= p->vMax))
        return model_error(msg, msg_size, "v = %g: outside [vMin, vMax] = [%g, %g]", d->v, p->vMin, p->vMax);
    if (!(d->rho >= p->rhoInf && d->rho <= d->st.rho0 * (1.0 + 4.0 * DBL_EPSILON)) ||
        d->funnelLow != p->Mlow * d->rho || d->funnelUp != p->Mup * d->rho)
        return model_error(msg, msg_size, "rho = %g, funnelLow = %g, funnelUp = %g: not a funnel of "
                           "rho0 = %g, rhoInf = %g, Mlow = %g, Mup = %g", d->rho, d->funnelLow, d->funnelUp,
                           d->st.rho0, p->rhoInf, p->Mlow, p->Mup);
    if (!(d->zetaHat >= p->zetaMin && d->zetaHat <= p->zetaMax && d->DHat >= 0.0 && d->DHat <= p->DMax &&
          fabs(d->aHat) <= ASPI_PPC_LIMIT))
        return model_error(msg, msg_size, "outputs zetaHat = %g, DHat = %g, aHat = %g: outside their "
                           "projection bounds", d->zetaHat, d->DHat, d->aHat);
    if (d->inverseEvaluations < 0 || d->inverseEvaluations > ASPI_INVERSE_MAX_ITER)
        return model_error(msg, msg_size, "inverseEvaluations = %d: outside 0..%d", d->inverseEvaluations,
                           ASPI_INVERSE_MAX_ITER);
    if (outputs_of_the_state(d, t, msg, msg_size) != MODEL_OK)
        return MODEL_ERROR;
    return monitor_of_the_state(d, msg, msg_size);
}

static int do_step(void *data, double t, double h, char *msg, size_t msg_size)
{
    ControllerData *d = (ControllerData *)data;
    msg[0] = '\0';
    /* FMI 2.0 lets a master change the step: each new size is checked once (a size within
     * ASPI_STEP_SAME of the last one checked is the same, so that rounding in a master's
     * t_k+1 - t_k does not count as a change) */
    if (!(fabs(h - d->st.hChecked) <= ASPI_STEP_SAME * h)) {
        d->st.hChecked = h;
        /* the FMU cannot see the master's order: either limit, both named */
        if (d->mode == 1 && (h > d->stepLimit || h > d->stepLimitDelayed))
            note(msg, msg_size, "tauModel = %g s, tauMin = %g s: at t = %g the step h = %g s "
                 "exceeds the step limit %g s for a master without delay (Gauss-Seidel) or %g s "
                 "with one sample of delay (Jacobi); reduce the step, or set tauMin and tauModel "
                 "to the actuator's time constants (docs/timescale.md)", d->ppc.tauModel,
                 d->eff.tauMin, t, h, d->stepLimit, d->stepLimitDelayed);
    }
    sample(d, t, h, 1, msg, msg_size);
    return msg[0] ? MODEL_WARNING : MODEL_OK;
}

static const ModelInterface model = {
    .identifier = "AspiController",
    .guid = ASPI_CONTROLLER_GUID,
    .description = "Exact inverse compensator of an estimated asymmetric shifted Prandtl-Ishlinskii "
                   "(ASPI) hysteresis model with a prescribed performance adaptive controller "
                   "(Li, Su, Chen 2014)",
    .data_size = sizeof(ControllerData),
    .state_version = 5,
    MODEL_TABLE(variables),
    .default_step = ASPI_DEFAULT_STEP,
    .default_stop = 45.0,
    MODEL_FUNCTIONS,
};

MODEL_EXPORT(model)
