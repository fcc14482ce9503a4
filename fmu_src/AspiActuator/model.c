/* model.c of the AspiActuator FMU: the magnetostrictive actuator of Li, Su, Chen (2014)
 * as a plant: ASPI hysteresis u = Pi[v] (MODEL.md section 2), first-order dynamics
 * tau dx/dt = -x + u discretised exactly (section 7), and the sensor (sensor.h).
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
#include <math.h>
#include <stddef.h>
#include <stdio.h>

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
} ActuatorData;

#define OFF(field) offsetof(ActuatorData, field)

#define PAR(name, field, vr, start, unit, desc) \
    {name, MV_REAL, vr, MV_PARAMETER, MV_FIXED, start, unit, desc, OFF(field)}
#define IPAR(name, field, vr, start, desc) \
    {name, MV_INTEGER, vr, MV_PARAMETER, MV_FIXED, start, "", desc, OFF(field)}
/* Defaults: the identified actuator of the paper (MODEL.md section 2), tau = 0.1 s.
 * tests/test_fmu_actuator.py checks them against aspi_params_paper(). */
static const ModelVariable variables[] = {
    {"v", MV_REAL, 0, MV_INPUT, MV_CONTINUOUS, 0.0, "A", "coil current, held over each step", OFF(v)},
    {"x", MV_REAL, 10, MV_OUTPUT, MV_CONTINUOUS, 0.0, "um",
     "measured displacement at the communication point (after the sensor model)", OFF(x)},
    {"u", MV_REAL, 11, MV_OUTPUT, MV_CONTINUOUS, 0.0, "um",
     "hysteresis output Pi[v] held over the last step", OFF(u)},

    ASPI_MODEL_VARIABLES(ActuatorData, prm, ""),

    PAR("tau", tau, 600, 0.1, "s", "time constant of the dynamics tau dx/dt = -x + u, > 0"),
    PAR("x0", x0, 601, 0.0, "um", "initial displacement x(t0)"),
    PAR("sensorResolution", sensorResolution, 602, 0.0, "um",
        "quantisation step of the measured x (0 = ideal; the experiment's sensor: 0.03553)"),
    PAR("noiseStd", noiseStd, 603, 0.0, "um", "standard deviation of the Gaussian sensor noise (0 = none)"),
    IPAR("seed", seed, 3, 1.0, "seed of the sensor noise stream"),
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

static int initialize(void *data, double t0, char *msg, size_t msg_size)
{
    ActuatorData *d = (ActuatorData *)data;
    (void)t0;
    if (aspi_params_check(&d->prm, msg, msg_size) != 0) return MODEL_ERROR;
    if (!isfinite(d->tau) || d->tau <= 0.0) {
        snprintf(msg, msg_size, "tau = %g: the time constant must be finite and > 0", d->tau);
        return MODEL_ERROR;
    }
    if (!isfinite(d->x0)) {
        snprintf(msg, msg_size, "x0 = %g: the initial displacement must be finite", d->x0);
        return MODEL_ERROR;
    }
    if (sensor_check(d->sensorResolution, d->noiseStd, msg, msg_size) != 0) return MODEL_ERROR;
    if (!isfinite(d->v)) {
        snprintf(msg, msg_size, "v = %g: the input must be finite", d->v);
        return MODEL_ERROR;
    }
    aspi_memory_reset(&d->mem);
    sensor_rng_seed(&d->rng, d->seed);
    d->u = aspi_commit(&d->prm, &d->mem, d->v);
    d->x_true = d->x0;
    d->x = sensor_measure(d->x_true, d->sensorResolution, d->noiseStd, &d->rng);
    return MODEL_OK;
}

static int do_step(void *data, double t, double h, char *msg, size_t msg_size)
{
    ActuatorData *d = (ActuatorData *)data;
    FirstOrderStep k;
    (void)t;
    /* defensive: a deserialized state could carry counts outside the arrays */
    if (d->prm.nPlay < 0 || d->prm.nPlay > ASPI_MAX_PLAY || d->prm.nShift < 0 || d->prm.nShift > ASPI_MAX_SHIFT) {
        snprintf(msg, msg_size, "nPlay = %d, nShift = %d: out of capacity", d->prm.nPlay, d->prm.nShift);
        return MODEL_ERROR;
    }
    if (!isfinite(d->v)) {
        snprintf(msg, msg_size, "v = %g: the input must be finite", d->v);
        return MODEL_ERROR;
    }
    d->u = aspi_commit(&d->prm, &d->mem, d->v);
    k = first_order_coefficients(h, d->tau);
    d->x_true = first_order_step(k, d->x_true, d->u);
    d->x = sensor_measure(d->x_true, d->sensorResolution, d->noiseStd, &d->rng);
    return MODEL_OK;
}

static const ModelInterface model = {
    "AspiActuator",
    "{b7d3c2a4-6e1f-4a58-9c0d-2f8e7a1b3c95}",
    "Magnetostrictive actuator: asymmetric shifted Prandtl-Ishlinskii (ASPI) hysteresis followed by "
    "first-order dynamics and a quantising, noisy displacement sensor (Li, Su, Chen 2014)",
    sizeof(ActuatorData),
    1,
    variables,
    sizeof variables / sizeof variables[0],
    1e-3,
    10.0,
    reset,
    initialize,
    do_step,
};

const ModelInterface *aspifmu_model(void)
{
    return &model;
}
