"""The digital controller and the sampled plant: one step each, as kernels.

Everything the sampled-data loop computes between two samples lives here, as
jitable kernels (:mod:`pwlcomp._jit`) built from the continuous ones — the
discrete blocks of :func:`pwlcomp.loops.sampled.sampled_loop` call them from Python,
the fused sampled loop compiles them in, and the exported C
(:mod:`pwlcomp.export_c`) is tested bit for bit against :func:`controller_step`.

The controller at sample ``k`` (inputs ``w_d``, the measured ``w`` and the
measured ``T``, the actuator output held over the previous interval):

1. ``e = w_d - w``, ``T_des = pi_output(xi, e)`` (Eq. 10), ``xi+ = xi + Ts e``;
2. the derivative filter: ``dT_des = filter_output(z, T_des)``,
   ``z+ = z + Ts filter_rate(z, T_des)``;
3. mode ``"nn"``: the compensator state moves one step along
   :func:`~pwlcomp.compensators.nn.nn_derivatives` (Eqs. 27, 32, 33) and the
   command is the *updated* ``u_hat`` (returning the old one would add a
   second sample of delay to the inner torque loop); mode ``"inverse"``: the
   fixed inverse of ``T_des``; modes ``"linear"``/``"pwl"``: ``u = T_des``.

Discretisations (``SamplingParams.method``):

``"euler"``
    Forward Euler for every state. It assumes nothing about the actuator,
    and is stable only while the inner torque loop's gain per sample stays
    small: near ``T̃ = 0`` the ``u_hat`` update is ``g T̃ Ts`` with
    ``g ≈ K_b + K_Z1 Z_b + K_Z3 Z_b² / δ`` (``Z_b = ‖Ẑ‖ + Z_M``), and with a
    one-sample delay the loop ``z² - z + g m Ts`` needs ``g m Ts < 1`` for an
    actuator slope ``m`` (:func:`pwlcomp.compensators.inner_loop.critical_gain`). With the
    paper's ``δ = 0.01`` that fails beyond ``Ts ≈ 0.1 ms``;
    :func:`pwlcomp.compensators.design.design_for_sampling` chooses ``δ`` from ``Ts``.
``"capped"``
    Forward Euler, except that the part of the ``u_hat`` update driven by
    ``T̃`` (the difference between ``φ̂`` and ``φ̂`` at ``T̃ = 0``, whose
    secant gain is ``g_s``) is taken with the step ``min(Ts, cap / g_s)``:
    its gain per sample never exceeds ``cap``. It assumes an upper bound
    ``m_max`` on the actuator's slope (the config's actuator model) and uses
    ``cap = MARGIN · critical_gain(delay) / m_max``; it keeps the paper's
    ``δ``. It costs a second evaluation of ``nn_derivatives`` per sample.

The plant between samples (``T`` and ``T_d`` held over the interval, see
:func:`~pwlcomp.blocks.plant.plant_step`): exact for ``M ẇ + (B + F_v) w = T - T_d`` (zero-order
hold), classical RK4 sub-steps when there is Coulomb friction. The actuator
output is constant over an interval for a held ``u``, the backlash too
(:func:`~pwlcomp.nonlinearity.kernels.actuator_sample`).
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from .._jit import jitable
from ..blocks.filter import filter_output, filter_update, inverse_rate_scale
from ..blocks.pi import pi_output, pi_update
from ..compensators.adaptive_inverse import (
    adaptive_bounds,
    adaptive_initial_state,
    adaptive_inverse_output,
    adaptive_knots,
    adaptive_rate,
    adaptive_rates_into,
    adaptive_state_names,
)
from ..compensators.inner_loop import MARGIN, critical_gain
from ..compensators.nn import (
    G,
    nn_derivatives_into,
    nn_gains,
    nn_initial_state,
    nn_state_names,
)
from ..compensators.torque_loop import nominal_slope, torque_loop_gain, torque_loop_rate
from ..nonlinearity import check_inverse_kernel
from ..nonlinearity.kernels import inverse_output

__all__ = [
    "CP",
    "LAYOUT",
    "LINEAR",
    "PWL",
    "INVERSE",
    "NN",
    "MODE_CODE",
    "quantize",
    "nn_update_into",
    "controller_step",
    "controller_arrays",
    "capped_gain",
    "torque_loop_update",
    "adaptive_update_into",
]

LINEAR, PWL, INVERSE, NN, TORQUE_LOOP, ADAPTIVE = 0, 1, 2, 3, 4, 5
#: the mode codes of the compiled code
MODE_CODE = {"linear": LINEAR, "pwl": PWL, "inverse": INVERSE, "nn": NN,
             "torque_loop": TORQUE_LOOP, "adaptive_inverse": ADAPTIVE}

#: the float64 parameters of :func:`controller_step`, by name
CP = IntEnum("CP", ["Ts", "Kp", "Ki", "robust_gain", "pi_delta", "pole", "gain", "cap",
                    "inv_scale", "K_T", "m0", "gamma", "m_lo", "m_hi", "T_lo", "T_hi"], start=0)
#: the int64 layout of :func:`controller_step`, by name (indices into the state; -1: absent)
LAYOUT = IntEnum("LAYOUT", ["mode", "z", "nn", "L", "inv_kind", "rival", "n_theta", "n_hist"],
                 start=0)


def capped_gain(actuator, delay: int) -> float:
    """The capped method's largest gain per sample ``cap`` (in 1/slope units).

    ``MARGIN · critical_gain(delay) / m_max`` with ``m_max`` the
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

    Raises
    ------
    ValueError
        If the actuator's steepest segment slope is not ``> 0``.

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> round(capped_gain(PiecewiseLinear.from_paper(), delay=1), 12)   # 0.7 · 1 / 2
    0.35
    """
    m_max = max(actuator.segment_slopes())
    if not m_max > 0:
        raise ValueError(f"the 'capped' method needs an actuator with a positive slope, got "
                         f"{actuator!r}")
    return MARGIN * critical_gain(delay) / m_max


@jitable
def quantize(v, q):
    """``q floor(v/q + 1/2)``: the nearest multiple of ``q`` (ties up); ``v`` for ``q = 0``.

    Parameters
    ----------
    v : float
        The value (a measurement).
    q : float
        The quantum; ``q <= 0`` leaves ``v`` as it is.

    Returns
    -------
    float
        The quantised value (a ``numpy.float64`` when ``q > 0``, ``v`` itself
        otherwise).

    Examples
    --------
    >>> float(quantize(0.3, 0.25)), float(quantize(0.125, 0.25)), quantize(0.3, 0.0)
    (0.25, 0.25, 0.3)
    """
    if q > 0.0:
        return q * np.floor(v / q + 0.5)
    return v


@jitable
def nn_update_into(xn, xc, e, w_d, T_des, dT_des, T, L, gains, Ts, cap, scratch):
    """One step of the compensator state ``xc`` into ``xn``; returns ``u = xn[0]``.

    ``cap = 0`` is forward Euler; ``cap > 0`` caps the gain per sample of the
    ``T̃``-driven part of the ``u_hat`` update (module docstring). ``scratch``
    is a work array of ``xc``'s length (its content is overwritten).

    Every state moves one forward Euler step along
    :func:`~pwlcomp.compensators.nn.nn_derivatives_into`. With ``cap > 0`` and
    ``T̃ = T_c - T != 0`` (``T_c = clip(T_des, T_lo, T_hi)`` of ``gains``),
    the derivatives are evaluated a second time at ``T = T_c`` (``T̃ = 0``);
    the difference of the two ``u_hat`` rates, of secant gain
    ``g = difference / T̃``, is taken with the step ``min(Ts, cap / g)`` (for
    ``g > 0``), the rest of the ``u_hat`` rate with ``Ts``. ``V`` and ``W``
    keep their Euler step.

    Parameters
    ----------
    xn : numpy.ndarray
        Where the next compensator state is written, of ``xc``'s length (a
        different array from ``xc``).
    xc : numpy.ndarray
        The compensator state ``[u_hat, V, W]`` at this sample, of length
        :func:`~pwlcomp.compensators.nn.nn_state_size` ``(L)``.
    e, w_d, T_des, dT_des : float
        The error, the reference, the PI output and the derivative filter's
        output at this sample.
    T : float
        The measured actuator output (held over the previous interval).
    L : int
        Number of hidden nodes.
    gains : numpy.ndarray
        From :func:`~pwlcomp.compensators.nn.nn_gains` (read by
        :data:`~pwlcomp.compensators.nn.G`).
    Ts : float
        Sample time (s).
    cap : float
        The capped method's largest gain per sample (:func:`capped_gain`);
        0 for forward Euler.
    scratch : numpy.ndarray
        Work array of ``xc``'s length; overwritten.

    Returns
    -------
    float
        ``xn[0]``: the updated ``u_hat``, the command.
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
def torque_loop_update(u, T_des, dT_des, T, cp):
    """The torque loop's step: forward Euler of its rate.

    The rate is :func:`pwlcomp.compensators.torque_loop.torque_loop_rate`.

    Parameters
    ----------
    u : float
        The torque loop's state, its command, at this sample.
    T_des : float
        The PI output at this sample.
    dT_des : float
        The derivative filter's output; rescaled by ``cp[CP.inv_scale]``
        (``pole / gain``) to ``dT_des/dt``.
    T : float
        The measured actuator output (held over the previous interval).
    cp : numpy.ndarray
        The float parameters by :data:`CP` (``Ts``, ``inv_scale``, ``K_T``,
        ``m0``, ``T_lo``, ``T_hi`` are read).

    Returns
    -------
    float
        The command ``u`` at the next sample.
    """
    return u + cp[CP.Ts] * torque_loop_rate(T_des, cp[CP.inv_scale] * dT_des, T, cp[CP.K_T],
                                            cp[CP.m0], cp[CP.T_lo], cp[CP.T_hi])


