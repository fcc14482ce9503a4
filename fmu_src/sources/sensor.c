/* sensor.c: quantisation and seeded Gaussian noise of the displacement sensor. */
#include "sensor.h"

#include <math.h>
#include <stdio.h>

static uint64_t splitmix64(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void sensor_rng_seed(SensorRng *rng, int seed)
{
    rng->key = splitmix64((uint64_t)(int64_t)seed ^ 0x5eed5eed5eed5eedULL);
    rng->counter = 0;
}

/* uniform in (0, 1]: 53 random bits */
static double next_uniform(SensorRng *rng)
{
    uint64_t z = splitmix64(rng->key + 0x9e3779b97f4a7c15ULL * ++rng->counter);
    return ((double)(z >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

double sensor_gaussian(SensorRng *rng)
{
    const double two_pi = 6.283185307179586476925286766559;
    double u1 = next_uniform(rng);
    double u2 = next_uniform(rng);
    return sqrt(-2.0 * log(u1)) * cos(two_pi * u2);
}

int sensor_check(double resolution, double noise_std, char *msg, size_t msg_size)
{
    const char *name = NULL;
    double value = 0.0;
    if (!(resolution >= 0.0 && resolution <= SENSOR_LIMIT)) { name = "sensorResolution"; value = resolution; }
    else if (!(noise_std >= 0.0 && noise_std <= SENSOR_LIMIT)) { name = "noiseStd"; value = noise_std; }
    if (!name) return 0;
    if (msg && msg_size > 0)
        snprintf(msg, msg_size, "%s = %g: must be finite, >= 0 and <= %g (0 = ideal sensor)", name, value,
                 SENSOR_LIMIT);
    return 1;
}

int sensor_rng_check(const SensorRng *rng, int seed, double noise_std, char *msg, size_t msg_size)
{
    SensorRng fresh;
    const char *why = NULL;
    sensor_rng_seed(&fresh, seed);
    if (rng->key != fresh.key) why = "its key is not that of the seed";
    else if (rng->counter % 2u != 0u) why = "it drew an odd number of words (each sample takes two)";
    else if (noise_std == 0.0 && rng->counter != 0u) why = "it drew samples although noiseStd = 0";
    if (!why) return 0;
    if (msg && msg_size > 0) snprintf(msg, msg_size, "sensor noise generator (seed = %d): %s", seed, why);
    return 1;
}

double sensor_measure(double x_true, double resolution, double noise_std, SensorRng *rng)
{
    double y = x_true;
    if (noise_std > 0.0) y += noise_std * sensor_gaussian(rng);
    if (resolution > 0.0) {
        /* Beyond 2^52 steps every double is already a multiple of the step to rounding, and
         * y / resolution may overflow (a tiny step): leave y as it is then, never inf. */
        double steps = y / resolution;
        if (fabs(steps) < 4503599627370496.0) y = resolution * round(steps);
    }
    return y;
}
