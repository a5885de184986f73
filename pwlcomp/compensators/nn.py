"""The NN compensator of the paper (Eqs. 24, 27, 32, 33): math and factory.

::

    e ──────┐
    w_d ────┤      ┌───────────────────────────────┐
    T_des ──┼─────▶│ u̇_hat = φ̂ (Eq. 27)            │──▶ u = u_hat
    dT_des ─┤      │ V̇, Ẇ   = tuning law (Eq. 33)  │
    T ──────┘      └───────────────────────────────┘

State layout (``1 + 6 L + (L + 1)`` entries, ``L = hidden``):
``[u_hat, V[0,0], V[0,1], ..., V[5,L-1], W[0], ..., W[L]]`` where ``V[i,j]``
joins input ``i`` of ``x_nn = [1, e, w_d, T̃, T, ‖Ẑ‖_F]`` to hidden node ``j``
and ``W[0]`` is the output bias (``σ̂ = [1, tanh(Vᵀ x_nn)]``).

The right-hand side :func:`nn_derivatives` is the one implementation of the
equations; both the block-diagram and the fused backends call it.
"""

from __future__ import annotations

import math
from enum import IntEnum

import control as ct
import numpy as np

from .._jit import compiled, jitable, known_size
from ..params.compensators import CompensatorParams
from ..params.paper import sampling_of
from .base import Compensator, remember_last
from .inner_loop import capped_gain

__all__ = [
    "NN_INPUTS",
    "nn_state_names",
    "nn_gains",
    "nn_initial_state",
    "nn_derivatives",
    "nn_derivatives_into",
    "G",
    "smooth_sign",
    "nn_compensator",
    "nn_state_size",
    "N_XNN",
    "nn_update_into",
    "NNCompensator",
    "NN",
]

#: names of the compensator block's inputs, in order
NN_INPUTS = ("e", "w_d", "T_des", "dT_des", "T")
#: length of x_nn = [1, e, w_d, T̃, T, ‖Ẑ‖_F], the network's input (V is N_XNN x L)
N_XNN = 6


@jitable
def nn_state_size(L):
    """Entries of the compensator state for ``L`` hidden nodes: ``u_hat``, V, W.

    Parameters
    ----------
    L : int
        Number of hidden nodes.

    Returns
    -------
    int
        ``1 + 6 L + (L + 1)`` (58 for the paper's ``L = 8``).
    """
    return 1 + N_XNN * L + L + 1


@jitable
def smooth_sign(x, delta):
    """``tanh(x / delta)``, or the exact ``sign(x)`` (0 at 0) when ``delta == 0``.

    Parameters
    ----------
    x : float
        The argument.
    delta : float
        Width of the smoothing, ``>= 0``.

    Returns
    -------
    float
        In ``[-1, 1]``.

    Examples
    --------
    >>> float(smooth_sign(-2.0, 0.0)), round(float(smooth_sign(0.01, 0.01)), 4)
    (-1.0, 0.7616)
    """
    if delta > 0.0:
        return math.tanh(x / delta)
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


#: the entries of the gain vector :func:`nn_derivatives` reads, by name
G = IntEnum("G", ["S", "Q", "k", "Kb", "KZ1", "KZ2", "KZ3", "ZM", "delta", "use_nn",
                  "use_robust", "T_lo", "T_hi"], start=0)


def nn_gains(p: CompensatorParams, T_range=None) -> np.ndarray:
    """Pack the gains as the float vector that :func:`nn_derivatives` reads (by :data:`G`).

    Parameters
    ----------
    p : CompensatorParams
        The compensator's gains and switches.
    T_range : (float, float), optional
        The actuator's achievable output range (``Nonlinearity.output_range``);
        with ``p.anti_windup`` the compensator asks for ``clip(T_des, T_lo,
        T_hi)`` instead of an unreachable ``T_des``. Unbounded by default (and
        ignored when ``p.anti_windup`` is off).

    Returns
    -------
    numpy.ndarray
        ``len(G)`` floats, in the order of :data:`G`: ``S, Q, k, Kb, KZ1, KZ2,
        KZ3, ZM, delta``, ``use_nn`` and ``use_robust`` as 1.0/0.0, and ``T_lo,
        T_hi``.

    Examples
    --------
    >>> g = nn_gains(CompensatorParams(), T_range=(-0.5, 0.5))
    >>> g.shape, g[-2:].tolist()
    ((13,), [-0.5, 0.5])
    """
    lo, hi = (-np.inf, np.inf) if T_range is None or not p.anti_windup else T_range
    values = {"S": p.S, "Q": p.Q, "k": p.k, "Kb": p.Kb, "KZ1": p.KZ1, "KZ2": p.KZ2,
              "KZ3": p.KZ3, "ZM": p.ZM, "delta": p.delta, "use_nn": float(p.use_nn),
              "use_robust": float(p.use_robust), "T_lo": float(lo), "T_hi": float(hi)}
    out = np.empty(len(G))
    for name, member in G.__members__.items():
        out[member] = values[name]
    return out


