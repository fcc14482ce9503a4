/* fmi2_glue_log.c: logging, the failure and discard returns of every glue file, the
 * models' error message (model_error) and the call-sequence check against the table of
 * fmi2_glue.h. Its own file, called by the other glue files and the models and calling
 * none of them, so that no two glue files call each other. */
#include <stdarg.h>
#include <stdio.h>

#include "fmi2_glue.h"

/* ----------------------------------------------------------------- logging ----- */

static const char *category_name(unsigned int cat)
{
    return cat == LOG_ERROR ? "logStatusError" : (cat == LOG_WARNING ? "logStatusWarning" : "logEvents");
}

/* Passes the message to the logger when its category is enabled or always is set. */
static void vlog_msg(const Instance *inst, fmi2Status status, unsigned int cat, int always,
                     const char *fmt, va_list ap)
{
    char text[1024], escaped[2048];
    size_t i, j = 0;
    if (!inst->cb.logger) return;
    if (!always && !(inst->log_mask & cat)) return;
    vsnprintf(text, sizeof text, fmt, ap);
    /* the logger treats the message as a printf format: escape '%' */
    for (i = 0; text[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category_name(cat), escaped);
}

static void log_always(const Instance *inst, fmi2Status status, unsigned int cat, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog_msg(inst, status, cat, 1, fmt, ap);
    va_end(ap);
}

void glue_log(const Instance *inst, fmi2Status status, unsigned int cat, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog_msg(inst, status, cat, cat == LOG_ERROR, fmt, ap);
    va_end(ap);
}

/* Logs "<fn>: <message>" whatever the enabled categories. */
static void log_function(const Instance *inst, fmi2Status status, unsigned int cat, const char *fn,
                         const char *fmt, va_list ap)
{
    char text[900];
    vsnprintf(text, sizeof text, fmt, ap);
    log_always(inst, status, cat, "%s: %s", fn, text);
}

fmi2Status glue_fail(Instance *inst, const char *fn, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    log_function(inst, fmi2Error, LOG_ERROR, fn, fmt, ap);
    va_end(ap);
    inst->g.state = ST_ERROR;
    return fmi2Error;
}

fmi2Status glue_discard(const Instance *inst, const char *fn, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    log_function(inst, fmi2Discard, LOG_WARNING, fn, fmt, ap);
    va_end(ap);
    return fmi2Discard;
}

int model_error(char *msg, size_t msg_size, const char *fmt, ...)
{
    va_list ap;
    if (msg && msg_size > 0) {
        va_start(ap, fmt);
        vsnprintf(msg, msg_size, fmt, ap);
        va_end(ap);
    }
    return MODEL_ERROR;
}

/* ------------------------------------------------------- call sequence ----- */

static const char *state_name(unsigned int s)
{
    switch (s) {
    case ST_INSTANTIATED: return "Instantiated";
    case ST_INIT_MODE: return "InitializationMode";
    case ST_STEP_COMPLETE: return "StepComplete";
    case ST_TERMINATED: return "Terminated";
    case ST_ERROR: return "Error";
    default: return "unknown";
    }
}

static void describe_states(unsigned int mask, char *out, size_t n)
{
    unsigned int s;
    size_t len = 0;
    snprintf(out, n, "none of this FMU's states");
    for (s = ST_INSTANTIATED; s <= ST_ERROR; s <<= 1) {
        if (!(mask & s)) continue;
        len += (size_t)snprintf(out + len, len < n ? n - len : 0, "%s%s", len ? ", " : "", state_name(s));
        if (len >= n) return;
    }
}

int glue_allowed(Instance *inst, const char *fn, unsigned int mask)
{
    char states[128];
    if (inst->g.state & mask) return 1;
    describe_states(mask, states, sizeof states);
    glue_fail(inst, fn, "illegal call sequence (called in state %s; allowed in: %s)",
              state_name(inst->g.state), states);
    return 0;
}
