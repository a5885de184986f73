"""The FMI 3.0 Co-Simulation functions of the FMU's C (see :mod:`pwlcomp.export.fmi_c`).

``FUNCTIONS`` is the text of the functions that do something (a ``str.format``
template: braces doubled); ``STUBS`` the signatures of those that refuse,
``NOT_INSTANTIATED`` the two instantiations other than Co-Simulation.
"""

from __future__ import annotations

__all__ = ["FUNCTIONS", "STUBS", "NOT_INSTANTIATED"]

FUNCTIONS = """
static void log_error(Instance *c, const char *message)
{{
    if (c != NULL && c->logger != NULL) c->logger(c->env, fmi3Error, "logStatusError", message);
}}

static int ready(Instance *c, int stepping)
{{
    if (c == NULL) return 0;
    if (c->phase == FAILED) {{
        log_error(c, "the instance failed before; reset or free it");
        return 0;
    }}
    if (stepping && c->phase != STEPPING) {{
        log_error(c, "doStep is allowed after exitInitializationMode only");
        return 0;
    }}
    return 1;
}}

const char *fmi3GetVersion(void) {{ return fmi3Version; }}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{{
    (void)nCategories;
    (void)categories;
    if (instance == NULL) return fmi3Error;
    ((Instance *)instance)->logging = loggingOn;
    return fmi3OK;
}}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{{
    Instance *c;
    (void)resourcePath;
    (void)visible;
    (void)eventModeUsed;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (instanceName == NULL) instanceName = "";
    if (instantiationToken == NULL || strcmp(instantiationToken, TOKEN) != 0) {{
        if (logMessage != NULL) {{
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "the instantiation token is not this FMU's (" TOKEN ")");
        }}
        return NULL;
    }}
    c = new_instance(instanceName);
    if (c == NULL) return NULL;
    c->logger = logMessage;
    c->env = instanceEnvironment;
    c->logging = loggingOn;
    c->phase = INSTANTIATED;
    return c;
}}

void fmi3FreeInstance(fmi3Instance instance) {{ free_instance((Instance *)instance); }}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{{
    Instance *c = (Instance *)instance;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!ready(c, 0)) return fmi3Error;
    c->time = startTime;
    c->phase = INITIALIZATION;
    return fmi3OK;
}}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{{
    if (!ready((Instance *)instance, 0)) return fmi3Error;
    ((Instance *)instance)->phase = STEPPING;
    return fmi3OK;
}}

fmi3Status fmi3Terminate(fmi3Instance instance)
{{
    if (instance == NULL) return fmi3Error;
    ((Instance *)instance)->phase = TERMINATED;
    return fmi3OK;
}}

fmi3Status fmi3Reset(fmi3Instance instance)
{{
    if (instance == NULL) return fmi3Error;
    start_values((Instance *)instance);
    ((Instance *)instance)->phase = INSTANTIATED;
    return fmi3OK;
}}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{{
    Instance *c = (Instance *)instance;
    size_t i;
    if (!ready(c, 0)) return fmi3Error;
    if (nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {{
        switch (valueReferences[i]) {{
        case VR_TIME: values[i] = c->time; break;
        case VR_W_D: case VR_W: case VR_T: values[i] = c->in[valueReferences[i] - VR_W_D]; break;
        case VR_U: values[i] = c->u; break;
        case VR_TS: values[i] = FMU_TS; break;
        default: log_error(c, "no Float64 variable has this value reference");
            return fmi3Error;
        }}
    }}
    return fmi3OK;
}}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{{
    Instance *c = (Instance *)instance;
    size_t i;
    if (!ready(c, 0)) return fmi3Error;
    if (nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {{
        if (valueReferences[i] < VR_W_D || valueReferences[i] > VR_T) {{
            log_error(c, "only the inputs w_d, w and T can be set");
            return fmi3Error;
        }}
        c->in[valueReferences[i] - VR_W_D] = values[i];
    }}
    return fmi3OK;
}}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{{
    Instance *c = (Instance *)instance;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (eventHandlingNeeded != NULL) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi3False;
    if (earlyReturn != NULL) *earlyReturn = fmi3False;
    if (!ready(c, 1)) return fmi3Error;
    if (!step_ok(communicationStepSize)) {{
        log_error(c, "the communication step size must be Ts, the controller's fixed sample "
                  "time (fixedInternalStepSize; canHandleVariableCommunicationStepSize is false)");
        c->phase = FAILED;
        return fmi3Error;
    }}
    one_step(c);
    c->time = currentCommunicationPoint + communicationStepSize;
    if (lastSuccessfulTime != NULL) *lastSuccessfulTime = c->time;
    return fmi3OK;
}}
"""

_V = "const fmi3ValueReference valueReferences[], size_t nValueReferences"
_TYPES = ("Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
               "UInt64", "Boolean", "String")
