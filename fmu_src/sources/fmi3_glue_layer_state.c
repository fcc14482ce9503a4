/* fmi3_glue_layer_state.c: fmi2_glue_state.c inside the FMI 3.0 binary, its fmi2 functions
 * internal (fmi3_glue.h). */
#include "fmi3_glue.h"
#include "fmi2_glue_state.c"
