/* model.c of the AspiController FMU: the exact inverse compensator v = Pi^-1[u_d] of the
 * estimated ASPI model (docs/model.md §4) and the prescribed performance adaptive law
 * (docs/model.md §8, ppc.h), behind the glue's model interface (model.h).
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
#include <stddef.h>
#include <stdio.h>

#include "aspi_defaults.h"
#include "aspi_params.h"
#include "aspi_variables.h"
#include "hysteresis.h"
#include "inverse.h"
#include "model.h"
#include "ppc.h"

typedef struct {
    /* parameters */
    AspiParams est;     /* the estimated model Pi^ used by the inverse */
    PpcParams ppc;
    int mode;           /* 0: compensator only, 1: prescribed performance adaptive control */
    /* inputs */
    double x, xd, dxd;
    /* outputs */
    double v, ud, e, rho, funnelLow, funnelUp, z1, zetaHat, aHat, DHat, inverseResidual;
    int inFunnel;
    int inverseEvaluations;
    /* internal state */
    AspiMemory mem;     /* memory of Pi^ at the last committed v */
    PpcState st;
    double t0;          /* start time: rho is a function of t - t0 */
} ControllerData;

#define MODEL_DATA ControllerData
static const ModelVariable variables[] = {
    REAL_INPUT("x", x, 0, 0.0, "um", "measured displacement"),
    REAL_INPUT("xd", xd, 1, 0.0, "um", "reference displacement x_d"),
    REAL_INPUT("dxd", dxd, 2, 0.0, "um/s", "time derivative of the reference"),

    REAL_OUTPUT("v", v, 10, "A", "current command to the actuator, held over the step"),
    REAL_OUTPUT("ud", ud, 11, "um", "desired hysteresis output u_d (= xd in mode 0)"),
    REAL_OUTPUT("e", e, 12, "um", "tracking error x - xd"),
    REAL_OUTPUT("rho", rho, 13, "um", "performance function rho(t)"),
    REAL_OUTPUT("funnelLow", funnelLow, 14, "um", "lower funnel bound Mlow rho(t)"),
    REAL_OUTPUT("funnelUp", funnelUp, 15, "um", "upper funnel bound Mup rho(t)"),
    REAL_OUTPUT("z1", z1, 16, "", "transformed error (of the clipped s outside the funnel)"),
    REAL_OUTPUT("zetaHat", zetaHat, 17, "s", "adaptive estimate zetaHat of 1/b_p used at this sample"),
    REAL_OUTPUT("aHat", aHat, 18, "1/s", "adaptive estimate aHat of the plant's a used at this sample"),
    REAL_OUTPUT("DHat", DHat, 19, "um/s", "adaptive disturbance bound DHat used at this sample"),
    REAL_OUTPUT("inverseResidual", inverseResidual, 20, "um",
        "Pi^_k(v) - u_d left by the inverse (0 when u_d is reachable in [vMin, vMax])"),
    BOOLEAN_OUTPUT("inFunnel", inFunnel, 0, 1.0,
                   "false from the first sample at which the error reached or left the funnel"),
    INTEGER_OUTPUT("inverseEvaluations", inverseEvaluations, 10,
                   "evaluations of Pi^_k the inverse used at this sample (at most 64)"),

    INTEGER_PARAMETER("mode", mode, 0, 1.0,
                      "0 = compensator only (v = Pi^-1[xd]), 1 = prescribed performance adaptive control"),

    /* the estimated model Pi^, default: the identified actuator (docs/model.md §2) */
    ASPI_MODEL_VARIABLES(est, "estimated model: "),

    /* the controller (docs/model.md §8; the paper's experiment values) */
    REAL_PARAMETER("vMin", ppc.vMin, 600, ASPI_DEFAULT_V_MIN, "A", "lower current limit of the inverse"),
    REAL_PARAMETER("vMax", ppc.vMax, 601, ASPI_DEFAULT_V_MAX, "A", "upper current limit of the inverse"),
    REAL_PARAMETER("k1", ppc.k1, 602, 45.0, "1/s", "feedback gain k1"),
    REAL_PARAMETER("etaZeta", ppc.etaZeta, 603, 1.0, "", "adaptation gain eta_zeta of zetaHat"),
    REAL_PARAMETER("GammaA", ppc.GammaA, 604, 1.0, "1/s2", "adaptation gain Gamma_a of aHat"),
    REAL_PARAMETER("etaD", ppc.etaD, 605, 40.0, "um2/s2", "adaptation gain eta_D of DHat"),
    REAL_PARAMETER("rho0", ppc.rho0, 606, 1.0, "um", "performance function at t0: rho(t0)"),
    REAL_PARAMETER("rhoInf", ppc.rhoInf, 607, 0.07, "um", "steady-state performance function rho(inf) > 0"),
    REAL_PARAMETER("lambda", ppc.lambda, 608, 1.0, "1/s", "decay rate l of the performance function"),
    REAL_PARAMETER("Mlow", ppc.Mlow, 609, -10.0, "", "lower funnel factor (< 0): Mlow rho < e"),
    REAL_PARAMETER("Mup", ppc.Mup, 610, 10.0, "", "upper funnel factor (> 0): e < Mup rho"),
    REAL_PARAMETER("zeta0", ppc.zeta0, 611, 0.1, "s", "initial zetaHat (the paper's choice: tau)"),
    REAL_PARAMETER("a0", ppc.a0, 612, 0.0, "1/s", "initial aHat"),
    REAL_PARAMETER("D0", ppc.D0, 613, 0.0, "um/s", "initial DHat"),
    REAL_PARAMETER("zetaMin", ppc.zetaMin, 614, 0.01, "s", "projection: lower bound of zetaHat (> 0)"),
    REAL_PARAMETER("zetaMax", ppc.zetaMax, 615, 0.3, "s", "projection: upper bound of zetaHat"),
    REAL_PARAMETER("DMax", ppc.DMax, 616, 20.0, "um/s", "projection: upper bound of DHat"),
    REAL_PARAMETER("satWidth", ppc.satWidth, 617, 1.0, "",
        "boundary layer of the robust term: sat(z1 / satWidth) (the paper: 1)"),
};

