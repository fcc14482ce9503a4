/* aspi_variables.h: the rows of the FMU variable table (model.h) that describe one ASPI
 * hysteresis model. Both FMUs expose their model (the actuator's true one, the
 * controller's estimate) under the same names, value references and defaults, so the
 * rows are written once here.
 *
 * ASPI_MODEL_VARIABLES(M, WHAT) expands to the rows (model.h) for the AspiParams member M
 * of the model data struct MODEL_DATA; WHAT prefixes every description. Value references:
 * p0 100, p[i] 100 + i, r[i] 200 + i, q[j] 300 + j, c[j] 400 + j, g1 500, g2 501, R1 502
 * (Real), nPlay 1, nShift 2 (Integer). Defaults: the identified actuator of the paper
 * (docs/model.md §2), checked against aspi_params_paper() by the tests. */
#ifndef ASPI_VARIABLES_H
#define ASPI_VARIABLES_H

#include "aspi_params.h"
#include "model.h"

#define ASPI_PLAY_ROWS(M, WHAT, i, pv, rv) \
    REAL_PARAMETER("p[" #i "]", M.p[i - 1], 100 + i, pv, "um/A", \
                   WHAT "weight of play operator " #i " (>= 0)"), \
    REAL_PARAMETER("r[" #i "]", M.r[i - 1], 200 + i, rv, "A", \
                   WHAT "threshold of play operator " #i " (>= 0, non-decreasing in i)")

#define ASPI_SHIFT_ROWS(M, WHAT, j, qv, cv) \
    REAL_PARAMETER("q[" #j "]", M.q[j - 1], 300 + j, qv, "um/A", \
                   WHAT "weight of shift operator " #j " (>= 0)"), \
    REAL_PARAMETER("c[" #j "]", M.c[j - 1], 400 + j, cv, "", \
                   WHAT "slope of shift operator " #j " (> 0; c > 1: left shift)")

#define ASPI_MODEL_VARIABLES(M, WHAT) \
    REAL_PARAMETER("p0", M.p0, 100, 0.0284, "um/A", WHAT "linear weight (play with r = 0), > 0"), \
    ASPI_PLAY_ROWS(M, WHAT, 1, 0.8593, 0.1000), ASPI_PLAY_ROWS(M, WHAT, 2, 0.1166, 1.2726), \
    ASPI_PLAY_ROWS(M, WHAT, 3, 0.1348, 1.5657), ASPI_PLAY_ROWS(M, WHAT, 4, 0.2873, 1.8589), \
    ASPI_PLAY_ROWS(M, WHAT, 5, 0.1529, 2.1520), ASPI_PLAY_ROWS(M, WHAT, 6, 0.1704, 2.7383), \
    ASPI_PLAY_ROWS(M, WHAT, 7, 0.0348, 3.0314), ASPI_PLAY_ROWS(M, WHAT, 8, 0.3617, 3.6177), \
    ASPI_PLAY_ROWS(M, WHAT, 9, 0.0, 0.0), ASPI_PLAY_ROWS(M, WHAT, 10, 0.0, 0.0), \
    ASPI_PLAY_ROWS(M, WHAT, 11, 0.0, 0.0), ASPI_PLAY_ROWS(M, WHAT, 12, 0.0, 0.0), \
    ASPI_PLAY_ROWS(M, WHAT, 13, 0.0, 0.0), ASPI_PLAY_ROWS(M, WHAT, 14, 0.0, 0.0), \
    ASPI_PLAY_ROWS(M, WHAT, 15, 0.0, 0.0), ASPI_PLAY_ROWS(M, WHAT, 16, 0.0, 0.0), \
    INTEGER_PARAMETER("nPlay", M.nPlay, 1, 8.0, WHAT "number of play operators in use (0..16)"), \
    ASPI_SHIFT_ROWS(M, WHAT, 1, 0.0567, 1.1), ASPI_SHIFT_ROWS(M, WHAT, 2, 0.0391, 1.2), \
    ASPI_SHIFT_ROWS(M, WHAT, 3, 0.2777, 1.8), ASPI_SHIFT_ROWS(M, WHAT, 4, 0.0, 1.0), \
    ASPI_SHIFT_ROWS(M, WHAT, 5, 0.0, 1.0), ASPI_SHIFT_ROWS(M, WHAT, 6, 0.0, 1.0), \
    ASPI_SHIFT_ROWS(M, WHAT, 7, 0.0, 1.0), ASPI_SHIFT_ROWS(M, WHAT, 8, 0.0, 1.0), \
    INTEGER_PARAMETER("nShift", M.nShift, 2, 3.0, WHAT "number of shift operators in use (0..8)"), \
    REAL_PARAMETER("g1", M.g1, 500, 0.0497, "um/A2", WHAT "g(v) = -g1 v^2 + g2, g1 >= 0"), \
    REAL_PARAMETER("g2", M.g2, 501, 0.6205, "um", WHAT "g(v) = -g1 v^2 + g2, g2 >= 0"), \
    REAL_PARAMETER("R1", M.R1, 502, 100.0, "um", WHAT "saturation bound of the shift part H, > 0")

#endif
