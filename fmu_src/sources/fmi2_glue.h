/* fmi2_glue.h: what the five files of the FMI 2.0 co-simulation glue share; no model
 * includes it (a model sees model.h only).
 *
 *   fmi2_glue_log.c        logging, glue_fail/glue_discard, model_error, the call-sequence
 *                          check (called by the others; calls none of them)
 *   fmi2_glue_instance.c   instance lifecycle
 *   fmi2_glue_variables.c  the variable table: lookup, start values, fmi2Get / fmi2Set
 *   fmi2_glue_state.c      FMU-state store and the serialized blob (docs/fmu-state.md)
 *   fmi2_glue_cosim.c      fmi2DoStep and the co-simulation status functions
 *
 * Design (also in each FMU's documentation/index.html):
 * - State machine Instantiated -> InitializationMode -> StepComplete -> Terminated, plus
 *   Error. Every fmi2 function checks its row MASK_<function> of the call-sequence
 *   table below (in this header); a call in any other state logs "<function>: illegal
 *   call sequence ..." and returns fmi2Error.
 * - Every fmi2Error puts the instance into the Error state, as the standard prescribes
 *   ("the simulation cannot be continued with this instance"). The model data are never
 *   left half-changed: a failing set changes nothing, a failing step or initialization
 *   leaves the data as before the call. From Error the instance can be recovered with
 *   fmi2SetFMUstate (state saved earlier) or fmi2Reset; fmi2Get* still work for diagnosis.
 * - Every fmi2Error and fmi2Discard comes with a logger message (category logStatusError
 *   resp. logStatusWarning), whatever fmi2SetDebugLogging says; warnings and events only
 *   when their category is enabled.
 * - All memory (instance, model data, a scratch copy, FMU states) comes from the
 *   environment's allocateMemory/freeMemory. Nothing is allocated after fmi2Instantiate
 *   except the objects of fmi2GetFMUstate/fmi2DeSerializeFMUstate. No global or static
 *   mutable state: instances are independent, also across threads. */
#ifndef ASPI_FMI2_GLUE_H
#define ASPI_FMI2_GLUE_H

#include <math.h>
#include <stdint.h>

#include "fmi2Functions.h"
#include "model.h"

typedef enum {
    ST_INSTANTIATED = 1u << 0,
    ST_INIT_MODE = 1u << 1,
    ST_STEP_COMPLETE = 1u << 2,
    ST_TERMINATED = 1u << 3,
    ST_ERROR = 1u << 4
} MachineState;

#define ST_ANY (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR)

/* The call-sequence rules: one row per fmi2 function taking an instance, the states it
 * may be called in. Held against the FMI 2.0 co-simulation state table (section 4.2.4);
 * this FMU's Error state also stands for the standard's stepFailed (a failed fmi2DoStep
 * ends in Error), and it never enters stepInProgress or stepCanceled (steps are
 * synchronous), so fmi2CancelStep has no state. fmi2FreeInstance is allowed in every
 * state and checks only that the instance is alive. */
enum {
    MASK_fmi2SetDebugLogging = ST_ANY,
    MASK_fmi2SetupExperiment = ST_INSTANTIATED,
    MASK_fmi2EnterInitializationMode = ST_INSTANTIATED,
    MASK_fmi2ExitInitializationMode = ST_INIT_MODE,
    MASK_fmi2Terminate = ST_STEP_COMPLETE,
    MASK_fmi2Reset = ST_ANY,
    MASK_fmi2GetReal = ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR,
    MASK_fmi2GetInteger = MASK_fmi2GetReal,
    MASK_fmi2GetBoolean = MASK_fmi2GetReal,
    MASK_fmi2GetString = MASK_fmi2GetReal,
    MASK_fmi2SetReal = ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE,
    MASK_fmi2SetInteger = MASK_fmi2SetReal,
    MASK_fmi2SetBoolean = MASK_fmi2SetReal,
    MASK_fmi2SetString = MASK_fmi2SetReal,
    MASK_fmi2GetFMUstate = ST_ANY,
    MASK_fmi2SetFMUstate = ST_ANY,
    MASK_fmi2FreeFMUstate = ST_ANY,
    MASK_fmi2SerializedFMUstateSize = ST_ANY,
    MASK_fmi2SerializeFMUstate = ST_ANY,
    MASK_fmi2DeSerializeFMUstate = ST_ANY,
    MASK_fmi2GetDirectionalDerivative = ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR,
    MASK_fmi2SetRealInputDerivatives = ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE,
    MASK_fmi2GetRealOutputDerivatives = ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR,
    MASK_fmi2DoStep = ST_STEP_COMPLETE,
    MASK_fmi2CancelStep = 0,
    MASK_fmi2GetStatus = ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR,
    MASK_fmi2GetRealStatus = MASK_fmi2GetStatus,
    MASK_fmi2GetIntegerStatus = MASK_fmi2GetStatus,
    MASK_fmi2GetBooleanStatus = MASK_fmi2GetStatus,
    MASK_fmi2GetStringStatus = MASK_fmi2GetStatus
};

enum { LOG_EVENTS = 1u << 0, LOG_WARNING = 1u << 1, LOG_ERROR = 1u << 2 };
#define LOG_ALL (LOG_EVENTS | LOG_WARNING | LOG_ERROR)

/* Relative tolerance of the time checks of fmi2DoStep: currentCommunicationPoint may differ
 * from the FMU's time, and a step may end beyond a defined stop time, by this fraction of
 * max(1, |time|) (so that 0.1 + 0.1 + 0.1 reaches a stop time of 0.3). */
