/* ppc.h: the prescribed performance adaptive law for n = 1 (docs/model.md §8), as a
 * sampled-data controller: evaluate the law at a sample time, then integrate the three
 * adaptation laws over the communication step.
 *
 *   e1 = x - x_d,  rho(t) = (rho0 - rhoInf) e^{-lambda (t - tReset)} + rhoInf,  s = e1 / rho
 *   z1 = 1/2 ln((s - Mlow) / (Mup - s))
 *   r1 = 1/(2 rho) [1/(s - Mlow) + 1/(Mup - s)]
 *   u_d1 = -k1 z1 / r1 + dx_d + e1 rho'/rho - aHat x - DHat sat(z1 / satWidth)
 *   u_d  = zetaHat u_d1
 *   aHat'    =  GammaA  r1 z1 x
 *   zetaHat' = -eta r1 z1 u_d1,      projected into [zetaMin, min(zetaMax, zetaCap(h))],
 *              eta = min(etaZeta, (2 k1 rho)^2 zetaHat / (c u_d1)^2)
 *   DHat'    =  etaD    r1 |z1|,     projected into [0, DMax]
 *
 * Time scale (docs/timescale.md): the parameters a user sets are those of the paper's time
 * scale PPC_TAU_REF; ppc_scale turns them into the effective ones for the model time
 * constant tauModel. zetaCap(h) bounds the loop gain so that the sampled loop has no
 * oscillating pole (no period-2 limit cycle) at step h.
 *
 * Funnel exit: the performance function is re-initialised from the current error
 * (ppc_reinit) and the law continues. Saturation of the inverse: the adaptation that would
 * wind up is held (ppc_adapt's saturated argument).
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

/* Where a re-initialised funnel puts the error: s = ASPI_PPC_RESET_POSITION Mup (or Mlow
 * for a negative error), i.e. rho0 = |e1| / (ASPI_PPC_RESET_POSITION |M|). */
#define ASPI_PPC_RESET_POSITION 0.5

/* Magnitude bound applied to u_d1, u_d and aHat so that no output can overflow
 * whatever the (finite) input. Far beyond any physical value (um, um/s). */
#define ASPI_PPC_LIMIT 1e12

/* The natural frequency of the loop of e1 and zetaHat is kept at or below this many times
 * k1 (ppc_eta_zeta; damping >= 1 / (2 ASPI_PPC_ZETA_LOOP)). */
#define ASPI_PPC_ZETA_LOOP 2.0

/* ... and at or below ASPI_PPC_ZETA_SAMPLE / h for a step h: a sampled loop, the more so
 * one with a sample of delay, needs its adaptation loop slow against the sample rate
 * (docs/timescale.md §4). At the paper's h = 1 ms the bound 2 k1 is the smaller one. */
#define ASPI_PPC_ZETA_SAMPLE 0.2

/* The paper's time scale (s): the gain parameters are given for a model time constant
 * of this value (docs/timescale.md). */
#define ASPI_PPC_TAU_REF 0.1

typedef struct {
    double tauModel;  /* time constant the gains are scaled to (s), > 0 */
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
    double tauMin;    /* smallest time constant the true actuator may have (s); 0: = tauModel */
    double filterTau; /* time constant of the measurement filter (s, normalised like zeta0:
                       * in effect filterTau / S); 0: no filter */
} PpcParams;

typedef struct {
    double aHat, zetaHat, DHat;  /* the estimates at the current time */
    double rho0, tReset;         /* performance function: starts at rho0 at time tReset */
    int funnelResets;            /* re-initialisations of the performance function */
    double lastCut;              /* time of the last sample cut at vMin or vMax */
    int saturated;               /* 1 while a saturation episode lasts */
    int saturations;             /* saturation episodes begun */
    double hChecked;             /* the step size last checked against the limits (0: none) */
    double xFilt;                /* the measurement filter's estimate of x at tFilt */
    double uFilt;                /* the hysteresis output commanded from tFilt on */
    double tFilt;                /* time of the sample xFilt belongs to */
    int filtered;                /* 0 until the filter has its first sample */
} PpcState;

/* The law evaluated at one sample; ppc_evaluate fills it, ppc_adapt consumes it. */
typedef struct {
    double t;                    /* the sample's time (since the start of the run) */
    double e1;                   /* the error the law uses: x - x_d, filtered (filterTau > 0) */
    double eRaw;                 /* the measured error x - x_d, unfiltered */
    double rho, drho;            /* rho(t) and its time derivative */
    double funnelLow, funnelUp;  /* Mlow rho, Mup rho */
    double s;                    /* e1 / rho after clipping */
    double z1, r1;
    double ud1, ud;              /* u_d1 and u_d = zetaHat u_d1 */
    double aHat, zetaHat, DHat;  /* the estimates used */
    double zetaCap;              /* upper bound of zetaHat at this step's h */
    double x;                    /* the x the law uses: x_d + e1 (the measured x unfiltered) */
    int clipped;                 /* 1: s was at or beyond the funnel edge and was clipped */
} PpcSample;

/* 0 when valid; otherwise non-zero and msg (if non-NULL) begins with the FMU variable
 * name of the offending field, e.g. "rhoInf = 0: must be > 0". */
int ppc_params_check(const PpcParams *prm, char *msg, size_t msg_size);

/* 0 when st is a state the law can reach with the (effective, valid) parameters prm:
 * estimates within their bounds, rho0 >= rhoInf, counters >= 0, flags 0 or 1; otherwise
 * non-zero and msg begins with the offending field's name (for a loaded FMU state). */
