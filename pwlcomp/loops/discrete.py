"""The digital controller and the sampled plant: one step each, as kernels.

Everything the sampled-data loop computes between two samples lives here, as
jitable kernels (:mod:`pwlcomp._jit`) built from the continuous ones — the
discrete blocks of :func:`pwlcomp.loops.sampled.sampled_loop` call them from Python,
the fused sampled loop compiles them in, and the exported C
(:mod:`pwlcomp.export.c`) is tested bit for bit against :func:`controller_step`.

The controller at sample ``k`` (inputs ``w_d``, the measured ``w`` and the
measured ``T``, the actuator output held over the previous interval):

1. ``e = w_d - w``, ``T_des = pi_output(xi, e)`` (Eq. 10), ``xi+ = xi + Ts e``;
2. the derivative filter: ``dT_des = filter_output(z, T_des)``,
   ``z+ = z + Ts filter_rate(z, T_des)``;
3. without a torque sensor (``SamplingParams.observer``, compensators that
   read ``T``): ``T`` is replaced by the observer's estimate from ``w``
   (:func:`~pwlcomp.blocks.observer.observer_step`), its state
   ``(w_prev, T_hat)`` moved on;
4. mode ``"nn"``: the compensator state moves one step along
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
:func:`~pwlcomp.blocks.servo.plant_step`): exact for ``M ẇ + (B + F_v) w = T - T_d`` (zero-order
hold), classical RK4 sub-steps when there is Coulomb friction. The actuator
output is constant over an interval for a held ``u``, the backlash too
(:func:`~pwlcomp.nonlinearity.kernels.actuator_sample`).
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from .._jit import jitable
from ..blocks.filter import filter_output, filter_update, inverse_rate_scale
from ..blocks.observer import OBSERVER_STATES, observer_coefficients, observer_step
from ..blocks.pi import pi_output, pi_update
from ..compensators import COMPENSATORS
from ..compensators.adaptive_inverse import adaptive_update_into
from ..compensators.inner_loop import capped_gain
from ..compensators.nn import nn_gains, nn_update_into
from ..compensators.torque_loop import torque_loop_update
from ..nonlinearity.kernels import inverse_output
from ..params.paper import observer_plant
from .modes import ADAPTIVE, INVERSE, MEASURES_T, MODE_CODE, NN, TORQUE_LOOP

__all__ = ["CP", "LAYOUT", "quantize", "controller_step", "controller_arrays", "observes_T"]

#: the float64 parameters of :func:`controller_step`, by name
CP = IntEnum("CP", ["Ts", "Kp", "Ki", "robust_gain", "pi_delta", "pole", "gain", "cap",
                    "inv_scale", "K_T", "m0", "gamma", "m_lo", "m_hi", "T_lo", "T_hi",
                    "obs_a", "obs_gain", "obs_c"], start=0)
#: the int64 layout of :func:`controller_step`, by name (indices into the state; -1: absent):
#: ``comp`` is the compensator state's first index, ``obs`` the torque observer's
LAYOUT = IntEnum("LAYOUT", ["mode", "z", "comp", "L", "inv_kind", "n_theta", "n_hist", "obs"],
                 start=0)
#: the compensators' parameters in :data:`CP`, and their placeholder for the other modes
COMPENSATOR_CP = {"K_T": 1.0, "m0": 1.0, "gamma": 1.0, "m_lo": 1.0, "m_hi": 1.0}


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
def controller_step(x, xn, w_d, w, T, cp, layout, gains, inv_knots, inv_values, inv_slopes,
                    inv_params, scratch, hidden=None):
    """One sample of the digital controller: the new state into ``xn``; ``(u, T_des)``.

    Parameters
    ----------
    x, xn : ndarray
        The controller state in the order of :func:`controller_arrays`
        (``[xi, (w_prev, T_hat), (z), (u_hat, V, W)]`` for the NN)
        now, and the array the next one is written into.
    w_d, w, T : float
        The reference, the measured velocity and the measured actuator output
        (held over the previous interval); ``T`` is not read when the torque
        observer is on (``layout[LAYOUT.obs] >= 0``: its estimate
        :func:`~pwlcomp.blocks.observer.observer_step` from ``w`` replaces it).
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
    hidden : tuple, optional
        The network's hidden size as :func:`~pwlcomp._jit.size_type` (``layout``'s
        ``L`` by default): a compiled caller that passes it gets a step compiled
        for that size, its loops unrolled (the same numbers).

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
    io = layout[LAYOUT.obs]
    if io >= 0:  # no torque sensor: the observer's estimate replaces the measured T
        T = observer_step(w, x[io], x[io + 1], cp[CP.obs_a], cp[CP.obs_gain], cp[CP.obs_c])
        xn[io] = w
        xn[io + 1] = T
    mode = layout[LAYOUT.mode]
    a = layout[LAYOUT.comp]
    if mode == NN:
        if hidden is None:  # (numba prunes the branch of the other type)
            u = nn_update_into(xn[a:], x[a:], e, w_d, T_des, dT_des, T, layout[LAYOUT.L],
                               gains, Ts, cp[CP.cap], scratch)
        else:
            u = nn_update_into(xn[a:], x[a:], e, w_d, T_des, dT_des, T, hidden, gains, Ts,
                               cp[CP.cap], scratch)
    elif mode == TORQUE_LOOP:
        xn[a] = torque_loop_update(x[a], T_des, cp[CP.inv_scale] * dT_des, T, Ts, cp[CP.K_T],
                                   cp[CP.m0], cp[CP.T_lo], cp[CP.T_hi])
        u = xn[a]
    elif mode == ADAPTIVE:
        u = adaptive_update_into(xn[a:], x[a:], T_des, T, inv_knots, Ts, cp[CP.gamma],
                                 cp[CP.m_lo], cp[CP.m_hi], cp[CP.T_lo], cp[CP.T_hi],
                                 layout[LAYOUT.n_theta], layout[LAYOUT.n_hist], scratch)
    elif mode == INVERSE:
        u = inverse_output(layout[LAYOUT.inv_kind], T_des, cp[CP.inv_scale] * dT_des,
                           inv_knots, inv_values, inv_slopes, inv_params)
    else:
        u = T_des
    return u, T_des


