"""The digital controller and the sampled plant: one step each, as kernels.

Everything the sampled-data loop computes between two samples lives here, as
jitable kernels (:mod:`pwlcomp._jit`) built from the continuous ones — the
discrete blocks of :func:`pwlcomp.sampled.sampled_loop` call them from Python,
the fused sampled loop compiles them in, and the exported C
(:mod:`pwlcomp.export_c`) is tested bit for bit against :func:`controller_step`.

The controller at sample ``k`` (inputs ``w_d``, the measured ``w`` and the
measured ``T``, the actuator output held over the previous interval):

1. ``e = w_d - w``, ``T_des = pi_output(xi, e)`` (Eq. 10), ``xi+ = xi + Ts e``;
2. the derivative filter: ``dT_des = filter_output(z, T_des)``,
   ``z+ = z + Ts filter_rate(z, T_des)``;
3. mode ``"nn"``: the compensator state moves one step along
   :func:`~pwlcomp.compensator.nn_derivatives` (Eqs. 27, 32, 33) and the
   command is the *updated* ``u_hat`` (returning the old one would add a
   second sample of delay to the inner torque loop); mode ``"inverse"``: the
   fixed inverse of ``T_des``; modes ``"linear"``/``"pwl"``: ``u = T_des``.

Discretisations (``SamplingParams.method``):

``"euler"``
    Forward Euler for every state. It assumes nothing about the actuator,
    and is stable only while the inner torque loop's gain per sample stays
    small: near ``T̃ = 0`` the ``u_hat`` update is ``-g T̃ Ts`` with
    ``g ≈ K_b + K_Z1 Z_b + K_Z3 Z_b² / δ`` (``Z_b = ‖Ẑ‖ + Z_M``), and with a
    one-sample delay the loop ``z² - z + g m Ts`` needs ``g m Ts < 1`` for an
    actuator slope ``m`` (:func:`pwlcomp.design.critical_gain`). With the
    paper's ``δ = 0.01`` that fails beyond ``Ts ≈ 0.1 ms``;
    :func:`pwlcomp.design.design_for_sampling` chooses ``δ`` from ``Ts``.
``"capped"``
    Forward Euler, except that the part of the ``u_hat`` update driven by
    ``T̃`` (the difference between ``φ̂`` and ``φ̂`` at ``T̃ = 0``, whose
    secant gain is ``g_s``) is taken with the step ``min(Ts, cap / g_s)``:
    its gain per sample never exceeds ``cap``. It assumes an upper bound
    ``m_max`` on the actuator's slope (the config's actuator model) and uses
    ``cap = CAP_MARGIN · critical_gain(delay) / m_max``; it keeps the paper's
    ``δ``. It costs a second evaluation of ``nn_derivatives`` per sample.

The plant between samples (``T`` and ``T_d`` held over the interval, see
:func:`plant_step`): exact for ``M ẇ + (B + F_v) w = T - T_d`` (zero-order
hold), classical RK4 sub-steps when there is Coulomb friction. The actuator
output is constant over an interval for a held ``u``, the backlash too
(:func:`~pwlcomp.actuator_kernels.actuator_sample`).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from ._jit import jitable
from .actuator_kernels import inverse_output
from .blocks import filter_output, filter_rate, inverse_rate_scale, pi_output, plant_accel
from .compensator import G, nn_derivatives_into, nn_gains, nn_initial_state, nn_state_names
from .nonlinearity import check_inverse_kernel

__all__ = [
    "CP",
    "LAYOUT",
    "CAP_MARGIN",
    "LINEAR",
    "PWL",
    "INVERSE",
    "NN",
    "MODE_CODE",
    "quantize",
    "pi_update",
    "filter_update",
    "nn_update_into",
    "controller_step",
    "plant_step",
    "plant_substeps",
    "controller_arrays",
    "critical_gain",
    "capped_gain",
]

LINEAR, PWL, INVERSE, NN = 0, 1, 2, 3
#: the mode codes of the compiled code
MODE_CODE = {"linear": LINEAR, "pwl": PWL, "inverse": INVERSE, "nn": NN}
#: the capped method's margin: the cap is this share of the delayed loop's
#: critical gain per sample (0.7: damping ratio 0.19 at the steepest slope with
#: one sample of delay; 0.5-0.6 left the 1 ms sine above 1 %, 0.9 broke the dead
#: zone; measured on the paper's, the six-segment and a dead-zone loop)
CAP_MARGIN = 0.7

#: the float64 parameters of :func:`controller_step`, by name
CP = IntEnum("CP", ["Ts", "Kp", "Ki", "robust_gain", "pi_delta", "pole", "gain", "cap",
                    "inv_scale"], start=0)
#: the int64 layout of :func:`controller_step`, by name (indices into the state; -1: absent)
LAYOUT = IntEnum("LAYOUT", ["mode", "z", "nn", "L", "inv_kind"], start=0)


def critical_gain(delay: int) -> float:
    """The largest stable gain per sample ``a*`` of the delayed inner torque loop.

    Forward Euler of ``u̇_hat = -g T̃`` with ``T̃ = T_des - m u_applied``, the
    updated ``u_hat`` as the command and ``delay`` samples before it acts gives
    the characteristic polynomial ``z^(d+1) - z^d + a`` with ``a = g m Ts``.
    A root reaches the unit circle where ``a = z^d (1 - z)`` is real and
    positive: at ``z = exp(jπ/(2d+1))``, so the loop is stable for
    ``0 < a < a* = 2 sin(π / (2 (2d + 1)))``: 2 without delay, 1 with one
    sample, 0.618 with two.

    Parameters
    ----------
    delay : int
        Samples of delay, ``>= 0``.

    Returns
    -------
    float

    Examples
    --------
    >>> [round(critical_gain(d), 4) for d in (0, 1, 2)]
    [2.0, 1.0, 0.618]
    """
    return 2.0 * math.sin(math.pi / (2.0 * (2 * int(delay) + 1)))


def capped_gain(actuator, delay: int) -> float:
    """The capped method's largest gain per sample ``cap`` (in 1/slope units).

    ``CAP_MARGIN · critical_gain(delay) / m_max`` with ``m_max`` the
    actuator model's steepest segment slope.

    Parameters
    ----------
    actuator : Nonlinearity
        The controller's model of the actuator.
    delay : int
        Samples of computation delay.

    Returns
    -------
    float
    """
    m_max = max(actuator.segment_slopes())
    if not m_max > 0:
        raise ValueError(f"the 'capped' method needs an actuator with a positive slope, got "
                         f"{actuator!r}")
    return CAP_MARGIN * critical_gain(delay) / m_max


@jitable
def quantize(v, q):
    """``q floor(v/q + 1/2)``: the nearest multiple of ``q`` (ties up); ``v`` for ``q = 0``."""
    if q > 0.0:
        return q * np.floor(v / q + 0.5)
    return v


@jitable
def pi_update(xi, e, Ts):
    """The PI integrator's step: forward Euler of ``xi' = e``."""
    return xi + Ts * e


@jitable
def filter_update(z, T_des, pole, Ts):
    """The derivative filter's step: forward Euler of ``z' = T_des - pole z``."""
    return z + Ts * filter_rate(z, T_des, pole)


@jitable
def nn_update_into(xn, xc, e, w_d, T_des, dT_des, T, L, gains, Ts, cap, scratch):
    """One step of the compensator state ``xc`` into ``xn``; returns ``u = xn[0]``.

    ``cap = 0`` is forward Euler; ``cap > 0`` caps the gain per sample of the
    ``T̃``-driven part of the ``u_hat`` update (module docstring). ``scratch``
    is a work array of ``xc``'s length (its content is overwritten).
    """
    nn_derivatives_into(scratch, xc, e, w_d, T_des, dT_des, T, L, gains)
    for i in range(xc.shape[0]):
        xn[i] = xc[i] + Ts * scratch[i]
    if cap > 0.0:
        T_c = min(max(T_des, gains[G.T_lo]), gains[G.T_hi])  # the demand nn_derivatives sees
        Tt = T_c - T
        if Tt != 0.0:
            phi = scratch[0]
            nn_derivatives_into(scratch, xc, e, w_d, T_des, dT_des, T_c, L, gains)
            stiff = phi - scratch[0]                     # the T̃-driven part of φ̂
            g = stiff / Tt                               # its secant gain
            h = Ts
            if g * Ts > cap:
                h = cap / g
            xn[0] = xc[0] + Ts * scratch[0] + h * stiff
    return xn[0]


@jitable
def controller_step(x, xn, w_d, w, T, cp, layout, gains, inv_knots, inv_values, inv_slopes,
                    inv_params, scratch):
    """One sample of the digital controller: the new state into ``xn``; ``(u, T_des)``.

    Parameters
    ----------
    x, xn : ndarray
        The controller state ``[xi, (z), (u_hat, V, W)]`` now, and the array
        the next one is written into.
    w_d, w, T : float
        The reference, the measured velocity and the measured actuator output
        (held over the previous interval).
    cp : ndarray
        Float parameters by :data:`CP`.
    layout : ndarray
        Int layout by :data:`LAYOUT`.
    gains : ndarray
        :func:`pwlcomp.compensator.nn_gains`.
    inv_knots, inv_values, inv_slopes, inv_params : ndarray
        The fixed inverse's :class:`~pwlcomp.actuator_kernels.InverseKernel`
        (mode inverse).
    scratch : ndarray
        Work array, at least the compensator state's length.

    Returns
    -------
    (float, float)
        The command ``u_k`` and ``T_des``.
    """
    Ts = cp[CP.Ts]
    e = w_d - w
    T_des = pi_output(x[0], e, cp[CP.Kp], cp[CP.Ki], cp[CP.robust_gain], cp[CP.pi_delta])
    xn[0] = pi_update(x[0], e, Ts)
    iz = layout[LAYOUT.z]
    dT_des = 0.0
    if iz >= 0:
        dT_des = filter_output(x[iz], T_des, cp[CP.pole], cp[CP.gain])
        xn[iz] = filter_update(x[iz], T_des, cp[CP.pole], Ts)
    mode = layout[LAYOUT.mode]
    if mode == NN:
        a = layout[LAYOUT.nn]
        u = nn_update_into(xn[a:], x[a:], e, w_d, T_des, dT_des, T, layout[LAYOUT.L], gains,
                           Ts, cp[CP.cap], scratch)
    elif mode == INVERSE:
        u = inverse_output(layout[LAYOUT.inv_kind], T_des, cp[CP.inv_scale] * dT_des,
                           inv_knots, inv_values, inv_slopes, inv_params)
    else:
        u = T_des
    return u, T_des


@jitable
def plant_substeps(Ts, M, B, fc, fv, vs):
    """RK4 sub-steps per sample for Coulomb friction (0: the exact step applies).

    Enough that each sub-step spans at most 1 % of the plant's fastest time
    constant ``M / (B + F_v + F_c / v_s)`` (the friction's slope at ``w = 0``
    is its steepest): one sample's error is then below 1e-10 even where the
    smooth Coulomb term bends hardest (5 % left 9e-9, tested).
    """
    if fc == 0.0:
        return 0
    rate = (B + fv + fc / vs) / M
    return max(1, int(math.ceil(Ts * rate / 0.01)))


@jitable
def plant_step(w, T, T_d, M, B, fc, fv, vs, Ts, n_sub):
    """``w`` one sample later, ``T`` and ``T_d`` held over the interval.

    ``n_sub == 0`` (no Coulomb friction): the exact zero-order-hold step of
    ``M ẇ + (B + F_v) w = T - T_d``, ``w+ = a w + (1 - a)(T - T_d)/(B + F_v)``
    with ``a = exp(-(B + F_v) Ts / M)`` (``w + Ts (T - T_d)/M`` without
    damping). Otherwise ``n_sub`` classical RK4 steps of
    :func:`~pwlcomp.blocks.plant_accel`.
    """
    if n_sub == 0:
        Bv = B + fv
        if Bv > 0.0:
            a = math.exp(-Bv * Ts / M)
            return a * w + (1.0 - a) * (T - T_d) / Bv
        return w + Ts * (T - T_d) / M
    h = Ts / n_sub
    for _ in range(n_sub):
        k1 = plant_accel(w, T, T_d, M, B, fc, fv, vs)
        k2 = plant_accel(w + 0.5 * h * k1, T, T_d, M, B, fc, fv, vs)
        k3 = plant_accel(w + 0.5 * h * k2, T, T_d, M, B, fc, fv, vs)
        k4 = plant_accel(w + h * k3, T, T_d, M, B, fc, fv, vs)
        w = w + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return w


def controller_arrays(cfg, mode: str):
    """``(cp, layout, gains, inverse kernel, x0, names)`` of the digital controller.

    The parameters of :func:`controller_step` for ``cfg`` (with ``sampling``
    set) in ``mode``, its initial state and the names of its states
    (``xi``, ``z`` when the filter is in the loop, then the compensator's).

    Parameters
    ----------
    cfg : PaperConfig
        With ``sampling`` set.
    mode : str
        One of :data:`pwlcomp.MODES`.

    Returns
    -------
    tuple
    """
    s, pi, fl, comp = cfg.sampling, cfg.pi, cfg.filter, cfg.compensator
    filtered = mode == "nn" or (mode == "inverse" and cfg.actuator.inverse_needs_rate)
    names = ["xi"] + (["z"] if filtered else [])
    x0 = [0.0] * len(names)
    if mode == "nn":
        nn0 = nn_initial_state(comp)
        layout_nn = len(names)
        names += nn_state_names(comp.hidden)
        x0 += list(nn0)
    else:
        layout_nn = -1
    inv = check_inverse_kernel(cfg.actuator) if mode == "inverse" else None
    cap = capped_gain(cfg.actuator, s.delay) if s.method == "capped" else 0.0
    cp = np.empty(len(CP))
    for name, v in {"Ts": s.Ts, "Kp": pi.Kp, "Ki": pi.Ki, "robust_gain": pi.robust_gain,
                    "pi_delta": pi.delta, "pole": fl.pole, "gain": fl.gain, "cap": cap,
                    "inv_scale": inverse_rate_scale(fl)}.items():
        cp[CP[name]] = v
    layout = np.array([0] * len(LAYOUT), dtype=np.int64)
    layout[LAYOUT.mode] = MODE_CODE[mode]
    layout[LAYOUT.z] = 1 if filtered else -1
    layout[LAYOUT.nn] = layout_nn
    layout[LAYOUT.L] = comp.hidden
    layout[LAYOUT.inv_kind] = 0 if inv is None else inv.kind
    gains = nn_gains(comp, T_range=cfg.actuator.output_range)
    if inv is None:
        inv = (0, np.zeros(0), np.zeros(0), np.ones(1), np.zeros(2))
    return cp, layout, gains, tuple(inv[1:]), np.array(x0, dtype=float), names
