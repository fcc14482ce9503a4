/* model.h: the interface between one model (fmu_src/<ModelIdentifier>/model.c) and the
 * FMI 2.0 co-simulation glue (fmi2_glue_*.c), which is written once for all models. It is
 * the only glue header a model includes.
 *
 * A model is a POD data struct (no pointers: the glue copies it into FMU states and
 * serialises it into the state blob) plus a static const table of its variables. The
 * table is the single source of truth: the glue uses it for fmi2Get/Set and start
 * values, and the build generates modelDescription.xml from it (read from the compiled
 * binary through aspifmu_model()), so value references cannot drift between the XML
 * and the C code. */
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

/* Rows of a variable table. Before the table, the model defines MODEL_DATA as the name of
 * its data struct: `#define MODEL_DATA ActuatorData`. */
#define MODEL_ROW(name, type, vr, causality, variability, start, unit, desc, field) \
    {name, type, vr, causality, variability, start, unit, desc, offsetof(MODEL_DATA, field)}
#define REAL_PARAMETER(name, field, vr, start, unit, desc) \
    MODEL_ROW(name, MV_REAL, vr, MV_PARAMETER, MV_FIXED, start, unit, desc, field)
#define INTEGER_PARAMETER(name, field, vr, start, desc) \
    MODEL_ROW(name, MV_INTEGER, vr, MV_PARAMETER, MV_FIXED, start, "", desc, field)
#define REAL_INPUT(name, field, vr, start, unit, desc) \
    MODEL_ROW(name, MV_REAL, vr, MV_INPUT, MV_CONTINUOUS, start, unit, desc, field)
#define REAL_OUTPUT(name, field, vr, unit, desc) \
    MODEL_ROW(name, MV_REAL, vr, MV_OUTPUT, MV_CONTINUOUS, 0.0, unit, desc, field)
#define INTEGER_OUTPUT(name, field, vr, desc) \
    MODEL_ROW(name, MV_INTEGER, vr, MV_OUTPUT, MV_DISCRETE, 0.0, "", desc, field)
#define BOOLEAN_OUTPUT(name, field, vr, start, desc) \
    MODEL_ROW(name, MV_BOOLEAN, vr, MV_OUTPUT, MV_DISCRETE, start, "", desc, field)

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
     * state and outputs at time t0. On MODEL_ERROR, msg names the variable to change and
     * data may be changed (the glue restores it). */
    int (*initialize)(void *data, double t0, char *msg, size_t msg_size);
    /* One communication step [t, t + h) with the inputs held (the glue has checked that
     * they are finite). MODEL_WARNING: the step is done, msg is logged
     * (category logStatusWarning) and fmi2DoStep still returns fmi2OK.
     * MODEL_ERROR: msg names the input to change, and data must be unchanged (a model
     * checks before it changes anything; the glue keeps no rollback copy). */
    int (*do_step)(void *data, double t, double h, char *msg, size_t msg_size);
    /* A model state about to be loaded from a serialized FMU state that was initialised
     * (fmi2ExitInitializationMode had succeeded): MODEL_OK only when it is one the model
     * could have reached from start time t0 by the communication point t (parameters valid
     * as at initialisation, counts within capacity, internal state consistent, outputs those
     * of the state: what is a function of the state and t recomputed and compared, the rest
     * within the bounds the model keeps); else MODEL_ERROR with msg naming the first field
     * that is not. The invariants are listed in docs/fmu-state.md. */
    int (*validate_state)(const void *data, double t0, double t, char *msg, size_t msg_size);
} ModelInterface;

/* The parts of a model's ModelInterface that every model writes alike: its variable table
 * and count, and its four functions, which each model.c names reset, initialize, do_step and
 * validate_state. Then MODEL_EXPORT(interface) defines aspifmu_model() below. */
#define MODEL_TABLE(table) .variables = (table), .n_variables = sizeof(table) / sizeof((table)[0])
#define MODEL_FUNCTIONS .reset = reset, .initialize = initialize, .do_step = do_step, .validate_state = validate_state
#define MODEL_EXPORT(interface) \
    const ModelInterface *aspifmu_model(void) { return &(interface); }

/* Writes the printf-style message into msg and returns MODEL_ERROR: for the model
 * functions above, whose messages begin with the variable to change. */
int model_error(char *msg, size_t msg_size, const char *fmt, ...);

/* Each model.c defines exactly this function; the glue calls it, and the build calls it
 * in a table-reader library it compiles for that purpose (the FMU binaries export only
 * the fmi2 functions). */
const ModelInterface *aspifmu_model(void);

/* Layout version of ModelVariable and ModelInterface as the build's table reader mirrors
 * them (python/aspifmu/fmubuild/table.py): bump it with any change to either struct. */
#define ASPIFMU_MODEL_ABI_VERSION 1

#endif
