/* pi_baseline.c: the inverse + feedforward + PI baseline of mode 2 (see pi_baseline.h). */
#include "pi_baseline.h"

#include <math.h>
#include <stdio.h>

#define SPEED_MAX 1e6

static double bounded(double v)
{
    if (v != v)
        return 0.0;
    return v > ASPI_PI_LIMIT ? ASPI_PI_LIMIT : (v < -ASPI_PI_LIMIT ? -ASPI_PI_LIMIT : v);
}

int pi_params_check(double speed, char *msg, size_t msg_size)
{
    if (!(speed >= 1.0 && speed <= SPEED_MAX)) {
        if (msg && msg_size)
            snprintf(msg, msg_size, "piSpeed = %g: must lie in [1, %g] (the baseline's closed "
                     "loop is tauModel / piSpeed, not slower than the actuator)", speed, SPEED_MAX);
        return 1;
    }
    return 0;
}

PiGains pi_gains(double tau, double speed, double h)
{
    PiGains g;
    /* q = 1 - phi and a = 1 - p without cancellation for h << tau */
    double q = -expm1(-h / tau), a = -expm1(-h * speed / tau);
    g.h = h;
    if (!(h > 0.0) || !(q > 0.0) || !(a > 0.0)) {
        /* the h -> 0 limits: a / q -> speed, a^2 / (q h) -> speed^2 / tau */
        g.kp = 2.0 * speed - 1.0;
        g.ki = speed * speed / tau;
        g.tauFf = tau;
    } else {
        g.kp = 2.0 * a / q - 1.0;
        g.ki = a * a / (q * h);
        g.tauFf = h / q;
    }
    return g;
}

double pi_command(const PiState *st, double e, double xd, double dxd)
{
    const PiGains *g = &st->gains;
    return bounded(bounded(xd) + bounded(g->tauFf * dxd) - bounded(g->kp * e) - st->integral);
}

void pi_integrate(PiState *st, double e, double h, int cut)
{
    double step = bounded(st->gains.ki * h * e);
    /* u_d falls with the integral: a positive step pushes u_d down */
    if ((cut < 0 && step > 0.0) || (cut > 0 && step < 0.0))
        return;
    st->integral = bounded(st->integral + step);
}

int pi_state_check(const PiState *st, double tau, double speed, char *msg, size_t msg_size)
{
    PiGains g;
    if (!(fabs(st->integral) <= ASPI_PI_LIMIT)) {
        if (msg && msg_size)
            snprintf(msg, msg_size, "piIntegral = %g: must be finite, |piIntegral| <= %g",
                     st->integral, ASPI_PI_LIMIT);
        return 1;
    }
    if (!(st->gains.h >= 0.0 && isfinite(st->gains.h))) {
        if (msg && msg_size)
            snprintf(msg, msg_size, "piKp: the step %g the gains are for must be finite and >= 0",
                     st->gains.h);
        return 1;
    }
    g = pi_gains(tau, speed, st->gains.h);
    if (g.kp != st->gains.kp || g.ki != st->gains.ki || g.tauFf != st->gains.tauFf) {
        if (msg && msg_size)
            snprintf(msg, msg_size, "piKp = %g, piKi = %g: not the gains of tauModel = %g, "
                     "piSpeed = %g at the step %g", st->gains.kp, st->gains.ki, tau, speed,
                     st->gains.h);
        return 1;
    }
    return 0;
}
