"""Block factories: each returns a named ``control.NonlinearIOSystem``.

The equations live in the small ``*_rhs`` / ``*_output`` kernels below (and in
:mod:`pwlcomp.nonlinearity` / :mod:`pwlcomp.compensator`); the factories only
bind parameters by closure and name the signals. The fused backend calls the
same kernels. Every block carries its initial state as the attribute ``x0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import control as ct
import numpy as np

from ._jit import jitable
from .actuator_kernels import actuator_output, actuator_rate, inverse_output
from .nonlinearity import IDEAL, Nonlinearity, check_actuator, check_inverse_kernel
from .params import FilterParams, PIParams, PlantParams

__all__ = [
    "plant",
    "pi_controller",
    "derivative_filter",
    "actuator",
    "inverse_actuator",
    "signal_source",
    "inverse_rate_scale",
    "initial_state",
    "plant_accel",
    "friction_torque",
    "pi_output",
    "filter_output",
    "filter_rate",
    "feedforward_torque",
]


# --------------------------------------------------------------------------
# kernels (pure; shared with the fused backend)
# --------------------------------------------------------------------------
@jitable
def friction_torque(w, coulomb, viscous, vs):
    """``T_f(w) = Fc tanh(w / vs) + Fv w`` (smooth Coulomb + viscous).

    Parameters
    ----------
    w : float
        Velocity.
    coulomb, viscous, vs : float
        ``Fc``, ``Fv`` and the velocity scale of :class:`~pwlcomp.Friction`.

    Returns
    -------
    float
        The friction torque.
    """
    return coulomb * np.tanh(w / vs) + viscous * w


@jitable
def plant_accel(w, T, T_d, M, B, coulomb, viscous, vs):
    """``dw/dt`` from ``M dw/dt + B w + T_f(w) + T_d = T`` (Eq. 7).

    Parameters
    ----------
    w : float
        Velocity (the plant's state).
    T : float
        Actuator torque.
    T_d : float
        Load disturbance.
    M, B : float
        Inertia and damping (:class:`~pwlcomp.PlantParams`).
    coulomb, viscous, vs : float
        Friction parameters, as for :func:`friction_torque` (zeros and 1 for
        no friction).

    Returns
    -------
    float
        ``(T - B w - T_f(w) - T_d) / M``.
    """
    return (T - B * w - friction_torque(w, coulomb, viscous, vs) - T_d) / M


@jitable
def pi_output(xi, e, Kp, Ki, robust_gain, delta):
    """``T_des = Kp e + Ki xi + robust_gain sgn(e)`` (Eq. 10, v1 of Eq. 11).

    ``xi`` is the integral of ``e``; the sign is ``tanh(e / delta)``
    (exact for ``delta == 0``). The feedforward ``f̂`` is added by the caller.

    Parameters
    ----------
    xi : float
        The integral of ``e`` (the PI block's state).
    e : float
        Tracking error.
    Kp, Ki : float
        PI gains.
    robust_gain : float
        Gain of the sign term (0: none).
    delta : float
        Width of the smooth sign, ``>= 0``.

    Returns
    -------
    float
        ``T_des`` without feedforward.
    """
    out = Kp * e + Ki * xi
    if robust_gain > 0.0:
        if delta > 0.0:
            out += robust_gain * np.tanh(e / delta)
        else:
            out += robust_gain * np.sign(e)
    return out


@jitable
def filter_output(z, T_des, pole, gain):
    """Output of ``gain s/(s+pole)`` realised as ``ż = T_des - pole z``.

    Parameters
    ----------
    z : float
        The filter's state.
    T_des : float
        Its input.
    pole, gain : float
        As in :class:`~pwlcomp.FilterParams`.

    Returns
    -------
    float
        ``dT_des = gain (T_des - pole z)``.
    """
    return gain * (T_des - pole * z)


@jitable
def filter_rate(z, T_des, pole):
    """State equation of the derivative filter: ``ż = T_des - pole z``.

    Parameters
    ----------
    z : float
        The filter's state.
    T_des : float
        Its input.
    pole : float
        The filter's pole.

    Returns
    -------
    float
        ``ż``.
    """
    return T_des - pole * z


@jitable
def feedforward_torque(w_d, dw_d, M, B, coulomb, viscous, vs):
    """``f̂ = M ẇ_d + B w_d + T_f(w_d)`` of Eq. (9), from a plant model.

    Parameters
    ----------
    w_d, dw_d : float
        Reference velocity and its derivative.
    M, B : float
        The model's inertia and damping.
    coulomb, viscous, vs : float
        The model's friction, as for :func:`friction_torque`.

    Returns
    -------
    float
        ``f̂``.
    """
    return M * dw_d + B * w_d + friction_torque(w_d, coulomb, viscous, vs)


def _friction_args(p: PlantParams) -> tuple[float, float, float]:
    f = p.friction
    return (0.0, 0.0, 1.0) if f is None else (f.coulomb, f.viscous, f.velocity_scale)


# --------------------------------------------------------------------------
# factories
# --------------------------------------------------------------------------
def plant(params: PlantParams | None = None, name: str = "plant"):
    """Velocity servo ``M ẇ + B w + T_f(w) + T_d = T``.

    ::

        T ───▶┌────────┐
              │ plant  │──▶ w (= θ̇)
        T_d ─▶└────────┘

    Parameters
    ----------
    params : PlantParams, optional
        ``M``, ``B`` and the friction model; the paper's values by default.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``T, T_d``; output ``w``; state ``w``.

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`~pwlcomp.PlantParams`.

    Examples
    --------
    >>> sys = plant()
    >>> float(sys.dynamics(0, [0.0], [0.951, 0.0])[0])   # (T - B w)/M, w = 0
    63.4
    """
    p = _check(params, PlantParams, "params")
    M, B = p.M, p.B
    fc, fv, vs = _friction_args(p)

    def updfcn(t, x, u, params):
        return np.array([plant_accel(x[0], u[0], u[1], M, B, fc, fv, vs)])

    def outfcn(t, x, u, params):
        return np.array([x[0]])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=["T", "T_d"], outputs=["w"], states=["w"], name=name
    )
    sys.x0 = np.zeros(1)
    return sys


def pi_controller(
    params: PIParams | None = None,
    plant_model: PlantParams | None = None,
    name: str = "pi",
):
    """PI tracking law ``T_des = Kp e + Ki ∫e [+ f̂] [+ robust_gain sgn(e)]`` (Eqs. 10, 11).

    ::

        e ──────▶┌──────┐
        (w_d) ──▶│  PI  │──▶ T_des
        (dw_d) ─▶└──────┘

    Parameters
    ----------
    params : PIParams, optional
        Gains; with ``feedforward=True`` the block gains the inputs ``w_d``
        and ``dw_d`` and adds ``f̂ = M ẇ_d + B w_d + T_f(w_d)`` of Eq. (9).
    plant_model : PlantParams, optional
        The model behind ``f̂``; required when ``params.feedforward``.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``e`` (and ``w_d, dw_d``); output ``T_des``; state ``xi`` (∫e).

    Raises
    ------
    TypeError
        If ``params`` or ``plant_model`` is of the wrong type.
    ValueError
        If ``params.feedforward`` is set and ``plant_model`` is ``None``.
    """
    p = _check(params, PIParams, "params")
    Kp, Ki, rg, dl = p.Kp, p.Ki, p.robust_gain, p.delta
    inputs = ["e"]
    if p.feedforward:
        model = _check(plant_model, PlantParams, "plant_model", required=True)
        Mh, Bh = model.M, model.B
        fc, fv, vs = _friction_args(model)
        inputs += ["w_d", "dw_d"]

        def outfcn(t, x, u, params):
            fhat = feedforward_torque(u[1], u[2], Mh, Bh, fc, fv, vs)
            return np.array([pi_output(x[0], u[0], Kp, Ki, rg, dl) + fhat])
    else:

        def outfcn(t, x, u, params):
            return np.array([pi_output(x[0], u[0], Kp, Ki, rg, dl)])

    def updfcn(t, x, u, params):
        return np.array([u[0]])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=inputs, outputs=["T_des"], states=["xi"], name=name
    )
    sys.x0 = np.zeros(1)
    return sys


def derivative_filter(params: FilterParams | None = None, name: str = "filter"):
    """``dT_des = gain · s/(s + pole) · T_des``, the paper's ``s/(s+100)``.

    ::

        T_des ──▶┌ gain·s/(s+p) ┐──▶ dT_des

    With ``gain = pole`` the output is a unit-slope derivative below ``pole``
    rad/s; with the paper's literal ``gain = 1`` it is that derivative divided
    by ``pole``.

    Parameters
    ----------
    params : FilterParams, optional
        ``pole`` and ``gain``; the paper's ``s/(s+100)`` by default.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``T_des``; output ``dT_des``; state ``z``.

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`~pwlcomp.FilterParams`.

    Examples
    --------
    >>> sys = derivative_filter()
    >>> float(sys.output(0, [0.0], [1.0])[0])   # a step of T_des: gain * T_des at first
    1.0
    """
    p = _check(params, FilterParams, "params")
    pole, gain = p.pole, p.gain

    def updfcn(t, x, u, params):
        return np.array([filter_rate(x[0], u[0], pole)])

    def outfcn(t, x, u, params):
        return np.array([filter_output(x[0], u[0], pole, gain)])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=["T_des"], outputs=["dT_des"], states=["z"], name=name
    )
    sys.x0 = np.zeros(1)
    return sys


def actuator(
    nonlinearity: Nonlinearity | None = None,
    name: str = "actuator",
    input: str = "u",
    change=None,
):
    """The actuator ``T = P(u)`` as a block (static, or with its memory as states).

    ::

        u ──▶┌ P(·) ┐──▶ T

    Both backends compute the actuator from its :meth:`Nonlinearity.kernel
    <pwlcomp.Nonlinearity.kernel>` through
    :func:`~pwlcomp.actuator_kernels.actuator_output` and
    :func:`~pwlcomp.actuator_kernels.actuator_rate`.

    Parameters
    ----------
    nonlinearity : Nonlinearity, optional
        The actuator model; ``None`` is the ideal actuator ``T = u``.
    name : str
        Block name.
    input : str
        Name of the input signal (``"T_des"`` wires the actuator straight to
        the PI output in an implicit interconnection).
    change : pwlcomp.faults.ActuatorChange, optional
        From ``change.time`` on, the actuator is ``change.actuator``.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``u`` (or the name given as ``input``); output ``T``; the
        model's states (``m`` for backlash).

    Raises
    ------
    TypeError
        If ``nonlinearity`` is not a simulable :class:`~pwlcomp.Nonlinearity`.
    ValueError
        If ``change.actuator`` cannot replace the actuator mid-run (another
        kind of kernel or other states).

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> sys = actuator(PiecewiseLinear.from_paper())
    >>> float(sys.output(0, [], [1.0])[0])
    1.3
    """
    if nonlinearity is not None and not isinstance(nonlinearity, Nonlinearity):
        raise TypeError(f"nonlinearity must be a Nonlinearity or None, got {nonlinearity!r}")
    nl = IDEAL if nonlinearity is None else check_actuator("nonlinearity", nonlinearity)
    if change is not None:
        change.check_compatible(nl)
    before = nl.kernel()
    after = before if change is None else change.actuator.kernel()
    t_f = math.inf if change is None else change.time
    memory = nl.nstates > 0

    def updfcn(t, x, u, params):
        k = after if t >= t_f else before
        return np.array([actuator_rate(k.kind, x[0], u[0], k.knots, k.values, k.slopes,
                                       k.params)])

    def outfcn(t, x, u, params):
        k = after if t >= t_f else before
        m = x[0] if memory else 0.0
        return np.array([actuator_output(k.kind, m, u[0], k.knots, k.values, k.slopes,
                                         k.params)])

    sys = ct.NonlinearIOSystem(
        updfcn if memory else None, outfcn, inputs=[input], outputs=["T"],
        states=list(nl.state_names) if memory else None, name=name,
    )
    sys.x0 = nl.initial_state()
    return sys


def inverse_actuator(
    model: Nonlinearity, name: str = "inverse", filter: FilterParams | None = None,
    dt: float = 0,
):
    """A fixed inverse ``u = P̂⁻¹(T_des)`` of an assumed actuator model.

    For a static model this is its (right-)inverse map. For a model whose
    inverse needs the direction of the demand (``model.inverse_needs_rate``:
    backlash, ``u = T_des/m + (width/2) sgn(dT_des/dt)``) the block also takes
    ``dT_des`` from the derivative filter, whose ``FilterParams`` (``filter``)
    rescale it to a unit-slope derivative.

    Parameters
    ----------
    model : Nonlinearity
        The assumed actuator model (its :meth:`~Nonlinearity.inverse_kernel`).
    name : str
        Block name.
    filter : FilterParams, optional
        The derivative filter feeding ``dT_des`` (the paper's by default).
    dt : float
        The block's timebase: 0 (continuous) or the sample time of a sampled
        loop (the block is static either way).

    Returns
    -------
    control.NonlinearIOSystem
        Input ``T_des`` (and ``dT_des`` when the inverse needs the rate);
        output ``u``.

    Raises
    ------
    TypeError
        If ``model`` is not a simulable actuator or has no inverse, or
        ``filter`` is not a :class:`~pwlcomp.FilterParams`.

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> inv = inverse_actuator(PiecewiseLinear.from_paper())
    >>> round(float(inv.output(0, [], [1.3])[0]), 12)
    1.0
    """
    model = check_actuator("model", model)
    k = check_inverse_kernel(model)
    fp = _check(filter, FilterParams, "filter")
    scale = inverse_rate_scale(fp)
    uses_rate = model.inverse_needs_rate

    def outfcn(t, x, u, params):
        rate = scale * u[1] if uses_rate else 0.0
        return np.array([inverse_output(k.kind, u[0], rate, k.knots, k.values, k.slopes,
                                        k.params)])

    inputs = ["T_des", "dT_des"] if uses_rate else ["T_des"]
    sys = ct.NonlinearIOSystem(None, outfcn, inputs=inputs, outputs=["u"], name=name, dt=dt)
    sys.x0 = np.zeros(0)
    return sys


def inverse_rate_scale(fp: FilterParams) -> float:
    """``pole / gain``: turns the derivative filter's output into ``dT_des/dt``.

    Parameters
    ----------
    fp : FilterParams
        The filter ``gain·s/(s + pole)``.

    Returns
    -------
    float
        The factor on the filter's output.
    """
    return fp.pole / fp.gain


def signal_source(
    func: Callable[[float], Sequence[float]], outputs: Sequence[str], name: str,
    dt: float = 0,
):
    """A block with no input whose outputs are ``func(t)`` (references, disturbances).

    Evaluating a signal inside the loop keeps its edges sharp: the solver sees
    the true discontinuity instead of a linear interpolation between samples.

    Parameters
    ----------
    func : callable
        ``t -> values``, one value per output (a sequence or array of
        ``len(outputs)`` numbers); a pure function of ``t``, since the solver
        evaluates it at trial times in any order.
    outputs : sequence of str
        The output signals' names.
    name : str
        Block name.
    dt : float
        python-control's time base: ``0`` (the default) for a continuous-time
        block, a sample time for a discrete-time one (a sampled loop's
        reference), whose output is then ``func`` at the sample instants.

    Returns
    -------
    control.NonlinearIOSystem
        No input and no state; the outputs ``outputs``.

    Examples
    --------
    >>> src = signal_source(lambda t: (t, 2.0 * t), ["a", "b"], "src")
    >>> src.output(1.5, [], []).tolist()
    [1.5, 3.0]
    """
    outputs = list(outputs)

    def outfcn(t, x, u, params):
        return np.asarray(func(t), dtype=float).reshape(len(outputs))

    sys = ct.NonlinearIOSystem(None, outfcn, inputs=0, outputs=outputs, name=name, dt=dt)
    sys.x0 = np.zeros(0)
    return sys


def _check(value, kind, name, required=False):
    if value is None:
        if required:
            raise ValueError(f"{name} is required here, got None")
        return kind()
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {value!r}")
    return value


def initial_state(sys) -> np.ndarray:
    """The initial state of any system built from pwlcomp's blocks (a new array).

    ``control.interconnect`` keeps its subsystems but not their initial
    states, and ``control.input_output_response`` starts from zero by default,
    which silently zeroes the NN's random initial weights. This walks the
    interconnection (nested ones too): a pwlcomp block contributes its
    initial state (the NN's weights, a backlash's memory), any other block
    zeros. Pass the result as ``X0``.

    Parameters
    ----------
    sys : control.InputOutputSystem
        A pwlcomp block, a loop from :func:`closed_loop`, or your own
        ``control.interconnect`` of blocks.

    Returns
    -------
    numpy.ndarray
        ``sys.nstates`` values, in the order of ``sys.state_labels``.

    Raises
    ------
    ValueError
        If the blocks' initial states do not add up to ``sys.nstates`` (a
        block whose ``x0`` has the wrong length).

    Examples
    --------
    >>> import control as ct
    >>> from pwlcomp import CompensatorParams, nn_compensator, nn_initial_state
    >>> nn = nn_compensator()
    >>> mine = ct.interconnect([nn], inputs=list(nn.input_labels), outputs=["u"])
    >>> bool(np.array_equal(initial_state(mine), nn_initial_state(CompensatorParams())))
    True
    """
    subsystems = getattr(sys, "syslist", None)
    if subsystems is not None:
        parts = [initial_state(s) for s in subsystems]
        x0 = np.concatenate(parts) if parts else np.zeros(0)
    else:
        x0 = np.asarray(getattr(sys, "x0", np.zeros(sys.nstates)), dtype=float).reshape(-1)
    if x0.shape[0] != sys.nstates:
        raise ValueError(f"initial_state: {sys.name} has {sys.nstates} states but its "
                         f"blocks give {x0.shape[0]} initial values")
    return np.array(x0, dtype=float)
