"""Closed loops: the interconnections of the paper's Fig. 5 and its baselines.

::

                 e    ┌────┐ T_des                       u   ┌──────────┐ T  ┌───────┐ w
    w_d ──▶(+)──────▶│ PI │──────┬─────────────────────▶[NN]─▶│ actuator │───▶│ plant │──┬──▶
            ▲ -       └────┘      │  ┌──────────┐ dT_des  ▲    └──────────┘ │   └───────┘  │
            │                     └─▶│ s/(s+100)│─────────┘ ◀── T, e, w_d ─┘              │
            └─────────────────────────────────────────────────────────────────────────────┘

Modes:

======================  ===================================================
``"linear"``            PI with an ideal actuator ``T = T_des`` (the paper's
                        "without nonlinearity")
``"pwl"``               PI with the uncompensated actuator ``T = P(T_des)``
``"inverse"``           PI plus a fixed inverse ``u = P̂⁻¹(T_des)`` of an
                        assumed model
``"nn"``                PI plus the NN compensator (Fig. 5)
``"torque_loop"``       PI plus the rival torque loop (:mod:`pwlcomp.compensators`)
``"adaptive_inverse"``  PI plus the rival adaptive inverse
                        (:mod:`pwlcomp.compensators`)
======================  ===================================================
"""

from __future__ import annotations

import control as ct

from .. import _validate as _v
from ..blocks.actuator import actuator
from ..blocks.filter import derivative_filter
from ..blocks.pi import pi_controller
from ..blocks.plant import plant as plant_block
from ..blocks.sources import initial_state, signal_source
from ..compensators.adaptive_inverse import adaptive_inverse_compensator
from ..compensators.inverse import inverse_actuator
from ..compensators.nn import nn_compensator
from ..compensators.torque_loop import torque_loop_compensator
from ..nonlinearity import Nonlinearity
from ..params.paper import PaperConfig, as_config
from ..signals.faults import ActuatorChange, MeasurementNoise
from ..signals.references import make_reference
from .sampled import sampled_loop

__all__ = ["MODES", "PAPER_MODES", "MEASURES_T", "LOOP_OUTPUTS", "closed_loop", "check_mode"]

#: the loops :func:`closed_loop` builds (see the module docstring)
MODES = ("linear", "pwl", "inverse", "nn", "torque_loop", "adaptive_inverse")
#: the modes of the paper (its figures and the reproduction)
PAPER_MODES = ("linear", "pwl", "inverse", "nn")
#: the compensators that measure the actuator output T (sensor noise reaches them)
MEASURES_T = ("nn", "torque_loop", "adaptive_inverse")
#: outputs of every closed loop, in this order
LOOP_OUTPUTS = ("w", "w_d", "e", "T_des", "u", "T")


def check_mode(mode) -> str:
    """Return ``mode`` if it is one of :data:`MODES`, else raise ``ValueError``.

    Parameters
    ----------
    mode : str
        The candidate mode.

    Returns
    -------
    str
        ``mode``.

    Raises
    ------
    ValueError
        For anything not in :data:`MODES` (the message lists them).
    """
    return _v.choice("mode", mode, MODES)


