"""The PI-only loop ``T = P(T_des)`` as a Lur'e system, and its simulation.

With ``w_d = 0`` (and ``T_d = 0``) the uncompensated loop is::

    σ = T_des ──▶ φ = P(·) ──▶ T ──▶ [lag] ──▶ plant ──▶ w ──▶ -C(s) ──▶ σ

    σ = -G(s) φ(σ),   G(s) = C(s) · L(s) · Pl(s)
    C(s) = Kp + Ki/s,   Pl(s) = 1 / (M s + B + Fv),   L(s) = Π 1/(τ_i s + 1)

a negative-feedback loop of the linear ``G`` (:func:`loop_transfer_function`)
and the actuator ``φ = P``. ``L`` is an optional chain of first-order lags
between actuator and plant (``actuator_lag``; none in the paper), there to
show configurations where the guarantees of :mod:`pwlcomp.analysis.absolute` fail
and the limit cycles of :mod:`pwlcomp.analysis.cycles` appear. What is left
out of ``G``, and why:

* the viscous friction ``Fv`` is linear and joins ``B``; the smooth Coulomb
  term ``Fc tanh(w / vs)`` is a second nonlinearity (of ``w``) and is
  *ignored* by the criteria (a result with it needs a multivariable
  criterion; it is passive, ``w T_f >= 0``). The results carry a note when
  ``Fc > 0``. The simulations here include it.
* the PI's feedforward ``f̂`` is zero at ``w_d = 0``; its robustifying
  ``v1 = robust_gain sgn(e)`` (0 by default) is another nonlinearity, also
  ignored with a note.

Why a loop of its own and not ``pwlcomp.closed_loop(cfg, "pwl")``
-----------------------------------------------------------------
Without lags, :func:`lure_loop` *is* the house's ``"pwl"`` loop (the tests
check that :func:`simulate_lure` and ``closed_loop(cfg, "pwl")`` agree to
1e-6 from the same state). The analysis needs three things the house's loop
and :func:`pwlcomp.simulate` do not offer: the added actuator lags (the
failing configurations), a start from an arbitrary state at ``w_d = 0``
(``simulate`` starts at rest and is driven by a reference), and runs of
hundreds of seconds that stop when the loop escapes (``blow_up``).
:func:`simulate_lure` writes the same right-hand side with the house's
kernels (``pi_output``, ``actuator_output``/``actuator_rate`` on the
actuator's kernel, ``plant_accel``) for ``solve_ivp``: about ten times faster
than ``input_output_response`` through the interconnection.
"""

from __future__ import annotations

import numbers

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

from .. import _validate as _v
from ..blocks.actuation import actuator as actuator_block
from ..blocks.pi import pi_controller, pi_output
from ..blocks.servo import plant as plant_block
from ..blocks.servo import plant_accel
from ..nonlinearity.kernels import actuator_output, actuator_rate
from ..params.loop import PIParams
from ..params.paper import PaperConfig, as_config

__all__ = ["loop_transfer_function", "lure_loop", "simulate_lure", "numden", "actuator_lags"]


# --------------------------------------------------------------------------
# the linear part
# --------------------------------------------------------------------------
def actuator_lags(actuator_lag) -> tuple[float, ...]:
    """``actuator_lag`` (None, a time constant or a sequence of them) as a tuple.

    Parameters
    ----------
    actuator_lag : None, float or sequence of float
        Time constants (s) of the first-order lags between actuator and
        plant: ``None`` for none, one real number, or a sequence of them.

    Returns
    -------
    tuple of float
        The time constants, in order (``()`` for ``None`` or an empty
        sequence).

    Raises
    ------
    TypeError, ValueError
        Naming ``actuator_lag`` (or ``actuator_lag[i]``): every time constant
        must be a finite real ``> 0``.
    """
    if actuator_lag is None:
        return ()
    if isinstance(actuator_lag, numbers.Real) and not isinstance(actuator_lag, bool):
        return (_v.real("actuator_lag", actuator_lag, positive=True),)
    return _v.real_sequence("actuator_lag", actuator_lag, positive=True)


