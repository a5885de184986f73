"""The sampled-data loop: the digital controller on a continuous plant.

With ``PaperConfig.sampling`` set (:class:`~pwlcomp.params.sampling.SamplingParams`),
:func:`sampled_loop` builds the loop as a discrete-time python-control
interconnection (``dt = Ts``) of discrete blocks wired by signal name, as
:func:`pwlcomp.closed_loop` does for the continuous one::

    w_d ─▶(+)─ e ─▶[PI]─ T_des ─┬──────────────▶[NN]─ u ─▶[delay]─ u_app ─▶[plant + actuator]──┬─ w
           ▲ -                  └─▶[filter]─ dT_des ─▲          ▲                               │
           │                                  T_m ──┘                     T_held (T over the    │
           └── w_m = Q(w + n_w) ◀───────────────────── Q(T_held + n_T) ◀── previous interval) ◀┘

Semantics (:readme:`On a digital drive`): at ``t_k = k Ts`` the controller
reads ``w_m = Q(w(t_k))``, ``w_d(t_k)`` and ``T_m = Q(T(t_k⁻))``, the actuator
output held over the previous interval (without a torque sensor,
``SamplingParams.observer``: no ``T_m``; the block ``observer`` estimates
``T_hat`` from ``w_m``, :mod:`pwlcomp.blocks.observer`, and the compensator
reads it); it updates its state
(:func:`pwlcomp.loops.discrete.controller_step`) and returns ``u_k``. With
``delay = 0``, ``u_k`` is applied on ``[t_k, t_{k+1})``; with ``delay = d`` on
``[t_{k+d}, t_{k+d+1})`` (``u = 0`` before). The plant and actuator step
exactly over an interval for a frictionless plant (:func:`pwlcomp.blocks.servo.plant_step`,
:func:`~pwlcomp.nonlinearity.kernels.actuator_sample`); Coulomb friction is
integrated by RK4 sub-steps; a disturbance, sensor noise and an actuator
change are read at ``t_k`` and held over the interval.

The loop's outputs at ``t_k`` are those of the continuous loop: ``w`` (the
true velocity), ``w_d``, ``e = w_d - w_m`` (the measured error), ``T_des``,
``u = u_k`` (before the delay) and ``T``, the actuator output over
``[t_k, t_{k+1})``.

Two backends run it: ``"blocks"`` (``control.input_output_response`` on the
discrete interconnection) and ``"fused"``
(:func:`~pwlcomp.simulation.fused.sampled.simulate_sampled_fused`, a
compiled loop over the samples). Both call the same kernels.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .._jit import compiled
from ..blocks.filter import filter_output, filter_update
from ..blocks.observer import OBSERVER_STATES, torque_observer
from ..blocks.pi import pi_output, pi_update
from ..blocks.servo import _friction_args, plant_step, plant_substeps
from ..blocks.sources import initial_state, signal_source
from ..nonlinearity.kernels import actuator_output, actuator_sample
from ..params.paper import PaperConfig, as_config, sampling_of
from ..signals.faults import ActuatorChange
from .discrete import observes_T, quantize
from .modes import MEASURES_T
from .scenario import Part, Scenario

__all__ = ["sampled_loop", "diagram", "parts", "LOOP_STATES"]

#: the states of the sampled plant block (then the actuator's own, e.g. ``m``)
LOOP_STATES = ("w", "T_held")


def _sampled_plant(cfg: PaperConfig, actuator, change: ActuatorChange | None, name="plant"):
    """Plant and actuator over one sample interval, ``u_app`` and ``T_d`` held.

    Inputs ``u_app, T_d``; outputs ``w``, ``T_held`` (the actuator output over
    the previous interval: what a torque sensor reads at ``t_k``) and ``T``
    (over the coming interval); states ``w``, ``T_held`` and the actuator's.
    """
    Ts = sampling_of(cfg).Ts
    p = cfg.plant
    fc, fv, vs = _friction_args(p)
    n_sub = plant_substeps(Ts, p.M, p.B, fc, fv, vs)
    before = actuator.kernel()
    after = before if change is None else change.actuator.kernel()
    t_f = math.inf if change is None else change.time
    memory = actuator.nstates > 0

    step = compiled(actuator_sample)   # python-control calls it a dozen times per sample

    def sample(t, x, u_app):
        k = after if t >= t_f else before
        m = x[2] if memory else 0.0
        return step(k.kind, m, float(u_app), k.knots, k.values, k.slopes, k.params, Ts)

    def updfcn(t, x, u, params):
        T, m_next = sample(t, x, u[0])
        w_next = plant_step(x[0], T, u[1], p.M, p.B, fc, fv, vs, Ts, n_sub)
        return np.array([w_next, T, m_next] if memory else [w_next, T])

    def outfcn(t, x, u, params):
        return np.array([x[0], x[1], sample(t, x, u[0])[0]])

    sys = ct.nlsys(updfcn, outfcn, inputs=["u_app", "T_d"], outputs=["w", "T_held", "T"],
                   states=_plant_states(actuator), name=name, dt=Ts)
    sys.x0 = _plant_x0(actuator)
    return sys


def _plant_states(actuator) -> list[str]:
    return list(LOOP_STATES) + list(actuator.state_names)


def _plant_x0(actuator) -> np.ndarray:
    """``[w, T_held, m...]`` at rest: ``T_held = T(0⁻)``, the actuator's output at ``u = 0``."""
    memory = actuator.nstates > 0
    m0 = actuator.initial_state()
    k0 = actuator.kernel()
    T0 = actuator_output(k0.kind, m0[0] if memory else 0.0, 0.0, k0.knots, k0.values,
                         k0.slopes, k0.params)
    return np.concatenate(([0.0, float(T0)], m0))