def closed_loop(
    config: PaperConfig | None = None,
    mode: str = "nn",
    reference=None,
    *,
    inverse_model: Nonlinearity | None = None,
    disturbance=None,
    noise=None,
    actuator_change=None,
    name: str | None = None,
):
    """Build one closed loop with ``control.interconnect``.

    Parameters
    ----------
    config : PaperConfig, optional
        All parameters; the paper's by default.
    mode : {'linear', 'pwl', 'inverse', 'nn', 'torque_loop', 'adaptive_inverse'}
        Which loop (see the module docstring).
    reference : None, 'sine', 'square', Reference or callable, optional
        ``None``: the loop's external input is ``w_d`` (and ``dw_d`` when the
        PI feedforward is on). Otherwise a reference block inside the loop
        drives it and the loop has no external input, so a square wave's
        edges stay sharp.
    inverse_model : Nonlinearity, optional
        The assumed actuator model of mode ``"inverse"``; the true one by
        default.
    disturbance : callable, optional
        ``t -> T_d``, the load disturbance of Eq. (7) (e.g.
        :class:`pwlcomp.signals.faults.StepDisturbance`); zero by default.
    noise : pwlcomp.signals.faults.MeasurementNoise, optional
        Sensor noise: the error junction sees ``w_m = w + n_w`` and the
        compensator ``T_m = T + n_T``. The loop's outputs stay the true
        ``w`` and ``T``; its ``e`` is the measured error ``w_d - w_m``.
    actuator_change : pwlcomp.signals.faults.ActuatorChange, optional
        The actuator changes at ``actuator_change.time`` (wear); the
        compensator's anti-windup range and the fixed inverse keep the
        original model.
    name : str, optional
        Name of the interconnected system (default ``"loop_<mode>"``).

    Returns
    -------
    control.InterconnectedSystem
        Outputs :data:`LOOP_OUTPUTS`; states prefixed with their block name
        (``plant_w``, ``pi_xi``, ``filter_z``, ``nn_u_hat``, ``nn_V[0,0]``...).
        The attribute ``x0`` holds the initial state.

    Raises
    ------
    ValueError
        For an unknown mode or reference.
    TypeError
        For a wrong config, model, disturbance, noise or actuator-change type.

    Examples
    --------
    >>> sys = closed_loop(PaperConfig(), "pwl")
    >>> sys.input_labels, sys.nstates
    (['w_d'], 2)
    """
    cfg = as_config(config)
    check_mode(mode)
    if disturbance is not None and not callable(disturbance):
        raise TypeError(f"disturbance must be callable t -> T_d, got {disturbance!r}")
    if noise is not None and not isinstance(noise, MeasurementNoise):
        raise TypeError(f"noise must be a MeasurementNoise, got {noise!r}")
    if actuator_change is not None and not isinstance(actuator_change, ActuatorChange):
        raise TypeError(f"actuator_change must be an ActuatorChange, got {actuator_change!r}")
    if actuator_change is not None:
        actuator_change.check_compatible(cfg.actuator)
    if cfg.sampled:  # the digital controller on the continuous plant
        return sampled_loop(cfg, mode, reference, disturbance=disturbance, noise=noise,
                            actuator_change=actuator_change, inverse_model=inverse_model,
                            name=name)
    chg = actuator_change

    # Every signal has one name across the blocks, so interconnect wires the
    # loop implicitly by name (and connection_table() can show it).
    ff = cfg.pi.feedforward
    blocks = [
        plant_block(cfg.plant),
        pi_controller(cfg.pi, cfg.plant),
        ct.summing_junction(inputs=["w_d", "-w_m" if noise else "-w"], output="e",
                            name="error"),
    ]
    u_signal = "u"
    if mode == "linear":  # ideal actuator: T = u = T_des
        blocks.append(actuator(None, input="T_des"))
        u_signal = "T_des"
    elif mode == "pwl":
        blocks.append(actuator(cfg.actuator, input="T_des", change=chg))
        u_signal = "T_des"
    elif mode == "inverse":
        model = cfg.actuator if inverse_model is None else inverse_model
        blocks += [inverse_actuator(model, filter=cfg.filter),
                   actuator(cfg.actuator, change=chg)]
        if model.inverse_needs_rate:  # backlash's inverse needs the direction of T_des
            blocks.append(derivative_filter(cfg.filter))
    else:  # a compensator that measures T: nn, torque_loop, adaptive_inverse
        if mode == "nn":
            comp = nn_compensator(cfg.compensator, T_range=cfg.actuator.output_range)
            blocks.append(derivative_filter(cfg.filter))
        elif mode == "torque_loop":
            comp = torque_loop_compensator(cfg)
            blocks.append(derivative_filter(cfg.filter))
        else:
            comp = adaptive_inverse_compensator(cfg)
        if noise:  # the compensator measures T + n_T
            comp.update_names(inputs=[("T_m" if n == "T" else n) for n in comp.input_labels])
        blocks += [comp, actuator(cfg.actuator, change=chg)]

    ignore_in, ignore_out = [], []
    if disturbance is None:
        ignore_in.append("T_d")
    else:
        blocks.append(signal_source(lambda t: [disturbance(t)], ["T_d"], "disturbance"))

    if noise:
        blocks.append(signal_source(noise, ["n_w", "n_T"], "noise"))
        blocks.append(ct.summing_junction(inputs=["w", "n_w"], output="w_m", name="sensor_w"))
        if mode in MEASURES_T:
            blocks.append(ct.summing_junction(inputs=["T", "n_T"], output="T_m",
                                              name="sensor_T"))
        else:
            ignore_out.append("n_T")

    inputs = []
    if reference is None:
        inputs = ["w_d", "dw_d"] if ff else ["w_d"]
    else:
        blocks.insert(0, signal_source(make_reference(reference), ["w_d", "dw_d"],
                                       "reference"))
        if not ff:
            ignore_out.append("dw_d")

    outlist = ["w", "error.w_d", "e", "T_des", u_signal, "T"]
    sys = ct.interconnect(
        blocks,
        inputs=inputs,
        outlist=outlist,
        outputs=list(LOOP_OUTPUTS),
        ignore_inputs=ignore_in,
        ignore_outputs=ignore_out,
        name=name or f"loop_{mode}",
    )
    sys.x0 = initial_state(sys)
    sys.mode = mode
    return sys
