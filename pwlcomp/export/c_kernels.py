"""The C text of every kernel the exported controller is built from, and its float32 form.

Each function below is the C transcription of one Python kernel, operation for
operation and in the same order (the name in its comment is the kernel it
mirrors): ``blocks.pi.pi_output``, ``blocks.filter.filter_output``/``filter_update``,
``compensators.nn.nn_derivatives_into``/``nn_update_into`` (and a lean form
without the hidden layer for ``use_nn=False``),
``nonlinearity.kernels.pwl_map``/``inverse_map``/``backlash_inverse``,
``compensators.torque_loop.torque_loop_update``,
``compensators.adaptive_inverse.adaptive_update_into`` with the kernels they
call, and the torque observer ``blocks.observer.observer_step``. Python's
``min(a, b)``/``max(a, b)`` (numba's too) return ``b`` only when
``b < a``/``b > a``: ``MINMAX`` does the same.

The text is written in ``double``; :func:`to_float32` turns it into the
single-precision build: ``float`` for ``double``, ``tanhf``/``sqrtf``/
``fabsf``/``expf`` for the double functions, ``HUGE_VALF`` and an ``f``
suffix on every decimal literal. (The parameters are not in this text: they
are written by :func:`literal`, already rounded to the build's precision.)
"""

from __future__ import annotations

import math
import re

import numpy as np

__all__ = ["literal", "array", "to_float32", "SIGN", "MINMAX", "PI", "FILTER", "NN", "NN_LEAN",
           "PWL_MAP", "INVERSE_STATIC", "INVERSE_PLAY", "OBSERVER", "TORQUE_LOOP", "ADAPTIVE",
           "STEP",
           "PRECISIONS"]

#: the precisions of the exported C: its floating type
PRECISIONS = {"double": "double", "float32": "float"}


def literal(x: float, precision: str = "double", name: str = "a parameter") -> str:
    """An exact C99 literal of ``x`` in ``precision`` (hexadecimal; ``HUGE_VAL`` for inf).

    For ``"float32"`` the value is first rounded to the nearest float (as
    ``numpy.float32`` does), and written with an ``f`` suffix.

    Parameters
    ----------
    x : float
        The value.
    precision : {'double', 'float32'}
        The build's precision.
    name : str
        What ``x`` is, for the messages.

    Returns
    -------
    str
        The literal (negative values in parentheses).

    Raises
    ------
    ValueError
        If ``x`` is NaN, or finite but outside float32's range (it would
        round to an infinity or to zero) in a float32 build.

    Examples
    --------
    >>> literal(0.1), literal(0.1, "float32"), literal(-2.0, "float32")
    ('0x1.999999999999ap-4', '0x1.99999ap-4f', '(-0x1p+1f)')
    """
    x = float(x)
    f32 = precision == "float32"
    if math.isnan(x):
        raise ValueError(f"cannot export {name}: it is NaN")
    if math.isinf(x):
        big = "HUGE_VALF" if f32 else "HUGE_VAL"
        return big if x > 0 else f"(-{big})"
    if f32:
        v = float(np.float32(x))
        if math.isinf(v) or (v == 0.0 and x != 0.0):
            raise ValueError(f"cannot export {name} = {x!r} in float32: it is outside "
                             "float32's range (use precision='double')")
        x = v
    suffix = "f" if f32 else ""
    if x == 0.0:
        return f"(-0.0{suffix})" if math.copysign(1.0, x) < 0 else f"0.0{suffix}"
    text = x.hex()
    if f32:  # a float's 24 bits: the trailing zeros of the double's 13 hex digits go
        mantissa, exponent = text.split("p")
        text = mantissa.rstrip("0").rstrip(".") + "p" + exponent
    text += suffix
    return f"({text})" if x < 0 else text


