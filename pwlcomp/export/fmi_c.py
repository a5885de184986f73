"""The C of the FMU: the FMI 2.0 and 3.0 Co-Simulation interface around ``pwlcomp_step``.

:func:`wrapper_source` writes ``pwlcomp_fmu.c``: one instance holds the
controller's state (``pwlcomp_state_size()`` bytes), the inputs set at the
current communication point, the output and a buffer of ``delay - 1``
commands. ``doStep(t_k, h)`` with ``h = Ts`` (to 1e-9 of it: an importer's
``t_{k+1} - t_k`` is rounded) quantises ``w`` and ``T`` as the drive does
(``q floor(v/q + 1/2)``, :func:`pwlcomp.loops.discrete.quantize`), runs one
``pwlcomp_step`` and makes the output ``u`` the command of ``delay - 1`` steps
before (``u_k`` for one sample of delay: the importer holds it over the next
interval, which is the sampled loop's delay). Any other step size is an error,
and so is an instantiation token that is not this FMU's. Every other function
of the interface is present (FMPy loads them all) and refuses (no state
saving, no derivatives, no events). The FMU's variables are Float64 in both
precisions; a float32 controller gets its inputs rounded to float.
"""

from __future__ import annotations

import re

from . import fmi2_c, fmi3_c

__all__ = ["wrapper_source", "VR"]

#: the value references (FMI 3 adds ``time`` at 0)
VR = {"time": 0, "w_d": 1, "w": 2, "T": 3, "u": 4, "Ts": 5}

_COMMON = """
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "{fmi_header}"
#include "pwlcomp_controller.h"

#define TOKEN "{token}"
#define FMU_TS {Ts} /* the fixed communication step (s) */
#define FMU_DELAY {delay}
#define FMU_BUF ({delay} > 1 ? {delay} - 1 : 1)
#define W_QUANTUM {w_quantum}
#define T_QUANTUM {T_quantum}
#define VR_TIME 0
#define VR_W_D 1
#define VR_W 2
#define VR_T 3
#define VR_U 4
#define VR_TS 5

enum phase {{INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, FAILED}};

typedef struct {{
    INSTANCE_HEAD
    char *name;
    int logging;
    enum phase phase;
    void *ctrl;          /* pwlcomp_state_size() bytes */
    double in[3];        /* w_d, w, T set at the current communication point */
    double u;            /* the output */
    double buf[FMU_BUF]; /* the delay - 1 newest commands, oldest first */
    double time;
}} Instance;

/* discrete.quantize: q floor(v / q + 1/2), v itself for q <= 0 */
static double quantize(double v, double q)
{{
    if (q > 0.0) return q * floor(v / q + 0.5);
    return v;
}}

static void start_values(Instance *c)
{{
    int i;
    pwlcomp_init(c->ctrl);
    c->in[0] = c->in[1] = c->in[2] = 0.0;
    c->u = 0.0;
    for (i = 0; i < FMU_BUF; i++) c->buf[i] = 0.0;
}}

static int step_ok(double h)
{{
    return fabs(h - FMU_TS) <= 1e-9 * FMU_TS;
}}

/* one sample: u_k from the inputs set at t_k; the output becomes u_(k - delay + 1) */
static void one_step(Instance *c)
{{
    double u_k = (double)pwlcomp_step(c->ctrl, (pwlcomp_real)c->in[0],
                                      (pwlcomp_real)quantize(c->in[1], W_QUANTUM),
                                      (pwlcomp_real)quantize(c->in[2], T_QUANTUM));
    if (FMU_DELAY > 1) {{
        int i;
        c->u = c->buf[0];
        for (i = 0; i + 1 < FMU_BUF; i++) c->buf[i] = c->buf[i + 1];
        c->buf[FMU_BUF - 1] = u_k;
    }} else {{
        c->u = u_k;
    }}
}}

static char *copy_string(const char *s)
{{
    size_t n = strlen(s) + 1;
    char *out = (char *)malloc(n);
    if (out != NULL) memcpy(out, s, n);
    return out;
}}

static Instance *new_instance(const char *name)
{{
    Instance *c = (Instance *)calloc(1, sizeof(Instance));
    if (c == NULL) return NULL;
    c->ctrl = calloc(1, pwlcomp_state_size());
    c->name = copy_string(name);
    if (c->ctrl == NULL || c->name == NULL) {{
        free(c->ctrl);
        free(c->name);
        free(c);
        return NULL;
    }}
    start_values(c);
    return c;
}}

static void free_instance(Instance *c)
{{
    if (c == NULL) return;
    free(c->ctrl);
    free(c->name);
    free(c);
}}
"""

def _stubs(table, fmi: str) -> str:
    """Functions that refuse: ``fmiNError`` (``fmiNOK`` when asked for no variables)."""
    out = []
    for name, params, count in table:
        names = [re.findall(r"(\w+)\s*(?:\[\])?\s*$", p.strip())[0] for p in params.split(",")]
        body = "".join(f"    (void){n};\n" for n in names)
        ok = f"    if ({count} == 0) return {fmi}OK;\n" if count else ""
        out.append(f"{fmi}Status {name}({params})\n{{\n{body}{ok}    return {fmi}Error;\n}}\n")
    return "\n" + "\n".join(out)


def wrapper_source(fmi: int, *, token: str, Ts: str, delay: int, w_quantum: str,
                   T_quantum: str) -> str:
    """``pwlcomp_fmu.c`` for FMI ``fmi`` (2 or 3), around the exported controller.

    Parameters
    ----------
    fmi : {2, 3}
        The FMI version.
    token : str
        The GUID (FMI 2) or instantiation token (FMI 3) the importer must pass.
    Ts : str
        The sample time as an exact C literal (double).
    delay : int
        Samples of computation delay, ``>= 1`` (the FMU's output buffer holds
        ``delay - 1`` commands).
    w_quantum, T_quantum : str
        The measurement quanta as C literals (``0.0``: none).

    Returns
    -------
    str
        The C source (it includes ``fmi2Functions.h`` or ``fmi3Functions.h``
        and ``pwlcomp_controller.h``).
    """
    head = {2: "fmi2CallbackLogger logger;\n    fmi2ComponentEnvironment env;",
            3: "fmi3LogMessageCallback logger;\n    fmi3InstanceEnvironment env;"}[fmi]
    common = _COMMON.format(fmi_header=f"fmi{fmi}Functions.h", token=token, Ts=Ts, delay=delay,
                            w_quantum=w_quantum, T_quantum=T_quantum)
    common = common.replace("INSTANCE_HEAD", head)
    if fmi == 2:
        return (f"/* pwlcomp controller FMU, FMI 2.0 Co-Simulation (generated). */\n{common}"
                + fmi2_c.FUNCTIONS.format() + _stubs(fmi2_c.STUBS, "fmi2"))
    return (f"/* pwlcomp controller FMU, FMI 3.0 Co-Simulation (generated). */\n{common}"
            + fmi3_c.FUNCTIONS.format() + fmi3_c.NOT_INSTANTIATED + _stubs(fmi3_c.STUBS, "fmi3"))
