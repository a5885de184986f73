"""The continuous closed loop: the interconnection of the paper's Fig. 5 and its baselines.

::

                 e    ┌────┐ T_des                       u   ┌──────────┐ T  ┌───────┐ w
    w_d ──▶(+)──────▶│ PI │──────┬─────────────────────▶[NN]─▶│ actuator │───▶│ plant │──┬──▶
            ▲ -       └────┘      │  ┌──────────┐ dT_des  ▲    └──────────┘ │   └───────┘  │
            │                     └─▶│ s/(s+100)│─────────┘ ◀── T, e, w_d ─┘              │
            └─────────────────────────────────────────────────────────────────────────────┘

The modes are those of :mod:`pwlcomp.loops.modes`; a compensator's block is
the one its object gives (:mod:`pwlcomp.compensators`). :func:`parts` lists the
loop's blocks with their states, in the diagram's order, without building
them: it is where :func:`pwlcomp.loops.layout.state_layout` reads the state layout
that the compiled backend shares with the diagram.
"""

from __future__ import annotations

import control as ct
import numpy as np

from ..blocks.actuation import actuator
from ..blocks.filter import derivative_filter
from ..blocks.pi import pi_controller
from ..blocks.servo import plant as plant_block
from ..blocks.sources import initial_state, signal_source
from ..nonlinearity import Nonlinearity
from ..params.paper import PaperConfig, as_config
from . import sampled
from .modes import LOOP_OUTPUTS, MEASURES_T, MODES, PAPER_MODES, check_mode
from .scenario import Part, Scenario

__all__ = ["closed_loop", "diagram", "parts", "actuator_part", "MODES", "PAPER_MODES", "MEASURES_T",
           "LOOP_OUTPUTS", "check_mode"]


def actuator_part(scenario: Scenario, input: str) -> Part:
    """The actuator's block (the ideal one in mode ``"linear"``), fed by ``input``.

    Parameters
    ----------
    scenario : Scenario
        The loop.
    input : str
        The signal that drives it (``"T_des"`` for PI alone, else ``"u"``).

    Returns
    -------
    Part
    """
    nl = scenario.actuator
    states = list(nl.state_names) if nl.nstates > 0 else []
    return Part("actuator", states, nl.initial_state(),
                lambda: actuator(nl, input=input, change=scenario.change))


def parts(scenario: Scenario) -> list[Part]:
    """The blocks of the continuous loop that have states, in the diagram's order.

    Parameters
    ----------
    scenario : Scenario
        A continuous loop's scenario.

    Returns
    -------
    list of Part
        The plant, the PI law, then (by mode) the derivative filter, the
        compensator and the actuator.

    Examples
    --------
    >>> [p.name for p in parts(Scenario(PaperConfig(), "nn"))]
    ['plant', 'pi', 'filter', 'nn', 'actuator']
    """
    cfg, comp = scenario.config, scenario.compensator
    out = [Part("plant", ["w"], np.zeros(1), lambda: plant_block(cfg.plant)),
           Part("pi", ["xi"], np.zeros(1), lambda: pi_controller(cfg.pi, cfg.plant))]
    act = actuator_part(scenario, "T_des" if comp is None else "u")
    if comp is None:                           # PI alone: the actuator is fed by T_des
        return out + [act]
    model, noisy = scenario.model, scenario.noise is not None

    def build_comp():
        block = comp.block(cfg, model)
        if noisy and comp.measures_T:          # the compensator measures T + n_T
            block.update_names(inputs=[("T_m" if n == "T" else n) for n in block.input_labels])
        return block

    mine = [Part(comp.block_name, comp.state_names(cfg), comp.initial_state(cfg), build_comp),
            act]
    if comp.uses_filter(cfg, model):
        filt = Part("filter", ["z"], np.zeros(1), lambda: derivative_filter(cfg.filter))
        mine = [filt, *mine] if comp.filter_first else [*mine, filt]
    return out + mine


def diagram(scenario: Scenario, name: str | None = None):
    """The continuous loop of ``scenario`` as a ``control.interconnect``.

    Parameters
    ----------
    scenario : Scenario
        A continuous loop's scenario.
    name : str, optional
        The system's name (default ``"loop_<mode>"``).

    Returns
    -------
    control.InterconnectedSystem
        As :func:`closed_loop` describes.
    """
    cfg, mode, noise = scenario.config, scenario.mode, scenario.noise
    disturbance, reference = scenario.disturbance, scenario.reference
    ff = cfg.pi.feedforward
    # Every signal has one name across the blocks, so interconnect wires the loop
    # implicitly by name (and connection_table() can show it).
    built = [p.build() for p in parts(scenario)]
    blocks = built[:2] + [ct.summing_junction(inputs=["w_d", "-w_m" if noise else "-w"],
                                              output="e", name="error")] + built[2:]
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
        blocks.insert(0, signal_source(reference, ["w_d", "dw_d"], "reference"))
        if not ff:
            ignore_out.append("dw_d")
    u_signal = "T_des" if scenario.compensator is None else "u"
    sys = ct.interconnect(
        blocks,
        inputs=inputs,
        outlist=["w", "error.w_d", "e", "T_des", u_signal, "T"],
        outputs=list(LOOP_OUTPUTS),
        ignore_inputs=ignore_in,
        ignore_outputs=ignore_out,
        name=name or f"loop_{mode}",
    )
    sys.x0 = initial_state(sys)
    sys.mode = mode
    return sys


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
        Which loop (see :mod:`pwlcomp.loops.modes`).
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
        Name of the interconnected system (default ``"loop_<mode>"``, or
        ``"sampled_<mode>"`` for a sampled loop).

    Returns
    -------
    control.InterconnectedSystem
        Outputs :data:`~pwlcomp.loops.modes.LOOP_OUTPUTS`; states prefixed
        with their block name (``plant_w``, ``pi_xi``, ``filter_z``,
        ``nn_u_hat``, ``nn_V[0,0]``...). The attribute ``x0`` holds the
        initial state. With ``config.sampling`` set, the sampled-data loop
        (:func:`pwlcomp.loops.sampled.sampled_loop`).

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
    scenario = Scenario(as_config(config), mode, reference, disturbance, noise,
                        actuator_change, inverse_model)
    if scenario.sampled:  # the digital controller on the continuous plant
        return sampled.diagram(scenario, name)
    return diagram(scenario, name)
