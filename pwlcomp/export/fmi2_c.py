"""The FMI 2.0 Co-Simulation functions of the FMU's C (see :mod:`pwlcomp.export.fmi_c`).

``FUNCTIONS`` is the text of the functions that do something (a ``str.format``
template: braces doubled); ``STUBS`` the signatures of those that refuse.
"""

from __future__ import annotations

__all__ = ["FUNCTIONS", "STUBS"]

FUNCTIONS = """
static void log_error(Instance *c, const char *message)
{{
    if (c != NULL && c->logger != NULL) {{
        c->logger(c->env, c->name, fmi2Error, "logStatusError", "%s", message);
    }}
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

const char *fmi2GetTypesPlatform(void) {{ return fmi2TypesPlatform; }}
const char *fmi2GetVersion(void) {{ return fmi2Version; }}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{{
    (void)nCategories;
    (void)categories;
    if (c == NULL) return fmi2Error;
    ((Instance *)c)->logging = loggingOn;
    return fmi2OK;
}}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{{
    Instance *c;
    (void)fmuResourceLocation;
    (void)visible;
    if (instanceName == NULL) instanceName = "";
    if (fmuType != fmi2CoSimulation || fmuGUID == NULL || strcmp(fmuGUID, TOKEN) != 0) {{
        if (functions != NULL && functions->logger != NULL) {{
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", "%s", fmuType != fmi2CoSimulation
                              ? "this FMU is for Co-Simulation only"
                              : "the GUID is not this FMU's (" TOKEN ")");
        }}
        return NULL;
    }}
    c = new_instance(instanceName);
    if (c == NULL) return NULL;
    if (functions != NULL) {{
        c->logger = functions->logger;
        c->env = functions->componentEnvironment;
    }}
    c->logging = loggingOn;
    c->phase = INSTANTIATED;
    return c;
}}

void fmi2FreeInstance(fmi2Component c) {{ free_instance((Instance *)c); }}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime)
{{
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!ready((Instance *)c, 0)) return fmi2Error;
    ((Instance *)c)->time = startTime;
    return fmi2OK;
}}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{{
    if (!ready((Instance *)c, 0)) return fmi2Error;
    ((Instance *)c)->phase = INITIALIZATION;
    return fmi2OK;
}}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{{
    if (!ready((Instance *)c, 0)) return fmi2Error;
    ((Instance *)c)->phase = STEPPING;
    return fmi2OK;
}}

fmi2Status fmi2Terminate(fmi2Component c)
{{
    if (c == NULL) return fmi2Error;
    ((Instance *)c)->phase = TERMINATED;
    return fmi2OK;
}}

fmi2Status fmi2Reset(fmi2Component c)
{{
    if (c == NULL) return fmi2Error;
    start_values((Instance *)c);
    ((Instance *)c)->phase = INSTANTIATED;
    return fmi2OK;
}}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{{
    Instance *s = (Instance *)c;
    size_t i;
    if (!ready(s, 0)) return fmi2Error;
    for (i = 0; i < nvr; i++) {{
        switch (vr[i]) {{
        case VR_W_D: case VR_W: case VR_T: value[i] = s->in[vr[i] - VR_W_D]; break;
        case VR_U: value[i] = s->u; break;
        case VR_TS: value[i] = FMU_TS; break;
        default: log_error(s, "no Real variable has this value reference");
            return fmi2Error;
        }}
    }}
    return fmi2OK;
}}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{{
    Instance *s = (Instance *)c;
    size_t i;
    if (!ready(s, 0)) return fmi2Error;
    for (i = 0; i < nvr; i++) {{
        if (vr[i] < VR_W_D || vr[i] > VR_T) {{
            log_error(s, "only the inputs w_d, w and T can be set");
            return fmi2Error;
        }}
        s->in[vr[i] - VR_W_D] = value[i];
    }}
    return fmi2OK;
}}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{{
    Instance *s = (Instance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!ready(s, 1)) return fmi2Error;
    if (!step_ok(communicationStepSize)) {{
        log_error(s, "the communication step size must be Ts, the controller's fixed "
                  "sample time (canHandleVariableCommunicationStepSize is false)");
        s->phase = FAILED;
        return fmi2Error;
    }}
    one_step(s);
    s->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}}
"""

#: FMI 2 functions every importer may load: present, and refusing
STUBS = [
    ("fmi2GetInteger", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
                       "fmi2Integer value[]", "nvr"),
    ("fmi2GetBoolean", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
                       "fmi2Boolean value[]", "nvr"),
    ("fmi2GetString", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
                      "fmi2String value[]", "nvr"),
    ("fmi2SetInteger", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
                       "const fmi2Integer value[]", "nvr"),
    ("fmi2SetBoolean", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
                       "const fmi2Boolean value[]", "nvr"),
    ("fmi2SetString", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
                      "const fmi2String value[]", "nvr"),
    ("fmi2GetFMUstate", "fmi2Component c, fmi2FMUstate* FMUstate", None),
    ("fmi2SetFMUstate", "fmi2Component c, fmi2FMUstate FMUstate", None),
    ("fmi2FreeFMUstate", "fmi2Component c, fmi2FMUstate* FMUstate", None),
    ("fmi2SerializedFMUstateSize", "fmi2Component c, fmi2FMUstate FMUstate, size_t* size", None),
    ("fmi2SerializeFMUstate", "fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte state[], "
                              "size_t size", None),
    ("fmi2DeSerializeFMUstate", "fmi2Component c, const fmi2Byte serializedState[], size_t size, "
                                "fmi2FMUstate* FMUstate", None),
    ("fmi2GetDirectionalDerivative", "fmi2Component c, const fmi2ValueReference vUnknown_ref[], "
     "size_t nUnknown, const fmi2ValueReference vKnown_ref[], size_t nKnown, "
     "const fmi2Real dvKnown[], fmi2Real dvUnknown[]", None),
    ("fmi2SetRealInputDerivatives", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
                                    "const fmi2Integer order[], const fmi2Real value[]", None),
    ("fmi2GetRealOutputDerivatives", "fmi2Component c, const fmi2ValueReference vr[], "
                                     "size_t nvr, const fmi2Integer order[], fmi2Real value[]",
     None),
    ("fmi2CancelStep", "fmi2Component c", None),
    ("fmi2GetStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Status* value", None),
    ("fmi2GetRealStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Real* value", None),
    ("fmi2GetIntegerStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Integer* value", None),
    ("fmi2GetBooleanStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value", None),
    ("fmi2GetStringStatus", "fmi2Component c, const fmi2StatusKind s, fmi2String* value", None),
]
