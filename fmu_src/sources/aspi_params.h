/* aspi_params.h: the parameters of one ASPI hysteresis model (docs/model.md §2)
 * and their validation. Plain data, no pointers, so that it can sit inside an FMU
 * instance and be serialised with it. */
#ifndef ASPI_PARAMS_H
#define ASPI_PARAMS_H

#include <stddef.h>

#define ASPI_MAX_PLAY 16  /* capacity of play operators r[1..N] (r_0 = 0 is p0) */
#define ASPI_MAX_SHIFT 8  /* capacity of shift operators c[1..M] */

/* Magnitude bound of every parameter (and of the actuator's input v): within it no
 * evaluation of the model can overflow (each term of Pi stays below about 1e36), so a
 * parameter set that would is refused by name at initialisation instead of producing an
 * infinite output steps later. Far beyond any physical value. */
#define ASPI_PARAM_LIMIT 1e12

typedef struct {
    int nPlay;                    /* plays in use, 0..ASPI_MAX_PLAY */
    int nShift;                   /* shifts in use, 0..ASPI_MAX_SHIFT */
    double p0;                    /* weight of F_0[v] = v (linear term), > 0 */
    double p[ASPI_MAX_PLAY];      /* play weights p_1..p_n, >= 0 */
    double r[ASPI_MAX_PLAY];      /* play thresholds r_1..r_n, >= 0, non-decreasing */
    double q[ASPI_MAX_SHIFT];     /* shift weights q_1..q_m, >= 0 */
    double c[ASPI_MAX_SHIFT];     /* shift slopes c_1..c_m, > 0 (c > 1: left shift) */
    double g1, g2;                /* g(v) = -g1 v^2 + g2, g1, g2 >= 0 */
    double R1;                    /* saturation bound of H, > 0 */
} AspiParams;

/* Checks every field. Returns 0 when valid. Otherwise returns a non-zero code and
 * writes into msg (if non-NULL) a message that begins with the offending field's
 * FMU variable name, 1-based for arrays, e.g. "r[3] = -1: thresholds must be ...", and
 * names every other variable the fix may concern (the neighbour of an unsorted threshold,
 * nPlay when the threshold is in use only because of it). Entries beyond nPlay/nShift are
 * ignored. */
int aspi_params_check(const AspiParams *prm, char *msg, size_t msg_size);

/* Fills prm with the identified actuator of the paper (docs/model.md §2). */
void aspi_params_paper(AspiParams *prm);

#endif