static void reset(void *data)
{
    ControllerData *d = (ControllerData *)data;
    aspi_memory_reset(&d->mem);
    ppc_reset(&d->ppc, &d->st);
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

/* The law at sample t: fills the outputs; commits the inverse's memory and adapts the
 * estimates over h only when advance is set. Returns 1 on the first funnel exit in
 * mode 1 (to be reported), else 0. */
static int sample(ControllerData *d, double t, double h, int advance)
{
    PpcSample smp;
    AspiInverseResult inv;
    int first_exit = 0;
    ppc_evaluate(&d->ppc, &d->st, t - d->t0, d->x, d->xd, d->dxd, &smp);
    d->ud = d->mode == 1 ? smp.ud : d->xd;
    if (advance)
        inv = aspi_inverse_step(&d->est, &d->mem, d->ud, d->ppc.vMin, d->ppc.vMax);
    else
        inv = aspi_inverse_solve(&d->est, &d->mem, d->ud, d->ppc.vMin, d->ppc.vMax);
    d->v = inv.v;
    d->inverseResidual = inv.residual;
    d->inverseEvaluations = inv.iterations;
    d->e = smp.e1;
    d->rho = smp.rho;
    d->funnelLow = smp.funnelLow;
    d->funnelUp = smp.funnelUp;
    d->z1 = smp.z1;
    d->zetaHat = smp.zetaHat;
    d->aHat = smp.aHat;
    d->DHat = smp.DHat;
    if (advance) {
        if (d->mode == 1)
            first_exit = ppc_adapt(&d->ppc, &d->st, &smp, h);
        else
            ppc_monitor(&d->st, &smp);
        d->inFunnel = d->st.inFunnel;
    } else {
        d->inFunnel = d->st.inFunnel && !smp.clipped;
    }
    return first_exit;
}

/* The parameters and the inputs as fmi2ExitInitializationMode requires them. */
static int check_parameters(const ControllerData *d, char *msg, size_t msg_size)
{
    if (aspi_params_check(&d->est, msg, msg_size) != 0)
        return MODEL_ERROR;
    if (ppc_params_check(&d->ppc, msg, msg_size) != 0)
        return MODEL_ERROR;
    if (d->mode != 0 && d->mode != 1) {
        snprintf(msg, msg_size, "mode = %d: must be 0 (compensator only) or 1 (adaptive control)",
                 d->mode);
        return MODEL_ERROR;
    }
    return check_inputs(d, msg, msg_size);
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
    aspi_memory_reset(&d->mem);
    ppc_reset(&d->ppc, &d->st);
    d->t0 = t0;
    sample(d, t0, 0.0, 0);
    return MODEL_OK;
}

/* The invariants C1-C6 of docs/fmu-state.md. */
static int validate_state(const void *data, double t0, char *msg, size_t msg_size)
{
    const ControllerData *d = (const ControllerData *)data;
    const PpcParams *p = &d->ppc;
    PpcState initial;
    if (check_parameters(d, msg, msg_size) != MODEL_OK)
        return MODEL_ERROR;
    if (aspi_memory_check(&d->est, &d->mem, msg, msg_size) != 0)
        return MODEL_ERROR;
    if (!(d->st.zetaHat >= p->zetaMin && d->st.zetaHat <= p->zetaMax && d->st.DHat >= 0.0 &&
          d->st.DHat <= p->DMax && fabs(d->st.aHat) <= ASPI_PPC_LIMIT))
        return model_error(msg, msg_size, "estimates zetaHat = %g, DHat = %g, aHat = %g: outside their "
                           "projection bounds", d->st.zetaHat, d->st.DHat, d->st.aHat);
    ppc_reset(p, &initial);
    if (d->mode == 0 && (d->st.zetaHat != initial.zetaHat || d->st.aHat != initial.aHat ||
                         d->st.DHat != initial.DHat || d->st.warned))
        return model_error(msg, msg_size, "mode = 0 (no adaptation) but the estimates moved");
    if ((unsigned)d->st.inFunnel > 1u || (unsigned)d->st.warned > 1u || (d->st.warned && d->st.inFunnel))
        return model_error(msg, msg_size, "funnel flags inFunnel = %d, warned = %d are inconsistent",
                           d->st.inFunnel, d->st.warned);
    if (d->t0 != t0)
        return model_error(msg, msg_size, "the performance function starts at %g, not at startTime = %g",
                           d->t0, t0);
    if (!(d->v >= p->vMin && d->v <= p->vMax))
        return model_error(msg, msg_size, "v = %g: outside [vMin, vMax] = [%g, %g]", d->v, p->vMin, p->vMax);
    if (!(d->rho >= p->rhoInf && d->rho <= p->rho0 * (1.0 + 4.0 * DBL_EPSILON)) || d->funnelLow != p->Mlow * d->rho ||
        d->funnelUp != p->Mup * d->rho)
        return model_error(msg, msg_size, "rho = %g, funnelLow = %g, funnelUp = %g: not a funnel of "
                           "rho0 = %g, rhoInf = %g, Mlow = %g, Mup = %g", d->rho, d->funnelLow, d->funnelUp,
                           p->rho0, p->rhoInf, p->Mlow, p->Mup);
    if (!(d->zetaHat >= p->zetaMin && d->zetaHat <= p->zetaMax && d->DHat >= 0.0 && d->DHat <= p->DMax &&
          fabs(d->aHat) <= ASPI_PPC_LIMIT))
        return model_error(msg, msg_size, "outputs zetaHat = %g, DHat = %g, aHat = %g: outside their "
                           "projection bounds", d->zetaHat, d->DHat, d->aHat);
    if (d->inverseEvaluations < 0 || d->inverseEvaluations > ASPI_INVERSE_MAX_ITER)
        return model_error(msg, msg_size, "inverseEvaluations = %d: outside 0..%d", d->inverseEvaluations,
                           ASPI_INVERSE_MAX_ITER);
    return MODEL_OK;
}

static int do_step(void *data, double t, double h, char *msg, size_t msg_size)
{
    ControllerData *d = (ControllerData *)data;
    if (sample(d, t, h, 1)) {
        snprintf(msg, msg_size,
                 "inFunnel: at t = %g the tracking error e = %g reached or left the funnel "
                 "(%g, %g); z1 is computed from s clipped to the funnel edge, the estimates are "
                 "held while outside, and inFunnel stays false for the rest of the run",
                 t, d->e, d->funnelLow, d->funnelUp);
        return MODEL_WARNING;
    }
    return MODEL_OK;
}

static const ModelInterface model = {
    .identifier = "AspiController",
    .guid = ASPI_CONTROLLER_GUID,
    .description = "Exact inverse compensator of an estimated asymmetric shifted Prandtl-Ishlinskii "
                   "(ASPI) hysteresis model with a prescribed performance adaptive controller "
                   "(Li, Su, Chen 2014)",
    .data_size = sizeof(ControllerData),
    .state_version = 2,
    .variables = variables,
    .n_variables = sizeof variables / sizeof variables[0],
    .default_step = ASPI_DEFAULT_STEP,
    .default_stop = 45.0,
    .reset = reset,
    .initialize = initialize,
    .do_step = do_step,
    .validate_state = validate_state,
};

const ModelInterface *aspifmu_model(void)
{
    return &model;
}