@jitable
def adaptive_update_into(xn, xc, T_des, T, knots, cp, n, n_hist, scratch):
    """The adaptive inverse's step; its state ``[θ̂ (n), P (n²), u_{k-1} ... u_{k-n_hist}]``.

    The measured ``T`` is the actuator output over the previous interval,
    produced by the command issued ``n_hist = delay + 1`` samples ago: that
    command is the regressor's ``u`` (the controller remembers what it sent).
    ``θ̂, P`` move one Euler step of
    :func:`pwlcomp.compensators.adaptive_inverse.adaptive_rates_into`; the
    command is the inverse with the updated estimates. Returns ``u``.

    The command is :func:`pwlcomp.compensators.adaptive_inverse.adaptive_inverse_output` of
    ``clip(T_des, T_lo, T_hi)`` with the updated ``θ̂``; it becomes the
    newest entry of the history, whose other entries move one place back
    (the oldest is dropped).

    Parameters
    ----------
    xn : numpy.ndarray
        Where the next state is written, of ``xc``'s length (a different
        array from ``xc``).
    xc : numpy.ndarray
        The state at this sample: ``θ̂`` (``n``), ``P`` (``n²``, row-major),
        then the commands sent, newest first (``n_hist``); length
        ``n + n² + n_hist``.
    T_des : float
        The PI output at this sample.
    T : float
        The measured actuator output (held over the previous interval).
    knots : numpy.ndarray
        The ``n - 1`` known breakpoints of the actuator model
        (:func:`pwlcomp.compensators.adaptive_inverse.adaptive_knots`).
    cp : numpy.ndarray
        The float parameters by :data:`CP` (``Ts``, ``gamma``, ``m_lo``,
        ``m_hi``, ``T_lo``, ``T_hi`` are read).
    n : int
        Number of segments (estimated slopes), ``len(knots) + 1``.
    n_hist : int
        Commands remembered, ``delay + 1``: the oldest is the regressor's
        ``u``.
    scratch : numpy.ndarray
        Work array of at least ``n + n²`` entries; overwritten.

    Returns
    -------
    float
        The command ``u`` (also ``xn[n + n²]``).
    """
    m = n + n * n
    adaptive_rates_into(scratch, xc, xc[m + n_hist - 1], T, knots, cp[CP.gamma], cp[CP.m_lo],
                        cp[CP.m_hi])
    for i in range(m):
        xn[i] = xc[i] + cp[CP.Ts] * scratch[i]
    u = adaptive_inverse_output(min(max(T_des, cp[CP.T_lo]), cp[CP.T_hi]), xn[:n], knots,
                                cp[CP.m_lo], cp[CP.m_hi])
    for i in range(n_hist - 1, 0, -1):
        xn[m + i] = xc[m + i - 1]
    xn[m] = u
    return u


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
        :func:`pwlcomp.compensators.nn.nn_gains`.
    inv_knots, inv_values, inv_slopes, inv_params : ndarray
        The fixed inverse's :class:`~pwlcomp.nonlinearity.kernels.InverseKernel`
        (mode inverse); ``inv_knots`` holds the adaptive inverse's breakpoints
        in mode adaptive_inverse.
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
    elif mode == TORQUE_LOOP:
        a = layout[LAYOUT.rival]
        xn[a] = torque_loop_update(x[a], T_des, dT_des, T, cp)
        u = xn[a]
    elif mode == ADAPTIVE:
        a = layout[LAYOUT.rival]
        u = adaptive_update_into(xn[a:], x[a:], T_des, T, inv_knots, cp, layout[LAYOUT.n_theta],
                                 layout[LAYOUT.n_hist], scratch)
    elif mode == INVERSE:
        u = inverse_output(layout[LAYOUT.inv_kind], T_des, cp[CP.inv_scale] * dT_des,
                           inv_knots, inv_values, inv_slopes, inv_params)
    else:
        u = T_des
    return u, T_des


