/* pi_baseline.h: the baseline controller of the AspiController's mode 2 (docs/model.md §8.6):
 * the exact inverse v = Pi^-1[u_d] of the estimated model, the feedforward of the reference
 * for the first-order actuator tau x' = -x + u, and a discrete PI on the error, sampled
 * with the communication step h (zero-order hold):
 *
 *   e = x - x_d,   u_d = x_d + tauFf dx_d - kp e - I,   I <- I + ki h e
 *
 * Feedforward: with u held over [t, t + h) the actuator gives x(t + h) = phi x(t) +
 * (1 - phi) u, phi = e^{-h/tau}; for a reference that is linear over the step,
 * x_d(t + h) = phi x_d + (1 - phi) u holds for u = x_d + tauFf dx_d with
 * tauFf = h / (1 - phi) (-> tau + h/2 for h << tau, tau at h = 0).
 *
 * Gains (pole placement for the zero-order-hold plant): with the feedforward exact, the
 * error and the integral form e+ = phi e - (1 - phi)(kp e + I), I+ = I + ki h e, whose
 * characteristic polynomial is set to (z - p)^2 with p = e^{-h/T}, T = tau / speed (a
 * double real pole: no overshoot of the linear loop, no oscillating pole at any h):
 *
 *   kp = 2 (1 - p) / (1 - phi) - 1,   ki h = (1 - p)^2 / (1 - phi)
 *
 * (h -> 0: kp -> 2 speed - 1, ki -> speed^2 / tau, the continuous-time gains of the same
 * rule). tau is tauModel. A sample uses the gains of the step before it, the first sample
 * (at initialisation and at the first doStep) those of h -> 0: so the first doStep with
 * unchanged inputs returns the outputs of initialisation, which a master may already have
 * handed to the actuator, whatever h it then takes. With a constant step the poles are
 * placed exactly from the second step on.
 *
 * Anti-windup (conditional integration): while the inverse is cut at vMin (vMax), the
 * integral is held where it would push u_d further below (above) what is reachable.
 *
 * Plain data, no allocation, no globals; finite input gives finite output. */
#ifndef ASPI_PI_BASELINE_H
#define ASPI_PI_BASELINE_H

#include <stddef.h>

/* Magnitude bound of the integral (um), as the adaptive law's ASPI_PPC_LIMIT. */
#define ASPI_PI_LIMIT 1e12

typedef struct {
    double h;       /* step the gains are for (s); 0: the continuous-time limit */
    double kp;      /* proportional gain (um/um) */
    double ki;      /* integral gain (1/s) */
    double tauFf;   /* feedforward time constant (s) */
} PiGains;

typedef struct {
    double integral;  /* I (um) */
    PiGains gains;    /* the gains of the next sample: those of the last step taken */
} PiState;

/* 0 when speed is valid (finite, 1 <= speed <= 1e6: the closed loop is not slower than the
 * actuator); otherwise non-zero and msg begins with "piSpeed = ". */
int pi_params_check(double speed, char *msg, size_t msg_size);

/* The gains of the rule above for the model time constant tau > 0, speed and h >= 0. */
PiGains pi_gains(double tau, double speed, double h);

/* u_d for the error e = x - x_d and the reference x_d, dx_d (bounded to +-ASPI_PI_LIMIT). */
double pi_command(const PiState *st, double e, double xd, double dxd);

/* Integrates the error over the step h: cut < 0 (> 0) when the inverse was cut at vMin
 * (vMax), 0 otherwise. */
void pi_integrate(PiState *st, double e, double h, int cut);

/* 0 when st is one the baseline reaches with tau and speed: |I| <= ASPI_PI_LIMIT, the gains
 * are pi_gains(tau, speed, gains.h) with gains.h finite and >= 0; otherwise non-zero with a
 * message naming the output. */
int pi_state_check(const PiState *st, double tau, double speed, char *msg, size_t msg_size);

#endif