def array(name: str, values, precision: str = "double") -> str:
    """``static const double name[n] = {...};`` of exact literals (``[1]`` when empty).

    Parameters
    ----------
    name : str
        The C name.
    values : array_like
        The values (flattened).
    precision : {'double', 'float32'}
        The build's precision.

    Returns
    -------
    str
        One C declaration.

    Examples
    --------
    >>> array("K", [0.5, -1.0])
    'static const double K[2] = {\\n    0x1.0000000000000p-1, (-0x1.0000000000000p+0)\\n};'
    """
    ctype = PRECISIONS[precision]
    values = list(np.asarray(values, dtype=float).reshape(-1))
    if not values:
        return f"static const {ctype} {name}[1] = {{{literal(0.0, precision)}}}; /* unused */"
    body = ",\n    ".join(", ".join(literal(v, precision, f"{name}[{i + j}]")
                                    for j, v in enumerate(values[i:i + 4]))
                          for i in range(0, len(values), 4))
    return f"static const {ctype} {name}[{len(values)}] = {{\n    {body}\n}};"


_DECIMAL = re.compile(r"(?<![\w.])(\d+\.\d*)(?![\w.])")
_FUNCTIONS = re.compile(r"\b(tanh|sqrt|fabs|exp)\(")


def to_float32(text: str) -> str:
    """The float32 form of kernel text written in ``double`` (module docstring).

    Parameters
    ----------
    text : str
        C text without parameter literals (those come from :func:`literal`).

    Returns
    -------
    str

    Examples
    --------
    >>> to_float32("static double f(double x) { return tanh(x) + 1.0 + fabs(HUGE_VAL); }")
    'static float f(float x) { return tanhf(x) + 1.0f + fabsf(HUGE_VALF); }'
    """
    text = re.sub(r"\bdouble\b", "float", text)
    text = _FUNCTIONS.sub(lambda m: f"{m.group(1)}f(", text)
    text = re.sub(r"\bHUGE_VAL\b", "HUGE_VALF", text)
    return _DECIMAL.sub(lambda m: m.group(1) + "f", text)


SIGN = """
static double sign(double x)
{
    if (x > 0.0) return 1.0;
    if (x < 0.0) return -1.0;
    return 0.0;
}
"""

MINMAX = """
/* Python's max(a, b) and min(a, b): b only if b > a (b < a) */
static double py_max(double a, double b)
{
    return b > a ? b : a;
}

static double py_min(double a, double b)
{
    return b < a ? b : a;
}

static double clip(double x, double lo, double hi)
{
    return py_min(py_max(x, lo), hi);
}
"""

PI = """
/* blocks.pi.pi_output: T_des = Kp e + Ki xi + robust_gain sgn(e) */
static double pi_output(double xi, double e)
{
    double out = KP * e + KI * xi;
    if (ROBUST_GAIN > 0.0) {
        if (PI_DELTA > 0.0) {
            out += ROBUST_GAIN * tanh(e / PI_DELTA);
        } else {
            out += ROBUST_GAIN * sign(e);
        }
    }
    return out;
}
"""

FILTER = """
/* blocks.filter.filter_output and filter_update (forward Euler of z' = T_des - pole z) */
static double filter_output(double z, double T_des)
{
    return FGAIN * (T_des - POLE * z);
}

static double filter_update(double z, double T_des)
{
    return z + TS * (T_des - POLE * z);
}
"""

_NN_UPDATE = """
/* compensators.nn.nn_update_into: one step of the compensator state (euler, or capped) */
static double nn_update_into(double *xn, const double *xc, double e, double w_d,
                             double T_des, double dT_des, double T, double *scratch)
{
    int i;
    nn_derivatives_into(scratch, xc, e, w_d, T_des, dT_des, T);
    for (i = 0; i < NN_SIZE; i++) xn[i] = xc[i] + TS * scratch[i];
    if (CAP > 0.0) {
        double T_c = T_des, Tt;
        if (T_c < G_T_LO) T_c = G_T_LO;
        if (T_c > G_T_HI) T_c = G_T_HI;
        Tt = T_c - T;
        if (Tt != 0.0) {
            double phi = scratch[0], stiff, g, h = TS;
            nn_derivatives_into(scratch, xc, e, w_d, T_des, dT_des, T_c);
            stiff = phi - scratch[0];
            g = stiff / Tt;
            if (g * TS > CAP) h = CAP / g;
            xn[0] = xc[0] + TS * scratch[0] + h * stiff;
        }
    }
    return xn[0];
}
"""