@jitable
def nn_derivatives_into(out, xc, e, w_d, T_des, dT_des, T, L, gains):
    """:func:`nn_derivatives` written into ``out`` (no allocation).

    Plain loops over scalars, in a fixed order, with ``math`` functions: the
    same operations, bit for bit, interpreted, compiled by numba, or in the
    exported C (:mod:`pwlcomp.export.c`).

    Parameters
    ----------
    out : numpy.ndarray
        Where the derivative is written, of the shape of ``xc``.
    xc : numpy.ndarray
        Compensator state, as for :func:`nn_derivatives`.
    e, w_d, T_des, dT_des, T : float
        The compensator's inputs, as for :func:`nn_derivatives`.
    L : int or tuple
        Number of hidden nodes (or a :func:`~pwlcomp._jit.size_type` of it, which a
        compiled caller compiles in: :func:`~pwlcomp._jit.known_size`).
    gains : numpy.ndarray
        From :func:`nn_gains`.
    """
    L = known_size(L)
    S = gains[G.S]
    Q = gains[G.Q]
    k = gains[G.k]
    use_nn = gains[G.use_nn] > 0.5
    nV = N_XNN * L
    # T̃, Eq. (17); anti-windup: only demand what the actuator can deliver
    Tt = min(max(T_des, gains[G.T_lo]), gains[G.T_hi]) - T
    ss = 0.0
    for i in range(1, 2 + nV + L):                 # ‖Ẑ‖_F over V and W
        ss += xc[i] * xc[i]
    Zn = math.sqrt(ss)
    xnn = (1.0, e, w_d, Tt, T, Zn)                  # NN input of Eq. (24)
    aT = abs(Tt)
    w0 = 1 + nV                                     # W[0], the output bias
    nn_out = 0.0                                    # use_nn off: no network term
    if use_nn:
        nn_out = xc[w0]                             # Ŵᵀσ̂ with σ̂ = [1, tanh(Vᵀ x_nn)]
        for j in range(L):
            a = 0.0
            for i in range(N_XNN):
                a += xnn[i] * xc[1 + i * L + j]
            h = math.tanh(a)
            nn_out += xc[w0 + 1 + j] * h
            out[w0 + 1 + j] = h                     # σ̂_j, until W's law overwrites it
    # robustifying term v2, Eq. (32), signs smoothed by tanh(·/delta)
    v2 = 0.0
    if gains[G.use_robust] > 0.5:
        s = smooth_sign(Tt, gains[G.delta])
        ae = abs(e)
        Zb = Zn + gains[G.ZM]
        v2 = (-gains[G.KZ1] * Zb * (Tt + ae * s) - gains[G.KZ2] * ae * s
              - gains[G.KZ3] * Zb * Zb * s)
    # φ̂, Eq. (27), before the weights' laws: the command waits on nothing else
    out[0] = gains[G.Kb] * Tt + dT_des - nn_out - v2
    if use_nn:                                      # tuning law, Eq. (33)
        for j in range(L):
            h = out[w0 + 1 + j]
            for i in range(N_XNN):
                v = 1 + i * L + j
                out[v] = -Q * aT * xnn[i] * h - k * Q * aT * xc[v]
            out[w0 + 1 + j] = -S * h * Tt - k * S * aT * xc[w0 + 1 + j]
        out[w0] = -S * Tt - k * S * aT * xc[w0]
    else:
        for i in range(1, 2 + nV + L):
            out[i] = 0.0


@jitable(nrt=True)
def nn_derivatives(xc, e, w_d, T_des, dT_des, T, L, gains):
    """Right-hand side of the compensator: ``d/dt [u_hat, V, W]``.

    Parameters
    ----------
    xc : ndarray, shape (nn_state_size(L),)
        Compensator state (layout in the module docstring).
    e, w_d, T_des, dT_des, T : float
        Tracking error, reference, desired actuator output, its filtered
        derivative and the measured actuator output.
    L : int
        Number of hidden nodes.
    gains : ndarray
        From :func:`nn_gains`.

    Returns
    -------
    numpy.ndarray
        The derivative of every state, same layout as ``xc``: ``φ̂`` of
        Eq. (27) first, then the tuning law (33) for ``V`` and ``W`` (zero
        when ``use_nn`` is off).
    """
    out = np.empty(xc.shape[0])
    nn_derivatives_into(out, xc, e, w_d, T_des, dT_des, T, L, gains)
    return out


def nn_state_names(hidden: int) -> list[str]:
    """``['u_hat', 'V[0,0]', ..., 'V[5,L-1]', 'W[0]', ..., 'W[L]']``.

    Parameters
    ----------
    hidden : int
        Number of hidden nodes ``L``.

    Returns
    -------
    list of str
        :func:`nn_state_size` names, in the order of the state vector.

    Examples
    --------
    >>> names = nn_state_names(2)
    >>> len(names), names[:3], names[-1]
    (16, ['u_hat', 'V[0,0]', 'V[0,1]'], 'W[2]')
    """
    names = ["u_hat"]
    names += [f"V[{i},{j}]" for i in range(N_XNN) for j in range(hidden)]
    names += [f"W[{k}]" for k in range(hidden + 1)]
    return names


