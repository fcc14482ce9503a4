/* fmi2_glue_cosim.c: the co-simulation functions: fmi2DoStep, fmi2CancelStep, the
 * fmi2Get*Status functions, and the derivative functions this FMU does not provide. */
#include <math.h>
#include <string.h>

#include "fmi2_glue.h"

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    ENTER(fmi2GetDirectionalDerivative);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return glue_fail(inst, __func__, "not supported (providesDirectionalDerivative = false)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    ENTER(fmi2SetRealInputDerivatives);
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    return glue_fail(inst, __func__, "not supported (canInterpolateInputs = false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    ENTER(fmi2GetRealOutputDerivatives);
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    return glue_fail(inst, __func__, "not supported (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    const ModelInterface *m;
    const ModelVariable *bad;
    double t = currentCommunicationPoint, h = communicationStepSize, end = t + h;
    int rc;
    ENTER(fmi2DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    m = inst->model;
    if (!isfinite(h) || h <= 0.0)
        return glue_fail(inst, __func__, "communicationStepSize = %g must be finite and > 0", h);
    if (!isfinite(t) || fabs(t - inst->g.time) > glue_time_tolerance(inst->g.time))
        return glue_fail(inst, __func__, "currentCommunicationPoint = %.17g differs from the FMU's time %.17g", t,
                         inst->g.time);
    if (!isfinite(end))
        return glue_fail(inst, __func__, "the step would end at t = %g: currentCommunicationPoint + "
                         "communicationStepSize must be finite", end);
    if (!(end > inst->g.time))
        return glue_fail(inst, __func__, "communicationStepSize = %g does not advance the time %.17g (it is below "
                         "the resolution of the time as a double)", h, inst->g.time);
    if (inst->g.stop_defined && end > inst->g.stop_time + glue_time_tolerance(inst->g.stop_time))
        return glue_fail(inst, __func__, "the step would end at t = %.16g, beyond stopTime = %.16g of "
                         "fmi2SetupExperiment", end, inst->g.stop_time);
    bad = glue_nonfinite_input(inst, inst->data);
    if (bad)
        return glue_fail(inst, __func__, "input %s (vr %u) = %g is not finite; the step was not taken", bad->name,
                         bad->vr, *glue_real_at(inst->data, bad));
    /* The model checks before it changes anything (model.h), and validation at
     * initialisation and deserialization keeps its outputs finite: no rollback copy. */
    inst->msg[0] = '\0';
    rc = m->do_step(inst->data, t, h, inst->msg, sizeof inst->msg);
    if (rc == MODEL_ERROR) {
        inst->g.last_step_status = fmi2Error;
        return glue_fail(inst, __func__, "step from t = %.17g with h = %g refused, state unchanged: %s", t, h,
                         inst->msg[0] ? inst->msg : "model error");
    }
    bad = glue_nonfinite_output(inst, inst->data);
    if (bad) { /* cannot happen after validation: a defect of the model, reported as such */
        inst->g.last_step_status = fmi2Error;
        return glue_fail(inst, __func__, "model defect: output %s (vr %u) = %g after the step from t = %.17g; "
                         "the instance must be reset or set to a saved state", bad->name, bad->vr,
                         *glue_real_at(inst->data, bad), t);
    }
    inst->g.time = end;
    inst->g.last_successful = end;
    if (rc == MODEL_WARNING) /* logged; the step succeeded (some masters abort on fmi2Warning) */
        glue_log(inst, fmi2Warning, LOG_WARNING, "%s: %s", __func__, inst->msg);
    inst->g.last_step_status = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    ENTER(fmi2CancelStep);
    return glue_fail(inst, __func__, "no step is in progress to cancel "
                     "(steps are synchronous, canRunAsynchronuously = false)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    ENTER(fmi2GetStatus);
    if (!value) return glue_fail(inst, __func__, "value is NULL");
    if (s == fmi2DoStepStatus) {
        *value = (fmi2Status)inst->g.last_step_status; /* steps are synchronous */
        return fmi2OK;
    }
    return glue_discard(inst, __func__, "status kind %d does not apply (only fmi2DoStepStatus: steps are "
                        "synchronous)", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ENTER(fmi2GetRealStatus);
    if (!value) return glue_fail(inst, __func__, "value is NULL");
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->g.last_successful;
        return fmi2OK;
    }
    return glue_discard(inst, __func__, "status kind %d does not apply (only fmi2LastSuccessfulTime)", (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    ENTER(fmi2GetIntegerStatus);
    if (!value) return glue_fail(inst, __func__, "value is NULL");
    return glue_discard(inst, __func__, "status kind %d does not apply (no Integer status)", (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    ENTER(fmi2GetBooleanStatus);
    if (!value) return glue_fail(inst, __func__, "value is NULL");
    if (s == fmi2Terminated) {
        *value = fmi2False; /* the slave never asks to end the simulation */
        return fmi2OK;
    }
    return glue_discard(inst, __func__, "status kind %d does not apply (only fmi2Terminated)", (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    ENTER(fmi2GetStringStatus);
    if (!value) return glue_fail(inst, __func__, "value is NULL");
    return glue_discard(inst, __func__, "status kind %d does not apply (no String status; steps are "
                        "synchronous)", (int)s);
}
