/* dynamics.c: exact zero-order-hold discretisation of tau dx/dt = -x + u. */
#include "dynamics.h"

#include <math.h>

FirstOrderStep first_order_coefficients(double h, double tau)
{
    FirstOrderStep k;
    double a = -h / tau;
    k.decay = exp(a);
    k.gain = -expm1(a); /* 1 - e^{-h/tau} without cancellation for h << tau */
    return k;
}

void first_order_filter(double h, double tau, double x0, const double *u, double *y, long n)
{
    FirstOrderStep k = first_order_coefficients(h, tau);
    long i;
    double x = x0;
    for (i = 0; i < n; ++i) {
        y[i] = x;
        x = first_order_step(k, x, u[i]);
    }
}
