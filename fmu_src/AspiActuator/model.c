/* model.c of the AspiActuator FMU: the magnetostrictive actuator of Li, Su, Chen (2014)
 * as a plant: ASPI hysteresis u = Pi[v] (docs/model.md §2), first-order dynamics
 * tau dx/dt = -x + u discretised exactly (docs/model.md §7), and the sensor (sensor.h).
 *
 * Timing convention (zero-order hold, outputs are samples at the communication points):
 * - After fmi2ExitInitializationMode at t0: the memory has moved from 0 to the start
 *   value of v, u = Pi[v(t0)], the true displacement is x0 and the output x is the
 *   measurement of x0 (first noise sample, if noise is on).
 * - fmi2DoStep(t, h) holds the v set before the call over [t, t + h): it commits
 *   u = Pi[v] (rate independent, so u is constant over the step), advances the true
 *   displacement exactly, x(t + h) = e^{-h/tau} x(t) + (1 - e^{-h/tau}) u, and sets the
 *   output x to the measurement of x(t + h). After the call u is the hysteresis output
 *   held over the step just done (also its value at t + h), x the measured x(t + h).
 *   Step sizes may vary from step to step. Outputs do not depend on v set after the
 *   step: there is no direct feedthrough.
 * This is first_order_filter's convention (dynamics.h): with v_0 = the start value,
 * v_k set before the k-th step of size h, x_k = x(t0 + k h) and u_k = Pi[v_0..v_k]. */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>

#include "aspi_defaults.h"
#include "aspi_params.h"
#include "aspi_variables.h"
#include "dynamics.h"
#include "hysteresis.h"
#include "model.h"
#include "sensor.h"

typedef struct {
    /* parameters */
    AspiParams prm;
    double tau, x0, sensorResolution, noiseStd;
    int seed;
    /* input */
    double v;
    /* outputs */
    double x, u;
    /* internal state */
    double x_true;  /* displacement before the sensor */
    AspiMemory mem;
    SensorRng rng;
    double zoh_h;   /* step size the coefficients zoh were computed for (0: none yet) */
    FirstOrderStep zoh;
} ActuatorData;

#define MODEL_DATA ActuatorData
/* Defaults: aspi_defaults.h, the paper's identified actuator (docs/model.md §2) with
 * tau = 0.1 s unless built by aspifmu build --params. tests/test_fmu_actuator.py checks
 * them against aspi_params_paper(). */
static const ModelVariable variables[] = {
    REAL_INPUT("v", v, 0, 0.0, "A", "coil current, held over each step"),
    REAL_OUTPUT("x", x, 10, "um", "measured displacement at the communication point (after the sensor model)"),
    REAL_OUTPUT("u", u, 11, "um", "hysteresis output Pi[v] held over the last step"),

    ASPI_MODEL_VARIABLES(prm, ""),

    REAL_PARAMETER("tau", tau, 600, ASPI_DEFAULT_TAU, "s", "time constant of the dynamics tau dx/dt = -x + u, > 0"),
    REAL_PARAMETER("x0", x0, 601, 0.0, "um", "initial displacement x(t0)"),
    REAL_PARAMETER("sensorResolution", sensorResolution, 602, 0.0, "um",
                   "quantisation step of the measured x (0 = ideal; the experiment's sensor: 0.03553)"),
    REAL_PARAMETER("noiseStd", noiseStd, 603, 0.0, "um",
                   "standard deviation of the Gaussian sensor noise (0 = none)"),
    INTEGER_PARAMETER("seed", seed, 3, 1.0, "seed of the sensor noise stream"),
};

static void reset(void *data)
{
    ActuatorData *d = (ActuatorData *)data;
    aspi_memory_reset(&d->mem);
    sensor_rng_seed(&d->rng, d->seed);
    d->x_true = d->x0;
    d->x = d->x0;
    d->u = 0.0;
}

/* The parameters as fmi2ExitInitializationMode requires them. */
static int check_parameters(const ActuatorData *d, char *msg, size_t msg_size)
{
    if (aspi_params_check(&d->prm, msg, msg_size) != 0) return MODEL_ERROR;
    if (!(d->tau > 0.0 && d->tau <= ASPI_PARAM_LIMIT))
        return model_error(msg, msg_size, "tau = %g: the time constant must be finite, > 0 and <= %g", d->tau,
                           ASPI_PARAM_LIMIT);
    if (!(fabs(d->x0) <= ASPI_PARAM_LIMIT))
        return model_error(msg, msg_size, "x0 = %g: the initial displacement must be finite and within +-%g",
                           d->x0, ASPI_PARAM_LIMIT);
    if (sensor_check(d->sensorResolution, d->noiseStd, msg, msg_size) != 0) return MODEL_ERROR;
    return MODEL_OK;
}