#define GLUE_TIME_TOL 1e-9

static inline double glue_time_tolerance(double t) { return GLUE_TIME_TOL * (fabs(t) > 1.0 ? fabs(t) : 1.0); }

#define MSG_SIZE 512
#define MAX_VR 1024   /* value references of each type must be below this */
#define MAX_IO 64     /* Real inputs, and Real outputs, per model at most */

/* Part of the instance that an FMU state saves and restores (docs/fmu-state.md). */
typedef struct {
    unsigned int state;      /* MachineState */
    int last_step_status;    /* fmi2Status of the last fmi2DoStep */
    double time;             /* current communication point */
    double last_successful;  /* fmi2LastSuccessfulTime */
    double start_time, stop_time;
    int stop_defined;
    int initialized;         /* 1 once fmi2ExitInitializationMode succeeded (until fmi2Reset) */
} GlueState;

typedef struct FmuStateObj FmuStateObj;

/* How fmi2Set* may change a variable, by causality and variability (FMI 2.0 Table 3). */
enum { SET_ALWAYS = 0, SET_BEFORE_STEPPING = 1, SET_NEVER = 2 };

/* Lookup built once at instantiation, so that get/set and the per-step input and
 * output checks cost O(1) per variable instead of a scan of the whole table: a get or a
 * set of n variables reads n offsets and (set) n rules, nothing else. */
typedef struct {
    short index[3][MAX_VR];       /* 1 + table position of (type, vr); 0 = no such variable */
    int offset[3][MAX_VR];        /* byte offset of (type, vr) in the data; -1 = no such variable */
    unsigned char set_rule[3][MAX_VR];                         /* SET_* of (type, vr) */
    unsigned short real_inputs[MAX_IO], real_outputs[MAX_IO];  /* table positions */
    size_t input_offsets[MAX_IO], output_offsets[MAX_IO];      /* their offsets in the data */
    size_t n_real_inputs, n_real_outputs;
} Lookup;

typedef struct {
    fmi2CallbackFunctions cb;     /* copy of the environment's callbacks */
    const ModelInterface *model;
    uint64_t magic;               /* INSTANCE_MAGIC while alive (not at offset 0) */
    char *name;
    int logging_on;
    unsigned int log_mask;
    GlueState g;
    void *data;                   /* model data */
    void *scratch;                /* for init-mode evaluation and checking a loaded blob */
    FmuStateObj *states;          /* FMU states owned by this instance */
    char msg[MSG_SIZE];           /* model messages */
    Lookup *lookup;               /* own allocation: keeps the instance small */
} Instance;

/* ---- fmi2_glue_log.c: logging and the call-sequence check */

/* Logs under category cat (LOG_ERROR is always passed on). */
void glue_log(const Instance *inst, fmi2Status status, unsigned int cat, const char *fmt, ...);
/* Logs "<fn>: <message>" as an error, enters the Error state, returns fmi2Error. */
fmi2Status glue_fail(Instance *inst, const char *fn, const char *fmt, ...);
/* Logs "<fn>: <message>" as a warning (always) and returns fmi2Discard. */
fmi2Status glue_discard(const Instance *inst, const char *fn, const char *fmt, ...);
/* 1 when the current state is in mask; else logs the illegal call and returns 0. */
int glue_allowed(Instance *inst, const char *fn, unsigned int mask);

#define INSTANCE_MAGIC 0x41535049464d5549ULL /* "ASPIFMUI" */

static inline Instance *glue_instance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    return inst && inst->magic == INSTANCE_MAGIC ? inst : NULL;
}

/* Opens an fmi2 function fn taking fmi2Component c: checks the instance and the row
 * MASK_fn of the call-sequence table (the allowed case inline, it is on every call);
 * the function's name in messages is __func__. */
#define ENTER(fn)                                                                       \
    Instance *inst = glue_instance(c);                                                  \
    if (!inst) return fmi2Error;                                                        \
    if (!(inst->g.state & MASK_##fn) && !glue_allowed(inst, __func__, MASK_##fn)) return fmi2Error

/* ---- fmi2_glue_variables.c */

const char *glue_type_name(ModelVarType t);
/* Checks the model's table (offsets inside the data, unique (type, vr) and names);
 * NULL or a description of the first problem (written into buf). */
const char *glue_check_table(const ModelInterface *m, char *buf, size_t n);
/* Fills inst->lookup from the (checked) table. */
void glue_build_index(Instance *inst);
/* Writes every start value into inst->data, then the model's reset. */
void glue_write_start_values(Instance *inst);
static inline double *glue_real_at(void *data, const ModelVariable *v)
{
    return (double *)((char *)data + v->offset);
}
/* The first Real output of data that is not finite, or NULL: no call ever hands out a
 * NaN or an infinity as an output. */
const ModelVariable *glue_nonfinite_output(const Instance *inst, const void *data);
/* The same for the Real inputs (a step is not taken with a non-finite input). */
const ModelVariable *glue_nonfinite_input(const Instance *inst, const void *data);

/* The first variable of data with a value no fmi2Set or step leaves in a serialized state:
 * a Real that is not finite, a Boolean that is not 0 or 1 (docs/fmu-state.md, V1 and V2). */
const ModelVariable *glue_invalid_value(const Instance *inst, const void *data);

/* ---- fmi2_glue_state.c */

/* Frees every FMU state of the instance (at fmi2FreeInstance). */
void glue_free_states(Instance *inst);

#endif