_SMOOTH_SIGN = """
/* compensators.nn.smooth_sign */
static double smooth_sign(double x, double delta)
{
    if (delta > 0.0) return tanh(x / delta);
    return sign(x);
}
"""

NN = _SMOOTH_SIGN + """
/* compensators.nn.nn_derivatives_into: d/dt [u_hat, V, W] (Eqs. 24, 27, 32, 33) */
static void nn_derivatives_into(double *out, const double *xc, double e, double w_d,
                                double T_des, double dT_des, double T)
{
    const int L = NN_L, nV = N_XNN * NN_L, w0 = 1 + N_XNN * NN_L;
    double Tt, ss = 0.0, Zn, aT, nn_out, xnn[N_XNN], v2 = 0.0;
    int i, j;
    double c = T_des;
    if (c < G_T_LO) c = G_T_LO;  /* max(T_des, T_lo) */
    if (c > G_T_HI) c = G_T_HI;  /* min(., T_hi) */
    Tt = c - T;
    for (i = 1; i < 2 + nV + L; i++) ss += xc[i] * xc[i];
    Zn = sqrt(ss);
    xnn[0] = 1.0; xnn[1] = e; xnn[2] = w_d; xnn[3] = Tt; xnn[4] = T; xnn[5] = Zn;
    aT = fabs(Tt);
    nn_out = xc[w0];
    for (j = 0; j < L; j++) {
        double a = 0.0, h;
        for (i = 0; i < N_XNN; i++) a += xnn[i] * xc[1 + i * L + j];
        h = tanh(a);
        nn_out += xc[w0 + 1 + j] * h;
        if (G_USE_NN) {
            for (i = 0; i < N_XNN; i++) {
                int v = 1 + i * L + j;
                out[v] = -G_Q * aT * xnn[i] * h - G_K * G_Q * aT * xc[v];
            }
            out[w0 + 1 + j] = -G_S * h * Tt - G_K * G_S * aT * xc[w0 + 1 + j];
        }
    }
    if (G_USE_NN) {
        out[w0] = -G_S * Tt - G_K * G_S * aT * xc[w0];
    } else {
        for (i = 1; i < 2 + nV + L; i++) out[i] = 0.0;
        nn_out = 0.0;
    }
    if (G_USE_ROBUST) {
        double s = smooth_sign(Tt, G_DELTA), ae = fabs(e), Zb = Zn + G_ZM;
        v2 = (-G_KZ1 * Zb * (Tt + ae * s) - G_KZ2 * ae * s - G_KZ3 * Zb * Zb * s);
    }
    out[0] = G_KB * Tt + dT_des - nn_out - v2;
}
""" + _NN_UPDATE

#: use_nn=False: the hidden layer is not computed (the Python kernel skips it too: its
#: nn_out is 0, and x - 0.0 == x bit for bit)
NN_LEAN = _SMOOTH_SIGN + """
/* compensators.nn.nn_derivatives_into with use_nn off: frozen weights, no network term
   (no hidden layer, as in the Python kernel) */
static void nn_derivatives_into(double *out, const double *xc, double e, double w_d,
                                double T_des, double dT_des, double T)
{
    double Tt, ss = 0.0, Zn, v2 = 0.0;
    int i;
    double c = T_des;
    (void)w_d;
    if (c < G_T_LO) c = G_T_LO;  /* max(T_des, T_lo) */
    if (c > G_T_HI) c = G_T_HI;  /* min(., T_hi) */
    Tt = c - T;
    for (i = 1; i < NN_SIZE; i++) ss += xc[i] * xc[i];
    Zn = sqrt(ss);
    for (i = 1; i < NN_SIZE; i++) out[i] = 0.0;
    if (G_USE_ROBUST) {
        double s = smooth_sign(Tt, G_DELTA), ae = fabs(e), Zb = Zn + G_ZM;
        v2 = (-G_KZ1 * Zb * (Tt + ae * s) - G_KZ2 * ae * s - G_KZ3 * Zb * Zb * s);
    }
    out[0] = G_KB * Tt + dT_des - v2;
}
""" + _NN_UPDATE