int ppc_state_check(const PpcParams *prm, const PpcState *st, char *msg, size_t msg_size);

/* The effective parameters for prm->tauModel (docs/timescale.md): with
 * S = ASPI_PPC_TAU_REF / tauModel, k1 S, GammaA S^2, etaD S^2, etaZeta / S^2, DMax S,
 * D0 S, a0 S, zeta0 / S, zetaMin / S, zetaMax / S, filterTau / S; tauMin = tauModel
 * when it is 0; the funnel and the limits unchanged. A valid prm gives a valid result. */
void ppc_scale(const PpcParams *prm, PpcParams *eff);

/* Largest loop gain per unit zetaHat of the linearised law (1/s^2... see
 * docs/timescale.md): K = k1 + max over rho in [rhoInf, rho0] of
 * (lambda (rho - rhoInf) + DMax c / satWidth) / rho, c = dz1/ds at s = 0. */
double ppc_loop_gain(const PpcParams *eff);

/* Upper bound of zetaHat for a step h: the loop gain zetaHat K stays at or below
 * 1 / (e^{h/tauMin} - 1), where the delay-free sampled loop's pole reaches 0 for the
 * fastest actuator allowed (tauMin; any slower one has a larger margin); ASPI_PPC_LIMIT
 * for h = 0. */
double ppc_zeta_cap(const PpcParams *eff, double h);

/* 1 when the linearised sampled loop of docs/timescale.md §4 (the actuator's exact
 * zero-order hold, `delayed` samples of delay (0 or 1), the measurement filter, the
 * feedback gain zetaHat K and the zetaHat loop at its bandwidth bound) has every pole
 * strictly inside the unit circle for every actuator time constant tau in [tauMin,
 * tauModel] and every zetaHat in [zetaMin, zetaHat's upper bound at h] (a grid of
 * ASPI_PPC_GRID_TAU x ASPI_PPC_GRID_ZETA points, both ends included); 0 otherwise. */
int ppc_loop_stable(const PpcParams *eff, double h, int delayed);
#define ASPI_PPC_GRID_TAU 3
#define ASPI_PPC_GRID_ZETA 9

/* The step limit (s) without (delayed = 0) or with one sample of delay (delayed = 1):
 * the largest h such that zetaHat's upper bound at h still admits zeta0 (the true 1/b_p of
 * an actuator with tau = tauModel) and ppc_loop_stable holds at every step up to h (scanned
 * from h/1024 in factors of ASPI_PPC_SCAN, then bisected); see docs/timescale.md §5. */
double ppc_step_limit(const PpcParams *eff, int delayed);
#define ASPI_PPC_SCAN 1.05

/* Estimates to (a0, zeta0, D0), the performance function to (rho0, t = 0), counters 0. */
void ppc_reset(const PpcParams *prm, PpcState *st);

/* rho at time t >= 0 (since the start of the run) of the current performance function
 * (t < tReset is treated as tReset); writes rho'(t) into *drho if non-NULL. */
double ppc_rho(const PpcParams *prm, const PpcState *st, double t, double *drho);

/* Evaluates the law at time t (since the start of the run) with the measured x and the
 * reference x_d, dx_d, for a step h (h = 0: no step bound). With filterTau > 0 the law
 * uses the filter's estimate of x instead of x: the model's prediction
 * p = phi xFilt + (1 - phi) uFilt, phi = e^{-(t - tFilt)/tauModel}, corrected by the fraction
 * L = 1 - e^{-(t - tFilt)/filterTau} of the measurement's innovation, p + L (x - p) (the
 * first sample: x); e1 = that estimate - x_d. Does not change the state. */
void ppc_evaluate(const PpcParams *prm, const PpcState *st, double t, double h, double x,
                  double xd, double dxd, PpcSample *out);

/* Re-initialises the performance function at time t so that the error e1 lies at
 * ASPI_PPC_RESET_POSITION of the funnel's half-width: rho0 = max(rhoInf,
 * |e1| / (ASPI_PPC_RESET_POSITION |M|)), tReset = t; sets the estimates to the pair of unit
 * static gain zetaHat = zetaCap (zetaHat's upper bound at this step), aHat = -1/zetaHat
 * (each only when its adaptation gain is > 0); counts the reset. */
void ppc_reinit(const PpcParams *prm, PpcState *st, double t, double e1, double zetaCap);

/* The adaptation gain of zetaHat used at this sample for a step h: etaZeta, or less where
 * the loop of e1 and zetaHat would ring or be too fast for the sample rate (its natural
 * frequency above min(ASPI_PPC_ZETA_LOOP k1, ASPI_PPC_ZETA_SAMPLE / h); docs/timescale.md). */
double ppc_eta_zeta(const PpcParams *prm, const PpcSample *smp, double h);

/* The filter (filterTau > 0) to the sample: its estimate of x at the sample's time and the
 * hysteresis output u that the command of this sample makes (the estimated model's, at the
 * committed v). Called after the inverse, also for a clipped sample. */
void ppc_observe(const PpcParams *prm, PpcState *st, const PpcSample *smp, double u);

/* Advances the estimates over a step of length h >= 0 from the sample: the right-hand
 * sides are held over the step (sampled data, zero-order hold), so the update is their
 * exact integral, followed by the projection (the exact solution of the projected ODE
 * with a constant right-hand side). A clipped sample leaves the estimates unchanged.
 * saturated: the command was cut at vMin or vMax; the laws of zetaHat and DHat are then
 * held where they would grow the command further into the limit (anti-windup). */
void ppc_adapt(const PpcParams *prm, PpcState *st, const PpcSample *smp, double h,
               int saturated);

#endif
