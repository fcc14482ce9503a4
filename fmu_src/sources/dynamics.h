/* dynamics.h: the exact zero-order-hold discretisation of tau dx/dt = -x + u
 * (docs/model.md §7), shared by the actuator FMU and the identification. */
#ifndef ASPI_DYNAMICS_H
#define ASPI_DYNAMICS_H

/* Decay factor e^{-h/tau} and its complement 1 - e^{-h/tau} (via expm1, exact for small h). */
typedef struct { double decay, gain; } FirstOrderStep;

FirstOrderStep first_order_coefficients(double h, double tau);

/* x <- decay x + gain u */
static inline double first_order_step(FirstOrderStep k, double x, double u)
{
    return k.decay * x + k.gain * u;
}

/* Sampled response to u held over each step h: y[0] = x0, y[i] = step(y[i-1], u[i-1]),
 * i.e. y[i] is x at t_i when u[i] is applied over [t_i, t_i + h) (the FMU's convention). */
void first_order_filter(double h, double tau, double x0, const double *u, double *y, long n);

#endif