PWL_MAP = """
/* nonlinearity.kernels.pwl_map (searchsorted side='right') */
static double pwl_map(double u, const double *knots, const double *values,
                      const double *slopes, int K)
{
    int j = 0, a;
    if (K == 0) return slopes[0] * u;
    while (j < K && knots[j] <= u) j++;
    a = j - 1 > 0 ? j - 1 : 0;
    return values[a] + slopes[j] * (u - knots[a]);
}
"""

INVERSE_STATIC = """
/* nonlinearity.kernels.inverse_map */
static double inverse_output(double T_des, double rate)
{
    (void)rate;
    return pwl_map(T_des, INV_KNOTS, INV_VALUES, INV_SLOPES, INV_K)
        + INV_PARAMS[1] * (double)(T_des > 0.0) + INV_PARAMS[0] * (double)(T_des < 0.0);
}
"""

INVERSE_PLAY = """
/* nonlinearity.kernels.backlash_inverse: T_des/slope + half_width sgn(rate) */
static double inverse_output(double T_des, double rate)
{
    double s;
    if (INV_PARAMS[2] > 0.0) s = tanh(rate / INV_PARAMS[2]);
    else s = sign(rate);
    return T_des / INV_PARAMS[1] + INV_PARAMS[0] * s;
}
"""

OBSERVER = """
/* blocks.observer.observer_step: the torque from the measured speed (the model plant's
   ZOH step inverted), low-passed; it replaces the measured T (no torque sensor) */
static double observer_step(double w, double w_prev, double T_prev)
{
    double raw = OBS_GAIN * (w - OBS_A * w_prev);
    return OBS_C * T_prev + (1.0 - OBS_C) * raw;
}
"""

TORQUE_LOOP = """
/* compensators.torque_loop.torque_loop_update: u + Ts torque_loop_rate(...) */
static double torque_loop_update(double u, double T_des, double dT_des, double T)
{
    double T_c = T_des;
    if (T_c < CP_T_LO) T_c = CP_T_LO;  /* max(T_des, T_lo) */
    if (T_c > CP_T_HI) T_c = CP_T_HI;  /* min(., T_hi) */
    return u + TS * (K_T * (T_c - T) + (INV_SCALE * dT_des) / M0);
}
"""