/* The input as a step takes it: within it Pi[v] cannot overflow (ASPI_PARAM_LIMIT). */
static int check_input(const ActuatorData *d, char *msg, size_t msg_size)
{
    if (!(fabs(d->v) <= ASPI_PARAM_LIMIT))
        return model_error(msg, msg_size, "v = %g: the input must be finite and within +-%g A", d->v,
                           ASPI_PARAM_LIMIT);
    return MODEL_OK;
}

static int initialize(void *data, double t0, char *msg, size_t msg_size)
{
    ActuatorData *d = (ActuatorData *)data;
    (void)t0;
    if (check_parameters(d, msg, msg_size) != MODEL_OK || check_input(d, msg, msg_size) != MODEL_OK)
        return MODEL_ERROR;
    aspi_memory_reset(&d->mem);
    sensor_rng_seed(&d->rng, d->seed);
    d->u = aspi_commit(&d->prm, &d->mem, d->v);
    d->x_true = d->x0;
    d->x = sensor_measure(d->x_true, d->sensorResolution, d->noiseStd, &d->rng);
    d->zoh_h = 0.0;
    return MODEL_OK;
}

/* The invariants A1-A6 of docs/fmu-state.md. */
static int validate_state(const void *data, double t0, double t, char *msg, size_t msg_size)
{
    const ActuatorData *d = (const ActuatorData *)data;
    FirstOrderStep k;
    (void)t0;
    (void)t;
    if (check_parameters(d, msg, msg_size) != MODEL_OK) return MODEL_ERROR;
    if (aspi_memory_check(&d->prm, &d->mem, msg, msg_size) != 0) return MODEL_ERROR;
    if (d->u != aspi_eval(&d->prm, &d->mem, d->mem.v))
        return model_error(msg, msg_size, "u = %g is not Pi = %g at the last committed input v = %g", d->u,
                           aspi_eval(&d->prm, &d->mem, d->mem.v), d->mem.v);
    if (!isfinite(d->x_true) ||
        !(fabs(d->x - d->x_true) <= SENSOR_GAUSSIAN_MAX * d->noiseStd + d->sensorResolution +
                                    4.0 * DBL_EPSILON * fabs(d->x_true)))
        return model_error(msg, msg_size, "x = %g is not a measurement of the true displacement %g "
                           "(noiseStd = %g, sensorResolution = %g)", d->x, d->x_true, d->noiseStd,
                           d->sensorResolution);
    if (sensor_rng_check(&d->rng, d->seed, d->noiseStd, msg, msg_size) != 0) return MODEL_ERROR;
    k = first_order_coefficients(d->zoh_h, d->tau);
    if (d->zoh_h != 0.0 && !(d->zoh_h > 0.0 && k.decay == d->zoh.decay && k.gain == d->zoh.gain))
        return model_error(msg, msg_size, "cached step coefficients (h = %g) are not those of tau = %g",
                           d->zoh_h, d->tau);
    return MODEL_OK;
}

static int do_step(void *data, double t, double h, char *msg, size_t msg_size)
{
    ActuatorData *d = (ActuatorData *)data;
    (void)t;
    if (check_input(d, msg, msg_size) != MODEL_OK) return MODEL_ERROR; /* nothing changed yet */
    if (h != d->zoh_h) { /* h rarely changes: exp and expm1 once per step size */
        d->zoh = first_order_coefficients(h, d->tau);
        d->zoh_h = h;
    }
    d->u = aspi_commit(&d->prm, &d->mem, d->v);
    d->x_true = first_order_step(d->zoh, d->x_true, d->u);
    d->x = sensor_measure(d->x_true, d->sensorResolution, d->noiseStd, &d->rng);
    return MODEL_OK;
}

static const ModelInterface model = {
    .identifier = "AspiActuator",
    .guid = ASPI_ACTUATOR_GUID,
    .description = "Magnetostrictive actuator: asymmetric shifted Prandtl-Ishlinskii (ASPI) hysteresis "
                   "followed by first-order dynamics and a quantising, noisy displacement sensor "
                   "(Li, Su, Chen 2014)",
    .data_size = sizeof(ActuatorData),
    .state_version = 3,
    MODEL_TABLE(variables),
    .default_step = ASPI_DEFAULT_STEP,
    .default_stop = 10.0,
    MODEL_FUNCTIONS,
};

MODEL_EXPORT(model)
