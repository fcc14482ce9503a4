/* model.c of the AspiReference FMU: the reference signal x_d(t) and its derivative for the
 * closed loop, so that a tool or a bench that connects FMUs only (an SSP, a HIL rig) has
 * the reference inside the system.
 *
 *   kind 0: x_d = offset, dx_d = 0
 *   kind 1: x_d = offset + amplitude sin(omega t + phase), dx_d = amplitude omega cos(omega t + phase)
 *   kind 2: x_d = offset before stepTime[1], stepLevel[i] from stepTime[i] on (i = 1..nSteps,
 *           times strictly increasing), dx_d = 0 (the jumps are not differentiated)
 *
 * The defaults (kind 1, amplitude 5, omega 1) are the README's reference x_d = 5 sin t.
 * Timing: the outputs are the signal at the communication point: f(t0) after
 * fmi2ExitInitializationMode, f(t + h) after fmi2DoStep(t, h). There are no inputs. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>

#include "model.h"

#define N_STEPS 8

typedef struct {
    /* parameters */
    int kind, nSteps;
    double amplitude, omega, phase, offset;
    double stepTime[N_STEPS], stepLevel[N_STEPS];
    /* outputs */
    double xd, dxd;
} ReferenceData;

#define MODEL_DATA ReferenceData
#define STEP_ROWS(i)                                                                          \
    REAL_PARAMETER("stepTime[" #i "]", stepTime[i - 1], 200 + i, (double)i, "s",            \
                   "kind 2: time of step " #i " (used when nSteps >= " #i ")"),               \
    REAL_PARAMETER("stepLevel[" #i "]", stepLevel[i - 1], 300 + i, 0.0, "um",               \
                   "kind 2: x_d from stepTime[" #i "] on")
static const ModelVariable variables[] = {
    REAL_OUTPUT("xd", xd, 10, "um", "reference displacement x_d at the communication point"),
    REAL_OUTPUT("dxd", dxd, 11, "um/s", "time derivative of x_d at the communication point (0 for kinds 0, 2)"),

    INTEGER_PARAMETER("kind", kind, 0, 1.0, "0 = constant offset, 1 = sine, 2 = steps"),
    REAL_PARAMETER("amplitude", amplitude, 100, 5.0, "um", "kind 1: amplitude of the sine"),
    REAL_PARAMETER("omega", omega, 101, 1.0, "rad/s", "kind 1: angular frequency of the sine, >= 0"),
    REAL_PARAMETER("phase", phase, 102, 0.0, "rad", "kind 1: phase of the sine at t = 0"),
    REAL_PARAMETER("offset", offset, 103, 0.0, "um",
                   "kind 0: x_d; kind 1: added to the sine; kind 2: x_d before the first step"),
    INTEGER_PARAMETER("nSteps", nSteps, 1, 0.0, "kind 2: number of steps used, 0 to 8"),
    STEP_ROWS(1), STEP_ROWS(2), STEP_ROWS(3), STEP_ROWS(4),
    STEP_ROWS(5), STEP_ROWS(6), STEP_ROWS(7), STEP_ROWS(8),
};

/* Magnitude bound of the reference's Real parameters, the actuator's (aspi_params.h): within
 * it x_d and dx_d are finite at every t (|x_d| <= |offset| + |amplitude| <= 2e12,
 * |dx_d| <= amplitude omega <= 1e24), so no parameter accepted at initialisation can make a
 * later step fail. */
#define REFERENCE_LIMIT 1e12

static void evaluate(ReferenceData *d, double t)
{
    int i;
    double arg;
    switch (d->kind) {
    case 1:
        arg = d->omega * t + d->phase;
        if (!isfinite(arg)) /* |t| > 1e296: the phase is not resolvable in a double at all */
            arg = d->phase;
        d->xd = d->offset + d->amplitude * sin(arg);
        d->dxd = d->amplitude * d->omega * cos(arg);
        break;
    case 2:
        d->xd = d->offset;
        for (i = 0; i < d->nSteps && d->stepTime[i] <= t; i++) d->xd = d->stepLevel[i];
        d->dxd = 0.0;
        break;
    default:
        d->xd = d->offset;
        d->dxd = 0.0;
    }
}

static void reset(void *data)
{
    ReferenceData *d = (ReferenceData *)data;
    d->xd = d->offset;
    d->dxd = 0.0;
}

static int check_parameters(const ReferenceData *d, char *msg, size_t msg_size)
{
    const struct { const char *name; double value; } real[] = {
        {"amplitude", d->amplitude}, {"omega", d->omega}, {"phase", d->phase}, {"offset", d->offset},
    };
    size_t k;
    int i;
    if (d->kind < 0 || d->kind > 2)
        return model_error(msg, msg_size, "kind = %d: must be 0 (constant), 1 (sine) or 2 (steps)", d->kind);
    for (k = 0; k < sizeof real / sizeof real[0]; k++)
        if (!(fabs(real[k].value) <= REFERENCE_LIMIT))
            return model_error(msg, msg_size, "%s = %g: must be finite and within +-%g", real[k].name,
                               real[k].value, REFERENCE_LIMIT);
    if (d->omega < 0.0)
        return model_error(msg, msg_size, "omega = %g: the angular frequency must be >= 0", d->omega);
    if (d->nSteps < 0 || d->nSteps > N_STEPS)
        return model_error(msg, msg_size, "nSteps = %d: must be 0 to %d", d->nSteps, N_STEPS);
    for (i = 0; i < d->nSteps; i++) {
        if (!isfinite(d->stepTime[i]))
            return model_error(msg, msg_size, "stepTime[%d] = %g: must be finite", i + 1, d->stepTime[i]);
        if (i > 0 && !(d->stepTime[i] > d->stepTime[i - 1])) /* either one may be the wrong one */
            return model_error(msg, msg_size, "stepTime[%d] = %g: must be later than stepTime[%d] = %g (the "
                               "times in use, 1..nSteps = %d, increase)", i + 1, d->stepTime[i], i,
                               d->stepTime[i - 1], d->nSteps);
        if (!(fabs(d->stepLevel[i]) <= REFERENCE_LIMIT))
            return model_error(msg, msg_size, "stepLevel[%d] = %g: must be finite and within +-%g", i + 1,
                               d->stepLevel[i], REFERENCE_LIMIT);
    }
    return MODEL_OK;
}

static int initialize(void *data, double t0, char *msg, size_t msg_size)
{
    ReferenceData *d = (ReferenceData *)data;
    if (check_parameters(d, msg, msg_size) != MODEL_OK) return MODEL_ERROR;
    evaluate(d, t0);
    return MODEL_OK;
}

/* R1, R2 of docs/fmu-state.md: the outputs are a function of the parameters and the time,
 * so they are recomputed at the communication point t and must be the blob's, bit for bit. */
static int validate_state(const void *data, double t0, double t, char *msg, size_t msg_size)
{
    const ReferenceData *d = (const ReferenceData *)data;
    ReferenceData expect = *d;
    (void)t0;
    if (check_parameters(d, msg, msg_size) != MODEL_OK)
        return MODEL_ERROR;
    evaluate(&expect, t);
    if (expect.xd != d->xd || expect.dxd != d->dxd)
        return model_error(msg, msg_size, "xd = %g, dxd = %g: not the signal of kind %d at t = %.17g (%g, %g)",
                           d->xd, d->dxd, d->kind, t, expect.xd, expect.dxd);
    return MODEL_OK;
}

static int do_step(void *data, double t, double h, char *msg, size_t msg_size)
{
    (void)msg;
    (void)msg_size;
    evaluate((ReferenceData *)data, t + h);
    return MODEL_OK;
}

static const ModelInterface model = {
    .identifier = "AspiReference",
    .guid = "{918e02ad-00dc-4641-9390-22012de76c9f}",
    .description = "Reference signal x_d(t) and its derivative for the ASPI closed loop: "
                   "a constant, a sine or steps",
    .data_size = sizeof(ReferenceData),
    .state_version = 1,
    MODEL_TABLE(variables),
    .default_step = 1e-3,
    .default_stop = 10.0,
    MODEL_FUNCTIONS,
};

MODEL_EXPORT(model)
