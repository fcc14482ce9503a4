/* sensor.h: the displacement sensor of the experiment (docs/model.md §7): the true x
 * plus seeded Gaussian noise, quantised to the sensor's resolution,
 *     x_meas = Q(x + noiseStd * n_k),   Q(y) = res * round(y / res)   (res = 0: Q(y) = y),
 * (Q(y) = y where |y / res| >= 2^52: the step is below the resolution of y as a double),
 * i.e. noise enters before the ADC. n_k is a standard normal sample from a counter-based
 * generator (splitmix64 of seed and a draw counter, Box-Muller), so the whole stream is
 * determined by the two integers in SensorRng: saving and restoring them (they live in
 * the model data, hence in the FMU state) reproduces the noise exactly. No draws are
 * made while noiseStd = 0. */
#ifndef ASPI_SENSOR_H
#define ASPI_SENSOR_H

#include <stddef.h>
#include <stdint.h>

#include "aspi_params.h"

/* Largest sensorResolution and noiseStd accepted: far beyond any sensor, and small enough
 * that x + noise can never overflow (the bound of the model's parameters). */
#define SENSOR_LIMIT ASPI_PARAM_LIMIT

/* Largest |n| a standard normal sample of sensor_gaussian can have: the uniforms are in
 * [2^-53, 1], so sqrt(-2 ln 2^-53) = 8.57. */
#define SENSOR_GAUSSIAN_MAX 8.6

typedef struct {
    uint64_t key;      /* derived from the seed */
    uint64_t counter;  /* number of 64-bit outputs used so far */
} SensorRng;

/* Starts the stream of the given seed (any int; distinct seeds give distinct streams). */
void sensor_rng_seed(SensorRng *rng, int seed);

/* Next standard normal sample (uses two 64-bit outputs). */
double sensor_gaussian(SensorRng *rng);

/* Checks the sensor settings (finite, >= 0, at most SENSOR_LIMIT). Returns 0 when valid,
 * else non-zero with a message that starts with the variable name
 * ("sensorResolution = -1: ..."). */
int sensor_check(double resolution, double noise_std, char *msg, size_t msg_size);

/* 0 when rng is a state of the stream of this seed that draws of sensor_measure with this
 * noise_std can reach (the seed's key, an even number of draws, none without noise);
 * else 1 and msg says which. */
int sensor_rng_check(const SensorRng *rng, int seed, double noise_std, char *msg, size_t msg_size);

/* The measurement of x_true (draws one sample when noise_std > 0). */
double sensor_measure(double x_true, double resolution, double noise_std, SensorRng *rng);

#endif
