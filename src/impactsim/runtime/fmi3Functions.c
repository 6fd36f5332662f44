/* FMI 3.0 wrapper (Model Exchange and Co-Simulation): argument conversion around instance.c.
 * What the models never have (Scheduled Execution, clocks, structural parameters, variables of
 * types other than Float64/Int32/Boolean) answers in fmi3Unsupported.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3_wrapper.h"
#include "instance.h"

typedef struct {
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
} Callbacks3;

static void forward_log3(void *env, const char *name, int status, const char *category,
                         const char *msg)
{
    Callbacks3 *cb = (Callbacks3 *)env;
    (void)name;
    if (cb && cb->logger) cb->logger(cb->env, (fmi3Status)status, category, msg);
}

fmi3Status fmi3_unsupported(fmi3Instance instance, const char *what)
{
    if (instance) inst_log(INST, ST_ERROR, "logStatusError", "%s is not supported", what);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    (void)nCategories;
    (void)categories;
    CHECK(instance);
    INST->logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, int is_cs, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback logger)
{
    Callbacks3 *cb = (Callbacks3 *)calloc(1, sizeof(Callbacks3));
    Instance *I;
    if (!cb) return NULL;
    cb->logger = logger;
    cb->env = env;
    I = inst_new(name, token, is_cs, cb, forward_log3, loggingOn);
    if (!I) {
        if (logger)
            logger(env, fmi3Error, "logStatusError",
                   "instantiation failed (token mismatch, parameters or memory)");
        free(cb);
    }
    return I;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)resourcePath;
    (void)visible;
    return instantiate(instanceName, instantiationToken, 0, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    /* events are always handled inside doStep, so event mode is never requested */
    (void)resourcePath;
    (void)visible;
    (void)eventModeUsed;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    return instantiate(instanceName, instantiationToken, 1, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "Scheduled Execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    void *cb;
    if (!instance) return;
    cb = INST->env;
    inst_free(INST);
    free(cb);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK(instance);
    return (fmi3Status)inst_enter_init(INST, toleranceDefined, tolerance, startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    CHECK(instance);
    return (fmi3Status)inst_exit_init(INST);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    CHECK(instance);
    INST->s->phase = PH_EVENT;
    INST->s->n_event_iter = 0;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    CHECK(instance);
    INST->s->phase = PH_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    CHECK(instance);
    return (fmi3Status)inst_reset(INST);
}

/* ---- get / set -------------------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    CHECK(instance && nValues == nValueReferences);
    return (fmi3Status)inst_get(INST, valueReferences, nValueReferences, values, VT_REAL);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    CHECK(instance && nValues == nValueReferences);
    return (fmi3Status)inst_set(INST, valueReferences, nValueReferences, values, VT_REAL);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues)
{
    size_t k;
    CHECK(instance && nValues == nValueReferences);
    for (k = 0; k < nValueReferences; k++) {
        double v;
        int rc = inst_get(INST, &valueReferences[k], 1, &v, VT_INTEGER);
        if (rc != ST_OK) return (fmi3Status)rc;
        values[k] = (fmi3Int32)v;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues)
{
    size_t k;
    CHECK(instance && nValues == nValueReferences);
    for (k = 0; k < nValueReferences; k++) {
        double v = (double)values[k];
        int rc = inst_set(INST, &valueReferences[k], 1, &v, VT_INTEGER);
        if (rc != ST_OK) return (fmi3Status)rc;
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues)
{
    size_t k;
    CHECK(instance && nValues == nValueReferences);
    for (k = 0; k < nValueReferences; k++) {
        double v;
        int rc = inst_get(INST, &valueReferences[k], 1, &v, VT_BOOLEAN);
        if (rc != ST_OK) return (fmi3Status)rc;
        values[k] = v != 0.0;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues)
{
    size_t k;
    CHECK(instance && nValues == nValueReferences);
    for (k = 0; k < nValueReferences; k++) {
        double v = values[k] ? 1.0 : 0.0;
        int rc = inst_set(INST, &valueReferences[k], 1, &v, VT_BOOLEAN);
        if (rc != ST_OK) return (fmi3Status)rc;
    }
    return fmi3OK;
}

/* ---- FMU state -------------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    CHECK(instance && FMUState);
    return (fmi3Status)inst_state_get(INST, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    CHECK(instance);
    return (fmi3Status)inst_state_set(INST, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    CHECK(instance && FMUState);
    inst_state_free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)FMUState;
    CHECK(instance && size);
    *size = inst_state_size(INST);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    CHECK(instance);
    return (fmi3Status)inst_state_serialize(INST, FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    CHECK(instance && FMUState);
    return (fmi3Status)inst_state_deserialize(INST, serializedState, size, FMUState);
}

/* ---- partial derivatives ---------------------------------------------------------------- */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    CHECK(instance && nSeed == nKnowns && nSensitivity == nUnknowns);
    return (fmi3Status)inst_directional(INST, unknowns, nUnknowns, knowns, nKnowns, seed,
                                        sensitivity);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return fmi3_unsupported(instance, "fmi3GetAdjointDerivative");
}

/* ---- events and Model Exchange ---------------------------------------------------------- */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    int changed = 0, rc;
    CHECK(instance);
    rc = inst_update_modes(INST, &changed);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = changed != 0;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = fmi3False;
    if (nextEventTimeDefined) *nextEventTimeDefined = fmi3False;
    if (nextEventTime) *nextEventTime = 0.0;
    return (fmi3Status)rc;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    CHECK(instance);
    INST->s->phase = PH_CONT;
    INST->s->n_event_iter = 0;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(instance && enterEventMode && terminateSimulation);
    *enterEventMode = fmi3False; /* no step events: all events are state events */
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    CHECK(instance);
    return (fmi3Status)inst_set_time(INST, time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    CHECK(instance);
    return (fmi3Status)inst_set_states(INST, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    CHECK(instance);
    return (fmi3Status)inst_get_derivatives(INST, derivatives, nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    CHECK(instance);
    return (fmi3Status)inst_get_event_indicators(INST, eventIndicators, nEventIndicators);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    CHECK(instance);
    return (fmi3Status)inst_get_states(INST, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    CHECK(instance);
    return (fmi3Status)inst_get_nominals(INST, nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    CHECK(instance && nEventIndicators);
    *nEventIndicators = (size_t)INST->mi->nz;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    CHECK(instance && nContinuousStates);
    *nContinuousStates = (size_t)INST->mi->nx;
    return fmi3OK;
}

/* ---- Co-Simulation ---------------------------------------------------------------------- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    CHECK(instance);
    INST->s->phase = PH_STEP;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    CHECK(instance && nValues == nValueReferences);
    return (fmi3Status)inst_get_output_derivatives(INST, valueReferences, nValueReferences, orders,
                                                   values);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    int rc;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(instance);
    rc = inst_do_step(INST, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False; /* handled inside the step */
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = INST->s->last_ok;
    return (fmi3Status)rc;
}
