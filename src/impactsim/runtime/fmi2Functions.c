/* FMI 2.0 wrapper (Model Exchange and Co-Simulation): argument conversion around instance.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
} Callbacks2;

static void forward_log2(void *env, const char *name, int status, const char *category,
                         const char *msg)
{
    Callbacks2 *cb = (Callbacks2 *)env;
    if (cb && cb->logger) cb->logger(cb->env, name, (fmi2Status)status, category, "%s", msg);
}

#define INST ((Instance *)c)
#define CHECK(c)                      \
    do {                              \
        if (!(c)) return fmi2Error;   \
    } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    (void)nCategories;
    (void)categories;
    CHECK(c);
    INST->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Callbacks2 *cb = (Callbacks2 *)calloc(1, sizeof(Callbacks2));
    Instance *I;
    (void)fmuResourceLocation;
    (void)visible;
    if (!cb) return NULL;
    if (functions) {
        cb->logger = functions->logger;
        cb->env = functions->componentEnvironment;
    }
    I = inst_new(instanceName, fmuGUID, fmuType == fmi2CoSimulation, cb, forward_log2, loggingOn);
    if (!I) {
        if (cb->logger)
            cb->logger(cb->env, instanceName, fmi2Error, "logStatusError",
                       "instantiation failed (token mismatch, parameters or memory)");
        free(cb);
    }
    return I;
}

void fmi2FreeInstance(fmi2Component c)
{
    void *cb;
    if (!c) return;
    cb = INST->env;
    inst_free(INST);
    free(cb);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK(c);
    INST->s->time = startTime;
    INST->s->t_u = startTime;
    INST->s->tol_exp = toleranceDefined && tolerance > 0.0 ? tolerance : 0.0;
    INST->s->valid = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK(c);
    return (fmi2Status)inst_enter_init(INST, INST->s->tol_exp > 0.0, INST->s->tol_exp,
                                       INST->s->time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK(c);
    return (fmi2Status)inst_exit_init(INST);
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK(c);
    INST->s->phase = PH_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK(c);
    return (fmi2Status)inst_reset(INST);
}

/* ---- get / set: Integer and Boolean are parameters stored as doubles ------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    CHECK(c);
    return (fmi2Status)inst_get(INST, vr, nvr, value, VT_REAL);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    CHECK(c);
    return (fmi2Status)inst_set(INST, vr, nvr, value, VT_REAL);
}

static fmi2Status get_int_like(Instance *I, const fmi2ValueReference vr[], size_t nvr,
                               int value[], int type)
{
    size_t k;
    for (k = 0; k < nvr; k++) {
        double v;
        int rc = inst_get(I, &vr[k], 1, &v, type);
        if (rc != ST_OK) return (fmi2Status)rc;
        value[k] = (int)v;
    }
    return fmi2OK;
}

static fmi2Status set_int_like(Instance *I, const fmi2ValueReference vr[], size_t nvr,
                               const int value[], int type)
{
    size_t k;
    for (k = 0; k < nvr; k++) {
        double v = (double)value[k];
        int rc = inst_set(I, &vr[k], 1, &v, type);
        if (rc != ST_OK) return (fmi2Status)rc;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    CHECK(c);
    return get_int_like(INST, vr, nvr, value, VT_INTEGER);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    CHECK(c);
    return set_int_like(INST, vr, nvr, value, VT_INTEGER);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    CHECK(c);
    return get_int_like(INST, vr, nvr, value, VT_BOOLEAN);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    CHECK(c);
    return set_int_like(INST, vr, nvr, value, VT_BOOLEAN);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    (void)vr;
    (void)value;
    CHECK(c);
    if (nvr == 0) return fmi2OK;
    inst_log(INST, ST_ERROR, "logStatusError", "the model has no String variables");
    return fmi2Error;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    (void)vr;
    (void)value;
    CHECK(c);
    if (nvr == 0) return fmi2OK;
    inst_log(INST, ST_ERROR, "logStatusError", "the model has no String variables");
    return fmi2Error;
}

/* ---- FMU state -------------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c && FMUstate);
    return (fmi2Status)inst_state_get(INST, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECK(c);
    return (fmi2Status)inst_state_set(INST, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c && FMUstate);
    inst_state_free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    CHECK(c && size);
    *size = inst_state_size(INST);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    CHECK(c);
    return (fmi2Status)inst_state_serialize(INST, FMUstate, (unsigned char *)serializedState,
                                            size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    CHECK(c && FMUstate);
    return (fmi2Status)inst_state_deserialize(INST, (const unsigned char *)serializedState, size,
                                              FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    CHECK(c);
    return (fmi2Status)inst_directional(INST, vUnknown_ref, nUnknown, vKnown_ref, nKnown,
                                        dvKnown, dvUnknown);
}

/* ---- Model Exchange --------------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    CHECK(c);
    INST->s->phase = PH_EVENT;
    INST->s->n_event_iter = 0;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    int changed = 0, rc;
    CHECK(c && info);
    rc = inst_update_modes(INST, &changed);
    info->newDiscreteStatesNeeded = changed ? fmi2True : fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return (fmi2Status)rc;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    CHECK(c);
    INST->s->phase = PH_CONT;
    INST->s->n_event_iter = 0;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c && enterEventMode && terminateSimulation);
    *enterEventMode = fmi2False; /* no step events: all events are state events */
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    CHECK(c);
    return (fmi2Status)inst_set_time(INST, time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    CHECK(c);
    return (fmi2Status)inst_set_states(INST, x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    CHECK(c);
    return (fmi2Status)inst_get_derivatives(INST, derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    CHECK(c);
    return (fmi2Status)inst_get_event_indicators(INST, eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    CHECK(c);
    return (fmi2Status)inst_get_states(INST, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    CHECK(c);
    return (fmi2Status)inst_get_nominals(INST, x_nominal, nx);
}

/* ---- Co-Simulation ---------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    CHECK(c);
    return (fmi2Status)inst_set_input_derivatives(INST, vr, nvr, order, value);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    CHECK(c);
    return (fmi2Status)inst_get_output_derivatives(INST, vr, nvr, order, value);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c);
    return (fmi2Status)inst_do_step(INST, currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK(c);
    /* doStep is synchronous and never returns fmi2Pending: there is nothing to cancel */
    inst_log(INST, ST_WARNING, "logStatusWarning", "fmi2CancelStep: no step is pending");
    return fmi2Warning;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK(c && value);
    if (s != fmi2DoStepStatus) return fmi2Discard;
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK(c && value);
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = INST->s->last_ok;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    CHECK(c);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK(c && value);
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CHECK(c && value);
    if (s != fmi2PendingStatus) return fmi2Discard;
    *value = "";
    return fmi2OK;
}