def observes_T(cfg, mode: str) -> bool:
    """Whether the controller of ``mode`` runs the torque observer (``sampling.observer``).

    Only the compensators that read the actuator output do (:data:`MEASURES_T`).

    Parameters
    ----------
    cfg : PaperConfig
        The configuration.
    mode : str
        One of :data:`pwlcomp.MODES`.

    Returns
    -------
    bool

    Examples
    --------
    >>> from pwlcomp import ObserverParams, PaperConfig, SamplingParams
    >>> cfg = PaperConfig(sampling=SamplingParams(1e-3, observer=ObserverParams()))
    >>> observes_T(cfg, "nn"), observes_T(cfg, "inverse"), observes_T(PaperConfig(), "nn")
    (True, False, False)
    """
    s = cfg.sampling
    return s is not None and s.observer is not None and mode in MEASURES_T


def controller_arrays(cfg, mode: str, inverse_model=None):
    """``(cp, layout, gains, inverse kernel, x0, names)`` of the digital controller.

    The parameters of :func:`controller_step` for ``cfg`` (with ``sampling``
    set) in ``mode``, its initial state and the names of its states, from the
    mode's compensator (:data:`pwlcomp.compensators.COMPENSATORS`), in the
    order of the sampled loop's diagram (:func:`pwlcomp.loops.sampled.parts`):
    ``xi``, ``w_prev`` and ``T_hat`` with the torque observer
    (:func:`observes_T`), then ``z`` (when the filter is in the loop) and the
    compensator's, in the order of ``Compensator.filter_first``.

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
    s, pi, fl = cfg.sampling, cfg.pi, cfg.filter
    model = cfg.actuator if inverse_model is None else inverse_model
    comp = COMPENSATORS.get(mode)
    filtered = comp is not None and comp.uses_filter(cfg, model)
    observed = observes_T(cfg, mode)
    # the blocks' order in the diagram (pwlcomp.loops.sampled.parts): PI, observer, then
    # the filter before or after the compensator
    names, x0 = ["xi"], [0.0]
    io = len(names) if observed else -1
    if observed:
        names += list(OBSERVER_STATES)
        x0 += [0.0] * len(OBSERVER_STATES)
    start = iz = -1
    params = {} if comp is None else comp.compiled_params(cfg, model)
    for block in ("filter", "compensator") if comp is None or comp.filter_first else (
            "compensator", "filter"):
        if block == "filter" and filtered:
            iz = len(names)
            names.append("z")
            x0.append(0.0)
        elif block == "compensator" and comp is not None and comp.state_names(cfg, True):
            start = len(names)
            names += comp.state_names(cfg, True)
            x0 += list(comp.initial_state(cfg, True))
    inv = params.get("inverse")
    cap = (capped_gain(cfg.actuator, s.delay, s.Ts, s.observer_tau)
           if s.method == "capped" else 0.0)
    T_lo, T_hi = cfg.actuator.output_range
    obs = (0.0, 0.0, 0.0)
    model_plant = observer_plant(cfg) if observed else None
    if model_plant is not None:
        obs = observer_coefficients(*model_plant, s.Ts, s.observer_tau or 0.0)
    cp = np.empty(len(CP))
    for name, v in {"Ts": s.Ts, "Kp": pi.Kp, "Ki": pi.Ki, "robust_gain": pi.robust_gain,
                    "pi_delta": pi.delta, "pole": fl.pole, "gain": fl.gain, "cap": cap,
                    "inv_scale": inverse_rate_scale(fl), "T_lo": T_lo, "T_hi": T_hi,
                    "obs_a": obs[0], "obs_gain": obs[1], "obs_c": obs[2],
                    **{k: params.get(k, v0) for k, v0 in COMPENSATOR_CP.items()}}.items():
        cp[CP[name]] = v
    layout = np.array([0] * len(LAYOUT), dtype=np.int64)
    for name, v in {"mode": MODE_CODE[mode], "z": iz, "comp": start,
                    "L": cfg.compensator.hidden, "inv_kind": 0 if inv is None else inv.kind,
                    "n_theta": params.get("n_theta", 1),
                    "n_hist": params.get("n_hist", 1), "obs": io}.items():
        layout[LAYOUT[name]] = v
    gains = nn_gains(cfg.compensator, T_range=cfg.actuator.output_range)
    if inv is None:  # the map data: the adaptive inverse's breakpoints, or unused
        knots = params.get("knots", np.zeros(0))
        maps = (np.ascontiguousarray(knots, dtype=float), np.zeros(0), np.ones(1), np.zeros(2))
    else:
        maps = (inv.knots, inv.values, inv.slopes, inv.params)
    return cp, layout, gains, maps, np.array(x0, dtype=float), names