STUBS = [
    *[(f"fmi3Get{t}", f"fmi3Instance instance, {_V}, fmi3{t} values[], size_t nValues",
       "nValueReferences") for t in _TYPES],
    *[(f"fmi3Set{t}", f"fmi3Instance instance, {_V}, const fmi3{t} values[], size_t nValues",
       "nValueReferences") for t in _TYPES],
    ("fmi3GetBinary", f"fmi3Instance instance, {_V}, size_t valueSizes[], fmi3Binary values[], "
                      "size_t nValues", "nValueReferences"),
    ("fmi3SetBinary", f"fmi3Instance instance, {_V}, const size_t valueSizes[], "
                      "const fmi3Binary values[], size_t nValues", "nValueReferences"),
    ("fmi3GetClock", f"fmi3Instance instance, {_V}, fmi3Clock values[]", "nValueReferences"),
    ("fmi3SetClock", f"fmi3Instance instance, {_V}, const fmi3Clock values[]",
     "nValueReferences"),
    ("fmi3EnterEventMode", "fmi3Instance instance", None),
    ("fmi3GetNumberOfVariableDependencies", "fmi3Instance instance, fmi3ValueReference "
     "valueReference, size_t* nDependencies", None),
    ("fmi3GetVariableDependencies", "fmi3Instance instance, fmi3ValueReference dependent, "
     "size_t elementIndicesOfDependent[], fmi3ValueReference independents[], "
     "size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[], "
     "size_t nDependencies", None),
    ("fmi3GetFMUState", "fmi3Instance instance, fmi3FMUState* FMUState", None),
    ("fmi3SetFMUState", "fmi3Instance instance, fmi3FMUState FMUState", None),
    ("fmi3FreeFMUState", "fmi3Instance instance, fmi3FMUState* FMUState", None),
    ("fmi3SerializedFMUStateSize", "fmi3Instance instance, fmi3FMUState FMUState, size_t* size",
     None),
    ("fmi3SerializeFMUState", "fmi3Instance instance, fmi3FMUState FMUState, "
     "fmi3Byte serializedState[], size_t size", None),
    ("fmi3DeserializeFMUState", "fmi3Instance instance, const fmi3Byte serializedState[], "
     "size_t size, fmi3FMUState* FMUState", None),
    *[(f"fmi3Get{k}Derivative", "fmi3Instance instance, const fmi3ValueReference unknowns[], "
       "size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, "
       "const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity",
       None) for k in ("Directional", "Adjoint")],
    ("fmi3EnterConfigurationMode", "fmi3Instance instance", None),
    ("fmi3ExitConfigurationMode", "fmi3Instance instance", None),
    ("fmi3GetIntervalDecimal", f"fmi3Instance instance, {_V}, fmi3Float64 intervals[], "
     "fmi3IntervalQualifier qualifiers[]", None),
    ("fmi3GetIntervalFraction", f"fmi3Instance instance, {_V}, fmi3UInt64 counters[], "
     "fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]", None),
    ("fmi3GetShiftDecimal", f"fmi3Instance instance, {_V}, fmi3Float64 shifts[]", None),
    ("fmi3GetShiftFraction", f"fmi3Instance instance, {_V}, fmi3UInt64 counters[], "
     "fmi3UInt64 resolutions[]", None),
    ("fmi3SetIntervalDecimal", f"fmi3Instance instance, {_V}, const fmi3Float64 intervals[]",
     None),
    ("fmi3SetIntervalFraction", f"fmi3Instance instance, {_V}, const fmi3UInt64 counters[], "
     "const fmi3UInt64 resolutions[]", None),
    ("fmi3SetShiftDecimal", f"fmi3Instance instance, {_V}, const fmi3Float64 shifts[]", None),
    ("fmi3SetShiftFraction", f"fmi3Instance instance, {_V}, const fmi3UInt64 counters[], "
     "const fmi3UInt64 resolutions[]", None),
    ("fmi3EvaluateDiscreteStates", "fmi3Instance instance", None),
    ("fmi3UpdateDiscreteStates", "fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate, "
     "fmi3Boolean* terminateSimulation, fmi3Boolean* nominalsOfContinuousStatesChanged, "
     "fmi3Boolean* valuesOfContinuousStatesChanged, fmi3Boolean* nextEventTimeDefined, "
     "fmi3Float64* nextEventTime", None),
    ("fmi3EnterContinuousTimeMode", "fmi3Instance instance", None),
    ("fmi3CompletedIntegratorStep", "fmi3Instance instance, fmi3Boolean "
     "noSetFMUStatePriorToCurrentPoint, fmi3Boolean* enterEventMode, "
     "fmi3Boolean* terminateSimulation", None),
    ("fmi3SetTime", "fmi3Instance instance, fmi3Float64 time", None),
    ("fmi3SetContinuousStates", "fmi3Instance instance, const fmi3Float64 continuousStates[], "
     "size_t nContinuousStates", None),
    ("fmi3GetContinuousStateDerivatives", "fmi3Instance instance, fmi3Float64 derivatives[], "
     "size_t nContinuousStates", None),
    ("fmi3GetEventIndicators", "fmi3Instance instance, fmi3Float64 eventIndicators[], "
     "size_t nEventIndicators", None),
    ("fmi3GetContinuousStates", "fmi3Instance instance, fmi3Float64 continuousStates[], "
     "size_t nContinuousStates", None),
    ("fmi3GetNominalsOfContinuousStates", "fmi3Instance instance, fmi3Float64 nominals[], "
     "size_t nContinuousStates", None),
    ("fmi3GetNumberOfEventIndicators", "fmi3Instance instance, size_t* nEventIndicators", None),
    ("fmi3GetNumberOfContinuousStates", "fmi3Instance instance, size_t* nContinuousStates", None),
    ("fmi3EnterStepMode", "fmi3Instance instance", None),
    ("fmi3GetOutputDerivatives", f"fmi3Instance instance, {_V}, const fmi3Int32 orders[], "
     "fmi3Float64 values[], size_t nValues", None),
    ("fmi3ActivateModelPartition", "fmi3Instance instance, fmi3ValueReference clockReference, "
     "fmi3Float64 activationTime", None),
]

NOT_INSTANTIATED = """
fmi3Instance fmi3InstantiateModelExchange(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)instanceEnvironment; (void)logMessage;
    return NULL;  /* Co-Simulation only */
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)instanceEnvironment; (void)logMessage; (void)clockUpdate;
    (void)lockPreemption; (void)unlockPreemption;
    return NULL;  /* Co-Simulation only */
}
"""