def loop_transfer_function(config: PaperConfig | None = None, *,
                           actuator_lag=None) -> ct.TransferFunction:
    """``G(s) = (Kp s + Ki) / (s (M s + B + Fv)) · Π 1/(τ_i s + 1)``.

    The linear part of the Lur'e loop ``σ = -G φ(σ)`` (module docstring):
    from the actuator output ``T`` to the PI output ``T_des`` with the sign
    flipped.

    Parameters
    ----------
    config : PaperConfig, optional
        Plant and PI gains (the paper's by default); the viscous friction
        ``Fv`` is added to ``B``, the Coulomb part ignored.
    actuator_lag : float or sequence of float, optional
        Time constants (s, ``> 0``) of first-order lags between actuator and
        plant; none by default.

    Returns
    -------
    control.TransferFunction
        Named ``G``, input ``T``, output ``T_des``.

    Raises
    ------
    TypeError
        For a config that is not a PaperConfig.
    ValueError
        For a non-positive or non-finite time constant, or ``Kp = Ki = 0``
        (no loop).

    Examples
    --------
    >>> G = loop_transfer_function()
    >>> G.num[0][0].tolist(), G.den[0][0].tolist()
    ([0.3, 1.1], [0.015, 0.951, 0.0])
    """
    cfg = as_config(config)
    lags = actuator_lags(actuator_lag)
    Kp, Ki = cfg.pi.Kp, cfg.pi.Ki
    if Kp == 0.0 and Ki == 0.0:
        raise ValueError("the PI gains are Kp = Ki = 0: there is no loop to analyse")
    fr = cfg.plant.friction
    B = cfg.plant.B + (fr.viscous if fr is not None else 0.0)
    if Ki > 0.0:
        num, den = np.array([Kp, Ki]), np.array([cfg.plant.M, B, 0.0])
    else:
        num, den = np.array([Kp]), np.array([cfg.plant.M, B])
    for tau in lags:
        den = np.polymul(den, [tau, 1.0])
    return ct.tf(num, den, inputs="T", outputs="T_des", name="G")


def numden(G):
    """Numerator and denominator (highest power first) of a SISO transfer function.

    Parameters
    ----------
    G : control.TransferFunction or control.StateSpace
        A continuous-time SISO system (a state-space one is converted with
        ``control.ss2tf``).

    Returns
    -------
    num, den : numpy.ndarray
        The coefficients as floats, highest power first, leading zeros
        dropped.

    Raises
    ------
    TypeError
        For anything but a ``TransferFunction`` or ``StateSpace``.
    ValueError
        For a discrete-time, non-SISO, zero or improper ``G``.

    Examples
    --------
    >>> num, den = numden(ct.tf([0.0, 2.0], [1.0, 3.0]))
    >>> num.tolist(), den.tolist()
    ([2.0], [1.0, 3.0])
    """
    if not isinstance(G, ct.TransferFunction):
        if isinstance(G, ct.StateSpace):
            G = ct.ss2tf(G)
        else:
            raise TypeError(f"G must be a SISO control.TransferFunction, got {G!r}")
    if G.ninputs != 1 or G.noutputs != 1 or not G.isctime():
        raise ValueError(f"G must be a continuous-time SISO system, got {G!r}")
    num = np.trim_zeros(np.asarray(G.num[0][0], dtype=float), "f")
    den = np.trim_zeros(np.asarray(G.den[0][0], dtype=float), "f")
    if num.size == 0:
        raise ValueError("G is identically zero: there is no loop")
    if num.size > den.size:
        raise ValueError(f"G must be proper, got numerator degree {num.size - 1} > "
                         f"denominator degree {den.size - 1}")
    return num, den