def controller_arrays(cfg, mode: str, inverse_model=None):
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
    inverse_model : Nonlinearity, optional
        Mode ``"inverse"``: the assumed model; the true actuator by default.

    Returns
    -------
    tuple
    """
    s, pi, fl, comp = cfg.sampling, cfg.pi, cfg.filter, cfg.compensator
    model = cfg.actuator if inverse_model is None else inverse_model
    # the inverse in the loop is the model's: its rate (if it needs one) is the filter's
    filtered = mode in ("nn", "torque_loop") or (mode == "inverse" and model.inverse_needs_rate)
    names = ["xi"] + (["z"] if filtered else [])
    x0 = [0.0] * len(names)
    layout_nn = rival = -1
    n_theta, n_hist = 1, 1
    rv = {"K_T": 1.0, "m0": 1.0, "gamma": 1.0, "m_lo": 1.0, "m_hi": 1.0}
    if mode == "nn":
        layout_nn = len(names)
        names += nn_state_names(comp.hidden)
        x0 += list(nn_initial_state(comp))
    elif mode == "torque_loop":
        rival = len(names)
        names += ["u"]
        x0 += [0.0]
        rv.update(K_T=torque_loop_gain(cfg), m0=nominal_slope(cfg))
    elif mode == "adaptive_inverse":
        rival = len(names)
        n_theta, n_hist = len(adaptive_knots(cfg)) + 1, s.delay + 1
        names += adaptive_state_names(n_theta) + [f"u_sent[{i}]" for i in range(n_hist)]
        x0 += list(adaptive_initial_state(cfg)) + [0.0] * n_hist
        lo, hi = adaptive_bounds(cfg)
        rv.update(gamma=adaptive_rate(cfg), m_lo=lo, m_hi=hi)
    inv = check_inverse_kernel(model) if mode == "inverse" else None
    cap = capped_gain(cfg.actuator, s.delay) if s.method == "capped" else 0.0
    T_lo, T_hi = cfg.actuator.output_range
    cp = np.empty(len(CP))
    for name, v in {"Ts": s.Ts, "Kp": pi.Kp, "Ki": pi.Ki, "robust_gain": pi.robust_gain,
                    "pi_delta": pi.delta, "pole": fl.pole, "gain": fl.gain, "cap": cap,
                    "inv_scale": inverse_rate_scale(fl), "T_lo": T_lo, "T_hi": T_hi,
                    **rv}.items():
        cp[CP[name]] = v
    layout = np.array([0] * len(LAYOUT), dtype=np.int64)
    for name, v in {"mode": MODE_CODE[mode], "z": 1 if filtered else -1, "nn": layout_nn,
                    "L": comp.hidden, "inv_kind": 0 if inv is None else inv.kind,
                    "rival": rival, "n_theta": n_theta, "n_hist": n_hist}.items():
        layout[LAYOUT[name]] = v
    gains = nn_gains(comp, T_range=cfg.actuator.output_range)
    if inv is None:  # the map data: the adaptive inverse's breakpoints, or unused
        knots = adaptive_knots(cfg) if mode == "adaptive_inverse" else np.zeros(0)
        maps = (np.ascontiguousarray(knots, dtype=float), np.zeros(0), np.ones(1), np.zeros(2))
    else:
        maps = (inv.knots, inv.values, inv.slopes, inv.params)
    return cp, layout, gains, maps, np.array(x0, dtype=float), names
