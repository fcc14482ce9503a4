/* aspi_variables.h: the rows of the FMU variable table (model.h) that describe one ASPI
 * hysteresis model. Both FMUs expose their model (the actuator's true one, the
 * controller's estimate) under the same names, value references and defaults, so the
 * rows are written once here.
 *
 * ASPI_MODEL_VARIABLES(M, WHAT) expands to the rows (model.h) for the AspiParams member M
 * of the model data struct MODEL_DATA; WHAT prefixes every description. Value references:
 * p0 100, p[i] 100 + i, r[i] 200 + i, q[j] 300 + j, c[j] 400 + j, g1 500, g2 501, R1 502
 * (Real), nPlay 1, nShift 2 (Integer). Defaults: aspi_defaults.h (committed: the paper's
 * identified actuator, docs/model.md §2, checked against aspi_params_paper() by the tests;
 * aspifmu build --params puts an identified actuator's header in the FMU's sources/). */
#ifndef ASPI_VARIABLES_H
#define ASPI_VARIABLES_H

#include "aspi_defaults.h"
#include "aspi_params.h"
#include "model.h"

/* Rows of play i and shift j; their defaults are ASPI_DEFAULT_P_i, ... (aspi_defaults.h). */
#define ASPI_PLAY_ROWS(M, WHAT, i) \
    REAL_PARAMETER("p[" #i "]", M.p[i - 1], 100 + i, ASPI_DEFAULT_P_##i, "um/A", \
                   WHAT "weight of play operator " #i " (>= 0)"), \
    REAL_PARAMETER("r[" #i "]", M.r[i - 1], 200 + i, ASPI_DEFAULT_R_##i, "A", \
                   WHAT "threshold of play operator " #i " (>= 0, non-decreasing in i)")

#define ASPI_SHIFT_ROWS(M, WHAT, j) \
    REAL_PARAMETER("q[" #j "]", M.q[j - 1], 300 + j, ASPI_DEFAULT_Q_##j, "um/A", \
                   WHAT "weight of shift operator " #j " (>= 0)"), \
    REAL_PARAMETER("c[" #j "]", M.c[j - 1], 400 + j, ASPI_DEFAULT_C_##j, "", \
                   WHAT "slope of shift operator " #j " (> 0; c > 1: left shift)")

#define ASPI_MODEL_VARIABLES(M, WHAT) \
    REAL_PARAMETER("p0", M.p0, 100, ASPI_DEFAULT_P0, "um/A", WHAT "linear weight (play with r = 0), > 0"), \
    ASPI_PLAY_ROWS(M, WHAT, 1), ASPI_PLAY_ROWS(M, WHAT, 2), ASPI_PLAY_ROWS(M, WHAT, 3), \
    ASPI_PLAY_ROWS(M, WHAT, 4), ASPI_PLAY_ROWS(M, WHAT, 5), ASPI_PLAY_ROWS(M, WHAT, 6), \
    ASPI_PLAY_ROWS(M, WHAT, 7), ASPI_PLAY_ROWS(M, WHAT, 8), ASPI_PLAY_ROWS(M, WHAT, 9), \
    ASPI_PLAY_ROWS(M, WHAT, 10), ASPI_PLAY_ROWS(M, WHAT, 11), ASPI_PLAY_ROWS(M, WHAT, 12), \
    ASPI_PLAY_ROWS(M, WHAT, 13), ASPI_PLAY_ROWS(M, WHAT, 14), ASPI_PLAY_ROWS(M, WHAT, 15), \
    ASPI_PLAY_ROWS(M, WHAT, 16), \
    INTEGER_PARAMETER("nPlay", M.nPlay, 1, ASPI_DEFAULT_NPLAY, WHAT "number of play operators in use (0..16)"), \
    ASPI_SHIFT_ROWS(M, WHAT, 1), ASPI_SHIFT_ROWS(M, WHAT, 2), ASPI_SHIFT_ROWS(M, WHAT, 3), \
    ASPI_SHIFT_ROWS(M, WHAT, 4), ASPI_SHIFT_ROWS(M, WHAT, 5), ASPI_SHIFT_ROWS(M, WHAT, 6), \
    ASPI_SHIFT_ROWS(M, WHAT, 7), ASPI_SHIFT_ROWS(M, WHAT, 8), \
    INTEGER_PARAMETER("nShift", M.nShift, 2, ASPI_DEFAULT_NSHIFT, WHAT "number of shift operators in use (0..8)"), \
    REAL_PARAMETER("g1", M.g1, 500, ASPI_DEFAULT_G1, "um/A2", WHAT "g(v) = -g1 v^2 + g2, g1 >= 0"), \
    REAL_PARAMETER("g2", M.g2, 501, ASPI_DEFAULT_G2, "um", WHAT "g(v) = -g1 v^2 + g2, g2 >= 0"), \
    REAL_PARAMETER("R1", M.R1, 502, ASPI_DEFAULT_R1, "um", WHAT "saturation bound of the shift part H, > 0")

#endif