# --------------------------------------------------------------------------
# simulation of the same loop
# --------------------------------------------------------------------------
def lure_loop(config: PaperConfig | None = None, *,
              actuator_lag=None) -> ct.InterconnectedSystem:
    """The PI-only loop (with its optional lags) built from pwlcomp's blocks.

    ::

        w_d ─▶(+)─ e ─▶[pi]─ T_des ─▶[actuator]─ T ─▶[lag]─ T_lag ─▶[plant]─┬─▶ w
               ▲-                                                          │
               └───────────────────────────────────────────────────────────┘

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (its PI feedforward is dropped: it is zero at
        ``w_d = 0`` and the analysis leaves it out).
    actuator_lag : float or sequence of float, optional
        Lag time constants; without them ``T`` drives the plant directly.

    Returns
    -------
    control.InterconnectedSystem
        Input ``w_d``; outputs ``w, T_des, T``; states named by block
        (``pi_xi``, ``actuator_m`` for a backlash, ``lag_x[i]``,
        ``plant_w``).

    Raises
    ------
    TypeError, ValueError
        For a bad config or lag.

    Examples
    --------
    >>> sys = lure_loop(actuator_lag=0.5)
    >>> sys.state_labels
    ['pi_xi', 'lag_x[0]', 'plant_w']
    """
    cfg = as_config(config)
    lags = actuator_lags(actuator_lag)
    pi = pi_controller(PIParams(Kp=cfg.pi.Kp, Ki=cfg.pi.Ki, robust_gain=cfg.pi.robust_gain,
                                delta=cfg.pi.delta), name="pi")
    act = actuator_block(cfg.actuator, input="T_des", name="actuator")
    pl = plant_block(cfg.plant, name="plant")
    err = ct.summing_junction(inputs=["w_d", "-w"], output="e", name="error")
    blocks = [err, pi, act]
    if lags:
        # x[i]' = (x[i-1] - x[i]) / tau_i with x[-1] = T: x[i] is the i-th lag's output
        n = len(lags)
        a = np.diag([-1.0 / tau for tau in lags]) + np.diag(
            [1.0 / tau for tau in lags[1:]], -1)
        b = np.zeros((n, 1))
        b[0, 0] = 1.0 / lags[0]
        c = np.zeros((1, n))
        c[0, -1] = 1.0
        lag = ct.ss(a, b, c, 0.0, inputs="T", outputs="T_lag", name="lag",
                    states=[f"x[{i}]" for i in range(n)])
        pl = ct.nlsys(pl.updfcn, pl.outfcn, inputs=["T_lag", "T_d"], outputs=["w"],
                      states=["w"], name="plant")
        blocks += [lag, pl]
    else:
        blocks.append(pl)
    return ct.interconnect(blocks, inputs=["w_d"], outputs=["w", "T_des", "T"],
                           ignore_inputs=["T_d"], name="lure_loop")


def _lure_equations(cfg: PaperConfig, lags: tuple[float, ...]):
    """``(outputs, rhs, state_names)`` of the loop, in :func:`lure_loop`'s state order.

    States ``[pi_xi, actuator memory..., lag_x..., plant_w]``; the actuator
    is evaluated from its kernel (any kind), its memory only if it has one.
    """
    Kp, Ki, rg, dl = cfg.pi.Kp, cfg.pi.Ki, cfg.pi.robust_gain, cfg.pi.delta
    M, B = cfg.plant.M, cfg.plant.B
    fr = cfg.plant.friction
    fc, fv, vs = (0.0, 0.0, 1.0) if fr is None else (fr.coulomb, fr.viscous,
                                                       fr.velocity_scale)
    act = cfg.actuator
    k = act.kernel()
    nm = act.nstates
    taus = np.asarray(lags, dtype=float)
    il = 1 + nm          # first lag state
    iw = il + len(lags)  # plant_w

    def outputs(x):
        e = -x[iw]
        T_des = pi_output(x[0], e, Kp, Ki, rg, dl)
        m = x[1] if nm else 0.0
        return e, T_des, actuator_output(k.kind, m, T_des, k.knots, k.values, k.slopes,
                                         k.params)

    def rhs(t, x):
        e, T_des, T = outputs(x)
        dx = np.empty_like(x)
        dx[0] = e
        if nm:
            dx[1] = actuator_rate(k.kind, x[1], T_des, k.knots, k.values, k.slopes, k.params)
        src = T
        for i in range(taus.size):
            dx[il + i] = (src - x[il + i]) / taus[i]
            src = x[il + i]
        dx[iw] = plant_accel(x[iw], src, 0.0, M, B, fc, fv, vs)
        return dx

    states = (["pi_xi"] + [f"actuator_{n}" for n in act.state_names]
              + [f"lag_x[{i}]" for i in range(taus.size)] + ["plant_w"])
    return outputs, rhs, states


