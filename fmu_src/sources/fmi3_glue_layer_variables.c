/* fmi3_glue_layer_variables.c: fmi2_glue_variables.c inside the FMI 3.0 binary, its fmi2 functions
 * internal (fmi3_glue.h). */
#include "fmi3_glue.h"
#include "fmi2_glue_variables.c"
