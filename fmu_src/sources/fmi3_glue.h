/* fmi3_glue.h: the FMI 3.0 co-simulation glue, a layer over the FMI 2.0 glue (fmi2_glue.h);
 * no model includes it. An FMI 3.0 binary is the same model and the same FMI 2.0 glue,
 * compiled with FMI2_Export empty so that its fmi2 functions stay internal, plus:
 *
 *   fmi3_glue_instance.c   instantiation, the logger adapter, lifecycle, fmi3DoStep
 *   fmi3_glue_variables.c  the FMI 3.0 variables: arrays and value references, get / set
 *   fmi3_glue_state.c      FMU states and the serialized blob (an FMI 3.0 header + the
 *                          FMI 2.0 blob, docs/fmu-state.md)
 *   fmi3_glue_unsupported.c  the functions of Model Exchange, Scheduled Execution, event
 *                          mode, clocks and the types the models do not have: fmi3Error
 *   fmi3_glue_layer_*.c    the FMI 2.0 glue files, each compiled with FMI2_Export empty
 *
 * Everything the FMI 2.0 glue guarantees holds here because it does the work: the
 * call-sequence table, the checks of every value set, the atomic steps, the Error state,
 * the content checks of a loaded state. The layer adds what FMI 3.0 changes:
 * - Variables: value references are unique across types, FMI 3.0 value reference = type
 *   base + FMI 2.0 value reference (Float64 0, Int32 FMI3_VR_STRIDE, Boolean
 *   2 FMI3_VR_STRIDE); the rows "name[1]" ... "name[n]" of the variable table form the
 *   array variable "name" with the value reference of "name[1]" (fixed size n: see
 *   docs/fmi3.md); the independent variable time is FMI3_VR_TIME.
 * - fmi3EnterInitializationMode is fmi2SetupExperiment + fmi2EnterInitializationMode.
 * - Messages are those of the FMI 2.0 glue with the FMI 3.0 function names.
 * - Memory comes from calloc/free (FMI 3.0 has no memory callbacks), all of it at
 *   instantiation as before. */
#ifndef ASPI_FMI3_GLUE_H
#define ASPI_FMI3_GLUE_H

#ifndef FMI2_Export
#define FMI2_Export /* the FMI 2.0 layer is internal to the FMI 3.0 binary */
#endif
#include "fmi2_glue.h"
/* fmi3FunctionTypes.h declares its two preemption callbacks as (), which clang's
 * -Wpedantic flags (-Wstrict-prototypes): the standard's header is kept as released. */
#if defined(__clang__)
#pragma clang diagnostic push
#pragma clang diagnostic ignored "-Wstrict-prototypes"
#endif
#include "fmi3Functions.h"
#if defined(__clang__)
#pragma clang diagnostic pop
#endif

#define FMI3_VR_STRIDE 10000u               /* value reference base of each type */
#define FMI3_VR_TIME (3u * FMI3_VR_STRIDE)  /* the independent variable time */
#define FMI3_MAX_VALUES (3u * MAX_VR)       /* values of one fmi3Get / fmi3Set call at most */

/* The FMI 3.0 variables over the table: (type, FMI 2.0 value reference of the first
 * element) -> the FMI 2.0 value references of all its elements. */
typedef struct {
    unsigned short first[3][MAX_VR];  /* 1 + index into element_vr; 0 = not an FMI 3.0 variable */
    unsigned short count[3][MAX_VR];  /* its number of elements (1: a scalar) */
    fmi2ValueReference *element_vr;   /* n_variables entries */
} VarMap;

typedef struct {
    uint64_t magic;                   /* FMI3_MAGIC while alive */
    Instance *inner;                  /* the FMI 2.0 instance that does the work */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    VarMap map;
    fmi2ValueReference vr_buf[FMI3_MAX_VALUES];  /* one call's FMI 2.0 value references */
    fmi2Integer int_buf[FMI3_MAX_VALUES];        /* its Int32 and Boolean values as FMI 2.0 has them */
} Fmi3Instance;

#define FMI3_MAGIC 0x41535049464d4933ULL /* "ASPIFMI3" */

static inline Fmi3Instance *fmi3_instance(fmi3Instance instance)
{
    Fmi3Instance *w = (Fmi3Instance *)instance;
    return w && w->magic == FMI3_MAGIC && w->inner ? w : NULL;
}

/* Opens an fmi3 function with argument fmi3Instance instance. */
#define ENTER3                                        \
    Fmi3Instance *w = fmi3_instance(instance);        \
    if (!w) return fmi3Error

/* ---- fmi3_glue_variables.c */

/* Builds w->map from the table; NULL, or what is wrong with the table's arrays (in buf). */
const char *fmi3_build_map(Fmi3Instance *w, char *buf, size_t n);

#endif