def simulate_lure(config: PaperConfig | None = None, *, actuator_lag=None,
                  t_final: float = 100.0, xi0: float = 0.0, w0: float = 0.0,
                  n_points: int = 20001, rtol: float = 1e-8, atol: float = 1e-10,
                  blow_up: float = 1e6) -> ct.TimeResponseData:
    """Simulate the PI-only loop at ``w_d = 0`` from an initial state.

    The right-hand side is :func:`lure_loop`'s, written with the house's
    kernels (module docstring: why not ``pwlcomp.simulate``), integrated by
    ``scipy.integrate.solve_ivp`` (LSODA: the backlash's memory relaxes with
    its time constant of 1 ms, which is stiff next to cycles of seconds). A
    backlash is therefore pwlcomp's model, not the exact play: its reversals
    are late by at most ``time_constant``.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (its friction and ``robust_gain`` are included).
    actuator_lag : float or sequence of float, optional
        Lags between actuator and plant.
    t_final : float
        Horizon in s, ``> 0``.
    xi0, w0 : float
        Initial PI integral and velocity (``T_des(0) = Ki xi0 - Kp w0``);
        an actuator's memory starts at its ``initial_state()``.
    n_points : int
        Output samples, ``>= 2``.
    rtol, atol : float
        Solver tolerances.
    blow_up : float
        The run stops early (``diverged`` True) when ``|T_des|`` exceeds it.

    Returns
    -------
    control.TimeResponseData
        Outputs ``w, T_des, T``; states as :func:`lure_loop`; attributes
        ``diverged`` (bool) and ``t_stop``.

    Raises
    ------
    TypeError, ValueError
        For bad arguments.
    RuntimeError
        If the solver fails.

    Examples
    --------
    >>> r = simulate_lure(t_final=5.0, w0=1.0, n_points=51)
    >>> abs(float(r.outputs[0][-1])) < 0.05     # w decays
    True
    """
    cfg = as_config(config)
    lags = actuator_lags(actuator_lag)
    t_final = _v.real("t_final", t_final, positive=True)
    xi0 = _v.real("xi0", xi0)
    w0 = _v.real("w0", w0)
    n_points = _v.integer("n_points", n_points, minimum=2)
    blow_up = _v.real("blow_up", blow_up, positive=True)
    rtol = _v.real("rtol", rtol, positive=True)
    atol = _v.real("atol", atol, positive=True)
    outputs, rhs, states = _lure_equations(cfg, lags)

    def escape(t, x):
        return blow_up - abs(outputs(x)[1])
    escape.terminal = True  # type: ignore[attr-defined]  # solve_ivp reads it

    x0 = np.zeros(len(states))
    x0[0], x0[-1] = xi0, w0
    x0[1:1 + cfg.actuator.nstates] = cfg.actuator.initial_state()
    t_eval = np.linspace(0.0, t_final, n_points)
    sol = solve_ivp(rhs, (0.0, t_final), x0, method="LSODA", t_eval=t_eval, rtol=rtol,
                    atol=atol, events=escape)
    if sol.status < 0:
        raise RuntimeError(f"simulate_lure: the solver failed: {sol.message}")
    y = np.array([outputs(sol.y[:, k]) for k in range(sol.t.size)]).T.reshape(3, -1)
    resp = ct.TimeResponseData(
        sol.t, np.vstack([sol.y[-1], y[1], y[2]]), sol.y, np.zeros((1, sol.t.size)),
        issiso=False, output_labels=["w", "T_des", "T"], state_labels=states,
        input_labels=["w_d"], title="PI-only loop at w_d = 0", sysname="lure_loop",
        success=sol.success, message=sol.message)
    resp.diverged = bool(sol.status == 1)
    resp.t_stop = float(sol.t[-1]) if sol.t.size else 0.0
    return resp