def _pi_block(cfg, name="pi"):
    pi, Ts = cfg.pi, sampling_of(cfg).Ts

    def updfcn(t, x, u, params):
        return np.array([pi_update(x[0], u[0], Ts)])

    def outfcn(t, x, u, params):
        return np.array([pi_output(x[0], u[0], pi.Kp, pi.Ki, pi.robust_gain, pi.delta)])

    sys = ct.nlsys(updfcn, outfcn, inputs=["e"], outputs=["T_des"], states=["xi"], name=name,
                   dt=Ts)
    sys.x0 = np.zeros(1)
    return sys


def _filter_block(cfg, name="filter"):
    fl, Ts = cfg.filter, sampling_of(cfg).Ts

    def updfcn(t, x, u, params):
        return np.array([filter_update(x[0], u[0], fl.pole, Ts)])

    def outfcn(t, x, u, params):
        return np.array([filter_output(x[0], u[0], fl.pole, fl.gain)])

    sys = ct.nlsys(updfcn, outfcn, inputs=["T_des"], outputs=["dT_des"], states=["z"],
                   name=name, dt=Ts)
    sys.x0 = np.zeros(1)
    return sys


def _delay_block(delay: int, Ts: float, signal: str, name="delay"):
    """``u_app[k] = u[k - delay]`` (zero before), as ``delay`` states; none for 0."""
    if delay == 0:
        return ct.nlsys(None, lambda t, x, u, params: np.array([u[0]]), inputs=[signal],
                        outputs=["u_app"], name=name, dt=Ts)

    def updfcn(t, x, u, params):
        return np.concatenate((x[1:], [u[0]]))

    def outfcn(t, x, u, params):
        return np.array([x[0]])

    sys = ct.nlsys(updfcn, outfcn, inputs=[signal], outputs=["u_app"],
                   states=[f"u[{i}]" for i in range(delay)], name=name, dt=Ts)
    sys.x0 = np.zeros(delay)
    return sys


def _sensor(inputs, output, q, Ts, name):
    def outfcn(t, x, u, params):   # the measurement and its noise, added as numpy.sum adds them
        return np.array([quantize(float(u[0] + u[1] if len(u) == 2 else u[0]), q)])

    return ct.nlsys(None, outfcn, inputs=inputs, outputs=[output], name=name, dt=Ts)


def parts(scenario: Scenario) -> list[Part]:
    """The blocks of the sampled loop that have states, in the diagram's order.

    Parameters
    ----------
    scenario : Scenario
        A sampled loop's scenario.

    Returns
    -------
    list of Part
        The PI law, the torque observer (with ``sampling.observer``, in the
        modes that read ``T``), then (by mode) the compensator and the
        derivative filter, the delay line and the sampled plant (with the
        actuator's memory).

    Examples
    --------
    >>> from pwlcomp import PaperConfig, SamplingParams
    >>> cfg = PaperConfig(sampling=SamplingParams(1e-3))
    >>> [(p.name, p.states) for p in parts(Scenario(cfg, "pwl"))]
    [('pi', ['xi']), ('delay', ['u[0]']), ('plant', ['w', 'T_held'])]
    """
    cfg, comp, model = scenario.config, scenario.compensator, scenario.model
    s = sampling_of(cfg)
    out = [Part("pi", ["xi"], np.zeros(1), lambda: _pi_block(cfg))]
    observed = observes_T(cfg, scenario.mode)
    if observed:   # no torque sensor: the compensator reads the observer's T_hat
        out.append(Part("observer", list(OBSERVER_STATES), np.zeros(len(OBSERVER_STATES)),
                        lambda: torque_observer(cfg)))
    measured_T = "T_hat" if observed else "T_m"
    if comp is not None:
        mine = [Part(comp.block_name, comp.state_names(cfg, True), comp.initial_state(cfg, True),
                     lambda: comp.discrete_block(cfg, model, measured_T))]
        if comp.uses_filter(cfg, model):
            filt = Part("filter", ["z"], np.zeros(1), lambda: _filter_block(cfg))
            mine = [filt, *mine] if comp.filter_first else [*mine, filt]
        out += mine
    u_signal = "T_des" if comp is None else "u"
    out.append(Part("delay", [f"u[{i}]" for i in range(s.delay)], np.zeros(s.delay),
                    lambda: _delay_block(s.delay, s.Ts, u_signal)))
    nl = scenario.actuator
    out.append(Part("plant", _plant_states(nl), _plant_x0(nl),
                    lambda: _sampled_plant(cfg, nl, scenario.change)))
    return out