def nn_initial_state(p: CompensatorParams) -> np.ndarray:
    """``u_hat = 0``, ``V ~ U[-1, 1]`` from ``default_rng(seed)``, ``W = 0``.

    Parameters
    ----------
    p : CompensatorParams
        ``hidden`` and ``seed`` are used.

    Returns
    -------
    numpy.ndarray
        The initial compensator state, in the order of
        :func:`nn_state_names` (the same for the same seed).

    Examples
    --------
    >>> x0 = nn_initial_state(CompensatorParams(hidden=2))
    >>> x0.shape, float(x0[0]), bool(abs(x0[1:13]).max() <= 1), x0[13:].tolist()
    ((16,), 0.0, True, [0.0, 0.0, 0.0])
    """
    L = p.hidden
    V0 = np.random.default_rng(p.seed).uniform(-1.0, 1.0, size=(N_XNN, L))
    return np.concatenate(([0.0], V0.ravel(), np.zeros(L + 1)))


def nn_compensator(
    params: CompensatorParams | None = None, name: str = "nn", T_range=None
):
    """The adaptive NN compensator as a ``control.NonlinearIOSystem``.

    Parameters
    ----------
    params : CompensatorParams, optional
        Gains and options; the paper's values by default.
    name : str
        Block name (prefixes its states in an interconnection: ``nn_W[3]``).
    T_range : (float, float), optional
        The actuator's achievable output range, for the anti-windup of
        :func:`nn_gains`; unbounded by default.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``e, w_d, T_des, dT_des, T``; output ``u``; states ``u_hat``,
        ``V[i,j]``, ``W[k]``. The attribute ``x0`` holds the initial state of
        :func:`nn_initial_state` (``V`` random, seeded). ``control.interconnect``
        does not carry it into your own interconnection, and
        ``control.input_output_response`` starts from zero by default, which
        would silently zero the random weights: simulate a loop you wire
        yourself with ``X0=pwlcomp.initial_state(sys)``
        (:func:`pwlcomp.initial_state`).

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`~pwlcomp.CompensatorParams`.

    Examples
    --------
    >>> sys = nn_compensator()
    >>> sys.ninputs, sys.noutputs, sys.nstates
    (5, 1, 58)
    """
    p = CompensatorParams() if params is None else params
    if not isinstance(p, CompensatorParams):
        raise TypeError(f"params must be a CompensatorParams, got {p!r}")
    L = p.hidden
    gains = nn_gains(p, T_range)

    def updfcn(t, x, u, params):
        return nn_derivatives(
            np.asarray(x, dtype=float), u[0], u[1], u[2], u[3], u[4], L, gains
        )

    def outfcn(t, x, u, params):
        return np.array([x[0]])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=list(NN_INPUTS), outputs=["u"],
        states=nn_state_names(L), name=name,
    )
    sys.x0 = nn_initial_state(p)
    return sys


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
    L : int or tuple
        Number of hidden nodes (or a :func:`~pwlcomp._jit.size_type` of it, which a
        compiled caller compiles in: :func:`~pwlcomp._jit.known_size`).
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


class NNCompensator(Compensator):
    """The paper's NN compensator, mode ``"nn"`` (block ``nn``).

    Continuous: :func:`nn_compensator`. Sampled: every state one forward Euler
    step of :func:`nn_derivatives_into` (:func:`nn_update_into`, capped with
    ``SamplingParams(method="capped")``); the command is the *updated*
    ``u_hat`` (returning the old one would add a second sample of delay to the
    inner torque loop).
    """

    mode = "nn"
    block_name = "nn"

    def state_names(self, config, sampled=False):
        return nn_state_names(config.compensator.hidden)

    def initial_state(self, config, sampled=False):
        return nn_initial_state(config.compensator)

    def block(self, config, model):
        return nn_compensator(config.compensator, name=self.block_name,
                              T_range=config.actuator.output_range)

    def discrete_block(self, config, model, measured_T="T_m"):
        s, p = sampling_of(config), config.compensator
        Ts, L = s.Ts, p.hidden
        cap = (capped_gain(config.actuator, s.delay, s.Ts, s.observer_tau)
               if s.method == "capped" else 0.0)
        gains = nn_gains(p, T_range=config.actuator.output_range)

        update = compiled(nn_update_into)

        @remember_last
        def step(x, u):
            xn = np.empty(x.shape[0])
            u_k = update(xn, x, u[0], u[1], u[2], u[3], u[4], L, gains, Ts, cap,
                         np.empty(x.shape[0]))
            return xn, u_k

        def updfcn(t, x, u, params):
            return step(x, u)[0]

        def outfcn(t, x, u, params):
            return np.array([step(x, u)[1]])

        sys = ct.nlsys(updfcn, outfcn, inputs=list(NN_INPUTS[:-1]) + [measured_T],
                       outputs=["u"], states=self.state_names(config, True),
                       name=self.block_name, dt=Ts)
        sys.x0 = self.initial_state(config, True)
        return sys


#: the NN compensator (:class:`NNCompensator`)
NN = NNCompensator()
