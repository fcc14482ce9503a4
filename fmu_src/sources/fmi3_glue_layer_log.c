/* fmi3_glue_layer_log.c: fmi2_glue_log.c inside the FMI 3.0 binary, its functions internal
 * (fmi3_glue.h). */
#include "fmi3_glue.h"
#include "fmi2_glue_log.c"