def diagram(scenario: Scenario, name: str | None = None):
    """The sampled loop of ``scenario`` as a discrete-time ``control.interconnect``.

    Parameters
    ----------
    scenario : Scenario
        A sampled loop's scenario.
    name : str, optional
        The system's name (default ``"sampled_<mode>"``).

    Returns
    -------
    control.InterconnectedSystem
        As :func:`sampled_loop` describes.
    """
    cfg, mode, noise = scenario.config, scenario.mode, scenario.noise
    disturbance, reference = scenario.disturbance, scenario.reference
    s = sampling_of(cfg)
    Ts = s.Ts
    blocks = [p.build() for p in parts(scenario)]
    u_signal = "T_des" if scenario.compensator is None else "u"
    noisy = noise is not None
    blocks.append(_sensor(["w", "n_w"] if noisy else ["w"], "w_m", s.w_quantum, Ts,
                          "sensor_w"))
    blocks.append(ct.summing_junction(inputs=["w_d", "-w_m"], output="e", name="error", dt=Ts))
    ignore_in, ignore_out = [], []
    if mode in MEASURES_T and not observes_T(cfg, mode):
        blocks.append(_sensor(["T_held", "n_T"] if noisy else ["T_held"], "T_m", s.T_quantum,
                              Ts, "sensor_T"))
    else:
        ignore_out.append("T_held")
        if noisy:
            ignore_out.append("n_T")
    if disturbance is None:
        ignore_in.append("T_d")
    else:
        blocks.append(signal_source(lambda t: [disturbance(t)], ["T_d"], "disturbance", dt=Ts))
    if noise is not None:
        blocks.append(signal_source(noise, ["n_w", "n_T"], "noise", dt=Ts))
    inputs = []
    if reference is None:
        inputs = ["w_d"]
    else:
        blocks.insert(0, signal_source(reference, ["w_d", "dw_d"], "reference", dt=Ts))
        ignore_out.append("dw_d")
    sys = ct.interconnect(
        blocks, inputs=inputs,
        outlist=["w", "error.w_d", "e", "T_des", u_signal, "T"],
        outputs=["w", "w_d", "e", "T_des", "u", "T"],
        ignore_inputs=ignore_in, ignore_outputs=ignore_out,
        name=name or f"sampled_{mode}", dt=Ts,
    )
    sys.x0 = initial_state(sys)
    sys.mode = mode
    return sys


def sampled_loop(config: PaperConfig, mode: str = "nn", reference=None, *, disturbance=None,
                 noise=None, actuator_change=None, inverse_model=None,
                 name: str | None = None):
    """The sampled-data loop as a discrete-time ``control.interconnect`` (``dt = Ts``).

    :func:`pwlcomp.closed_loop` builds it when ``config.sampling`` is set.

    Parameters
    ----------
    config : PaperConfig
        With ``sampling`` set.
    mode : str
        One of :data:`pwlcomp.MODES` (the paper's four and the two rivals).
        The loop.
    reference : None, str, Reference or callable
        ``None``: the loop's external input is ``w_d``; otherwise a reference
        block inside the loop, read at the sample instants.
    disturbance : callable, optional
        ``t -> T_d``, read at ``t_k`` and held.
    noise : MeasurementNoise, optional
        Added to the measurements at ``t_k``, before quantisation.
    actuator_change : ActuatorChange, optional
        From the first sample at or after ``actuator_change.time`` on.
    inverse_model : Nonlinearity, optional
        Mode ``"inverse"``: the assumed model; the true actuator by default.
    name : str, optional
        Name of the system (default ``"sampled_<mode>"``).

    Returns
    -------
    control.InterconnectedSystem
        Discrete-time, outputs ``w, w_d, e, T_des, u, T``; attribute ``x0``.

    Raises
    ------
    ValueError, TypeError
        As :class:`~pwlcomp.loops.scenario.Scenario`; a ``ValueError`` if
        ``config.sampling`` is not set.

    Examples
    --------
    >>> from pwlcomp import PaperConfig, SamplingParams
    >>> sys = sampled_loop(PaperConfig(sampling=SamplingParams(1e-3)), "pwl", "sine")
    >>> sys.dt, sys.state_labels
    (0.001, ['pi_xi', 'delay_u[0]', 'plant_w', 'plant_T_held'])
    """
    scenario = Scenario(as_config(config), mode, reference, disturbance, noise,
                        actuator_change, inverse_model)
    sampling_of(scenario.config)
    return diagram(scenario, name)


