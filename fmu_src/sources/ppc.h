/* ppc.h: the prescribed performance adaptive law for n = 1 (docs/model.md §8), as a
 * sampled-data controller: evaluate the law at a sample time, then integrate the three
 * adaptation laws over the communication step.
 *
 *   e1 = x - x_d,  rho(t) = (rho0 - rhoInf) e^{-lambda t} + rhoInf,  s = e1 / rho
 *   z1 = 1/2 ln((s - Mlow) / (Mup - s))
 *   r1 = 1/(2 rho) [1/(s - Mlow) + 1/(Mup - s)]
 *   u_d1 = -k1 z1 / r1 + dx_d + e1 rho'/rho - aHat x - DHat sat(z1 / satWidth)
 *   u_d  = zetaHat u_d1
 *   aHat'    =  GammaA  r1 z1 x
 *   zetaHat' = -etaZeta r1 z1 u_d1,  projected into [zetaMin, zetaMax]
 *   DHat'    =  etaD    r1 |z1|,     projected into [0, DMax]
 *
 * Plain data, no pointers, no allocation, no globals: the structs sit inside the FMU
 * instance and are serialised with it. Every function returns finite numbers for finite
 * input (inputs are checked by the caller). */
#ifndef ASPI_PPC_H
#define ASPI_PPC_H

#include <stddef.h>

/* Fraction of the funnel width (Mup - Mlow) by which s is kept away from Mlow and Mup:
 * s outside [Mlow + d, Mup - d], d = ASPI_PPC_EDGE (Mup - Mlow), counts as having reached
 * the funnel boundary (z1 would be unbounded there). */
#define ASPI_PPC_EDGE 1e-3

/* Magnitude bound applied to u_d1, u_d and aHat so that no output can overflow
 * whatever the (finite) input. Far beyond any physical value (um, um/s). */
#define ASPI_PPC_LIMIT 1e12

typedef struct {
    double k1;        /* feedback gain, >= 0 */
    double etaZeta;   /* adaptation gain of zetaHat, >= 0 */
    double GammaA;    /* adaptation gain of aHat, >= 0 */
    double etaD;      /* adaptation gain of DHat, >= 0 */
    double rho0;      /* rho(0), >= rhoInf */
    double rhoInf;    /* rho(inf), > 0 */
    double lambda;    /* decay rate of rho, >= 0 (1/s) */
    double Mlow;      /* lower funnel factor, < 0 */
    double Mup;       /* upper funnel factor, > 0 */
    double zeta0;     /* zetaHat(0), in [zetaMin, zetaMax] */
    double a0;        /* aHat(0) */
    double D0;        /* DHat(0), in [0, DMax] */
    double zetaMin;   /* projection bounds of zetaHat, 0 < zetaMin <= zetaMax */
    double zetaMax;
    double DMax;      /* upper projection bound of DHat, >= 0 */
    double satWidth;  /* boundary layer of sat(z1 / satWidth), > 0 (paper: 1) */
    double vMin;      /* current limits of the inverse, vMin < vMax (A) */
    double vMax;
} PpcParams;

typedef struct {
    double aHat, zetaHat, DHat;  /* the estimates at the current time */
    int inFunnel;                /* 1 until the error first reaches the funnel boundary */
    int warned;                  /* 1 once the funnel exit has been reported */
} PpcState;

/* The law evaluated at one sample; ppc_evaluate fills it, ppc_adapt consumes it. */
typedef struct {
    double e1;                   /* x - x_d */
    double rho, drho;            /* rho(t) and its time derivative */
    double funnelLow, funnelUp;  /* Mlow rho, Mup rho */
    double s;                    /* e1 / rho after clipping */
    double z1, r1;
    double ud1, ud;              /* u_d1 and u_d = zetaHat u_d1 */
    double aHat, zetaHat, DHat;  /* the estimates used */
    double x;                    /* the measured x used */
    int clipped;                 /* 1: s was at or beyond the funnel edge and was clipped */
} PpcSample;

/* 0 when valid; otherwise non-zero and msg (if non-NULL) begins with the FMU variable
 * name of the offending field, e.g. "rhoInf = 0: must be > 0". */
int ppc_params_check(const PpcParams *prm, char *msg, size_t msg_size);

/* Estimates to (a0, zeta0, D0), inFunnel = 1, warned = 0. */
void ppc_reset(const PpcParams *prm, PpcState *st);

/* rho(t) for t >= 0 (t < 0 is treated as 0); writes rho'(t) into *drho if non-NULL. */
double ppc_rho(const PpcParams *prm, double t, double *drho);

/* Evaluates the law at time t (since the start of the run) with the measured x and the
 * reference x_d, dx_d. Does not change the state. */
void ppc_evaluate(const PpcParams *prm, const PpcState *st, double t, double x, double xd,
                  double dxd, PpcSample *out);

/* Advances the estimates over a step of length h >= 0 from the sample: the right-hand
 * sides are held over the step (sampled data, zero-order hold), so the update is their
 * exact integral, followed by the projection (the exact solution of the projected ODE
 * with a constant right-hand side). A clipped sample leaves the estimates unchanged.
 * Latches inFunnel = 0 when the sample was clipped. Returns 1 exactly once per run: on
 * the first clipped sample (the caller logs the warning), else 0. */
int ppc_adapt(const PpcParams *prm, PpcState *st, const PpcSample *smp, double h);

/* Latches the funnel exit without adapting (compensator-only mode's monitoring). */
void ppc_monitor(PpcState *st, const PpcSample *smp);

#endif