ADAPTIVE = MINMAX + """
/* adaptive_regressor: phi_j(u) = clip(u, a_j, b_j) - clip(0, a_j, b_j) */
static void adaptive_regressor(double u, double *out)
{
    int j;
    for (j = 0; j < ADA_N; j++) {
        out[j] = clip(u, ADA_LO[j], ADA_HI[j]) - clip(0.0, ADA_LO[j], ADA_HI[j]);
    }
}

/* adaptive_rates_into: d/dt [theta, P], least squares with projection */
static void adaptive_rates_into(double *out, const double *state, double u, double T)
{
    double phi[ADA_N], Pphi[ADA_N], pred = 0.0, norm = 1.0, eps;
    int i, j, active = 0;
    adaptive_regressor(u, phi);
    for (i = 0; i < ADA_N; i++) {
        Pphi[i] = 0.0;
        for (j = 0; j < ADA_N; j++) Pphi[i] += state[ADA_N + i * ADA_N + j] * phi[j];
    }
    for (j = 0; j < ADA_N; j++) {
        pred += state[j] * phi[j];
        norm += phi[j] * Pphi[j];
    }
    eps = T - pred;
    for (i = 0; i < ADA_N; i++) out[i] = GAMMA * Pphi[i] * eps / norm;
    for (j = 0; j < ADA_N; j++) {
        if ((state[j] <= M_LO && out[j] < 0.0) || (state[j] >= M_HI && out[j] > 0.0)) {
            double c;
            active = 1;
            c = out[j] / state[ADA_N + j * ADA_N + j];
            for (i = 0; i < ADA_N; i++) out[i] -= state[ADA_N + i * ADA_N + j] * c;
        }
    }
    for (i = 0; i < ADA_N; i++) {
        for (j = 0; j < ADA_N; j++) {
            out[ADA_N + i * ADA_N + j] = active ? 0.0 : -GAMMA * Pphi[i] * Pphi[j] / norm;
        }
    }
}

/* adaptive_map_values: the estimated map at the knots, from P(0) = 0 */
static void adaptive_map_values(const double *theta, double *out)
{
    int i;
    for (i = ADA_J0; i < ADA_K; i++) {
        out[i] = i == ADA_J0 ? theta[ADA_J0] * ADA_KNOTS[i]
            : out[i - 1] + theta[i] * (ADA_KNOTS[i] - ADA_KNOTS[i - 1]);
    }
    for (i = ADA_J0 - 1; i >= 0; i--) {
        out[i] = i == ADA_J0 - 1 ? theta[ADA_J0] * ADA_KNOTS[i]
            : out[i + 1] - theta[i + 1] * (ADA_KNOTS[i + 1] - ADA_KNOTS[i]);
    }
}

/* adaptive_inverse_output: the inverse of the estimated map, slopes clipped */
static double adaptive_inverse_output(double T_c, const double *theta)
{
    double tc[ADA_N], inv[ADA_N], values[ADA_KV];
    int j;
    for (j = 0; j < ADA_N; j++) {
        tc[j] = clip(theta[j], M_LO, M_HI);
        inv[j] = 1.0 / tc[j];
    }
    adaptive_map_values(tc, values);
    return pwl_map(T_c, values, ADA_KNOTS, inv, ADA_K);
}

/* compensators.adaptive_inverse.adaptive_update_into: one Euler step, the history */
static double adaptive_update_into(double *xn, const double *xc, double T_des, double T,
                                   double *scratch)
{
    int i;
    double u;
    adaptive_rates_into(scratch, xc, xc[ADA_M + ADA_NHIST - 1], T);
    for (i = 0; i < ADA_M; i++) xn[i] = xc[i] + TS * scratch[i];
    u = adaptive_inverse_output(clip(T_des, CP_T_LO, CP_T_HI), xn);
    for (i = ADA_NHIST - 1; i > 0; i--) xn[ADA_M + i] = xc[ADA_M + i - 1];
    xn[ADA_M] = u;
    return u;
}
"""

#: the state and the step (str.format: x0, body, z_doc, comp_doc)
STEP = """
typedef struct {{
    double x[NX];    /* the controller state: xi{z_doc}{comp_doc} */
    double xn[NX];   /* the next state (work space) */
    double scratch[NX];
}} pwlcomp_state;

static const double X0[NX] = {{
    {x0}
}};

size_t pwlcomp_state_size(void)
{{
    return sizeof(pwlcomp_state);
}}

void pwlcomp_init(void *state)
{{
    pwlcomp_state *s = (pwlcomp_state *)state;
    int i;
    for (i = 0; i < NX; i++) {{
        s->x[i] = X0[i];
        s->xn[i] = 0.0;
        s->scratch[i] = 0.0;
    }}
}}

/* loops.discrete.controller_step */
double pwlcomp_step(void *state, double w_d, double w, double T)
{{
    pwlcomp_state *s = (pwlcomp_state *)state;
    const double e = w_d - w;
    const double T_des = pi_output(s->x[0], e);
    double u, dT_des = 0.0;
    int i;
    (void)T;
    s->xn[0] = s->x[0] + TS * e;
{body}
    for (i = 0; i < NX; i++) s->x[i] = s->xn[i];
    return u;
}}
"""
