/* model.h: the interface between one model (fmu_src/<ModelIdentifier>/model.c) and the
 * FMI 2.0 co-simulation glue (fmi2_glue.c), which is written once for all models.
 *
 * A model is a POD data struct (no pointers: the glue copies it to roll back a failed
 * step and serialises it into the FMU state blob) plus a static const table of its
 * variables. The table is the single source of truth: the glue uses it for
 * fmi2Get/Set and start values, and build.py generates modelDescription.xml from it
 * (read from the compiled binary through aspifmu_model()), so value references
 * cannot drift between the XML and the C code. */
#ifndef ASPI_MODEL_H
#define ASPI_MODEL_H

#include <stddef.h>

typedef enum { MV_REAL = 0, MV_INTEGER = 1, MV_BOOLEAN = 2 } ModelVarType;
typedef enum { MV_PARAMETER = 0, MV_INPUT = 1, MV_OUTPUT = 2, MV_LOCAL = 3 } ModelVarCausality;
typedef enum { MV_FIXED = 0, MV_TUNABLE = 1, MV_DISCRETE = 2, MV_CONTINUOUS = 3 } ModelVarVariability;

typedef struct {
    const char *name;            /* FMU variable name, e.g. "p[3]" */
    ModelVarType type;
    unsigned int vr;             /* value reference, unique per type */
    ModelVarCausality causality;
    ModelVarVariability variability;
    double start;                /* start value (Integer and Boolean as 0/1... stored as double) */
    const char *unit;            /* "" for none */
    const char *description;
    size_t offset;               /* offsetof(<model data>, field): double for Real,
                                    int for Integer and Boolean */
} ModelVariable;

/* Return codes of the model functions below. */
enum { MODEL_OK = 0, MODEL_WARNING = 1, MODEL_ERROR = 2 };

typedef struct {
    const char *identifier;      /* modelIdentifier */
    const char *guid;
    const char *description;
    size_t data_size;            /* sizeof the model's data struct */
    unsigned int state_version;  /* bump when the data struct's layout changes */
    const ModelVariable *variables;
    size_t n_variables;
    double default_step;         /* DefaultExperiment stepSize */
    double default_stop;         /* DefaultExperiment stopTime */

    /* After the glue has written every start value from the table into data:
     * set internal (non-variable) state to its reset value. */
    void (*reset)(void *data);
    /* At fmi2ExitInitializationMode: validate the parameters and compute the initial
     * state and outputs at time t0. On MODEL_ERROR, msg names the offending variable. */
    int (*initialize)(void *data, double t0, char *msg, size_t msg_size);
    /* One communication step [t, t + h) with the inputs held. MODEL_WARNING: the step is
     * done and msg is logged as a warning; MODEL_ERROR: the glue restores the data as
     * before the call and returns fmi2Error with msg. */
    int (*do_step)(void *data, double t, double h, char *msg, size_t msg_size);
} ModelInterface;

/* Each model.c defines exactly this function; the glue and build.py call it. */
const ModelInterface *aspifmu_model(void);

#endif
