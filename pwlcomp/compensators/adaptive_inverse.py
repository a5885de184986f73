"""The rival compensator ``"adaptive_inverse"``: an inverse whose slopes are learnt online.

It sits where the NN compensator sits and, like it, uses the measured actuator
output ``T``: the parametric adaptive inverse of a piecewise-linear actuator
in the style of Tao and Kokotović (*Adaptive Control of Systems with
Actuator and Sensor Nonlinearities*, Wiley 1996, ch. 4-5: an inverse of the
nonlinearity's parametrised model, the parameters updated by a
gradient/Lyapunov law with projection). The breakpoints are known, the slopes
are not. With the regressor ``φ_j(u) = clip(u, a_j, b_j) - clip(0, a_j, b_j)``
(the signed length of ``[0, u]`` in segment ``j = [a_j, b_j]``) the actuator
is linear in its slopes: ``T = P(u) = θᵀφ(u)``. The command is the inverse of
the estimated map, ``u = P̂⁻¹(T_c)`` (:func:`adaptive_inverse_output`), and
the estimates follow the normalised least-squares law on the prediction error
of the *measured* output (Ioannou and Sun, *Robust Adaptive Control*,
Prentice Hall 1996, sec. 4.3.5 and, for the projection, 4.4),

    ε = T - θ̂ᵀφ(u),   N = 1 + φᵀPφ,   θ̂̇ = Proj(γ P φ ε / N),   Ṗ = -γ P φ φᵀ P / N,

with ``P(0) = I``, the rate ``γ`` (``AdaptiveInverseParams.gain``, 1/s: the
normalised law adapts at about ``γ`` per second) and the projection onto the
box ``[m_min, m_max]`` in the metric of ``P`` (a bound that the update would
cross removes that direction, ``τ - P e_j e_jᵀ τ / P_jj``, and ``P`` is then
held). With ``θ̃ = θ - θ̂``, ``ε = θ̃ᵀφ`` and ``V = θ̃ᵀ P⁻¹ θ̃ / γ``
(``d(P⁻¹)/dt = γ φφᵀ/N``) give ``V̇ = -ε²/N <= 0`` without projection (tested
by finite differences), and the projection only lowers it when the true slopes
lie in the box: the estimates never move away from the true slopes, and they
converge to them on the segments ``u`` keeps visiting (persistent excitation).
Since ``P`` only shrinks, the estimates stop following a slope that changes late
(wear). It assumes: a static, continuous, increasing map with ``P(0) = 0``,
known breakpoints, true slopes inside ``[m_min, m_max]``; a dead zone (slope 0)
or a saturation violates the last, a backlash the first (its one "segment" is
its slope: the inverse then ignores the play).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import compiled, jitable
from ..nonlinearity.kernels import pwl_map
from ..params.compensators import AdaptiveInverseParams
from ..params.paper import PaperConfig, sampling_of
from .base import Compensator, remember_last
from .common import _positive_slopes
from .inner_loop import MARGIN

__all__ = [
    "adaptive_rate",
    "adaptive_knots",
    "adaptive_bounds",
    "adaptive_initial_state",
    "adaptive_regressor",
    "adaptive_map_values",
    "adaptive_inverse_output",
    "adaptive_rates_into",
    "adaptive_state_names",
    "adaptive_inverse_compensator", "AdaptiveInverse", "ADAPTIVE_INVERSE", "adaptive_update_into"]


# --------------------------------------------------------------------------
# adaptive inverse
# --------------------------------------------------------------------------
def adaptive_rate(config: PaperConfig) -> float:
    """``γ``: ``AdaptiveInverseParams.gain``, capped at ``0.7 / Ts`` in a sampled loop.

    Forward Euler of the normalised law moves ``θ̂`` by at most ``Ts γ`` of
    the prediction error per sample along ``Pφ``; below 1 it cannot overshoot.

    Parameters
    ----------
    config : PaperConfig

    Returns
    -------
    float
    """
    g = config.adaptive_inverse.gain
    return g if config.sampling is None else min(g, MARGIN / config.sampling.Ts)


def adaptive_knots(config: PaperConfig) -> np.ndarray:
    """The known breakpoints of the actuator model (``u``-edges between its segments).

    Parameters
    ----------
    config : PaperConfig

    Returns
    -------
    numpy.ndarray
    """
    edges = [hi for _, hi, _ in config.actuator.segments[:-1]]
    return np.array(edges, dtype=float)


def adaptive_bounds(config: PaperConfig) -> tuple[float, float]:
    """``(m_min, m_max)`` of the projection: configured, or half/twice the model's slopes.

    Parameters
    ----------
    config : PaperConfig

    Returns
    -------
    (float, float)

    Raises
    ------
    ValueError
        If the bounds that result do not satisfy ``0 < m_min < m_max``.
    """
    p: AdaptiveInverseParams = config.adaptive_inverse
    s = _positive_slopes(config.actuator)
    lo = 0.5 * min(s) if p.slope_min is None else p.slope_min
    hi = 2.0 * max(s) if p.slope_max is None else p.slope_max
    if not 0 < lo < hi:
        src = {"slope_min": (f"{lo!r}" if p.slope_min is not None else
                             f"{lo!r} (not set: half the actuator's smallest slope, {min(s):g})"),
               "slope_max": (f"{hi!r}" if p.slope_max is not None else
                             f"{hi!r} (not set: twice the actuator's largest slope, {max(s):g})")}
        raise ValueError(f"AdaptiveInverseParams: the slope bounds must satisfy 0 < slope_min < "
                         f"slope_max, got slope_min = {src['slope_min']}, slope_max = "
                         f"{src['slope_max']}; set the other bound too")
    return lo, hi


def adaptive_initial_state(config: PaperConfig) -> np.ndarray:
    """``[θ̂₀, P₀]``: ``initial_slope`` (or ``sqrt(m_min m_max)``) on every segment, ``P₀ = I``.

    Parameters
    ----------
    config : PaperConfig
        Its ``adaptive_inverse`` settings and actuator model (the bounds of
        :func:`adaptive_bounds`, the segments of :func:`adaptive_knots`).

    Returns
    -------
    numpy.ndarray
        ``n + n²`` floats for ``n`` segments: ``θ̂₀`` (``n``), then ``P₀ = I``
        row-major.

    Raises
    ------
    ValueError
        If ``initial_slope`` lies outside ``[m_min, m_max]``, the bounds do
        not satisfy ``0 < m_min < m_max`` (:func:`adaptive_bounds`), or the
        actuator has no positive slope.

    Examples
    --------
    >>> x0 = adaptive_initial_state(PaperConfig())     # 4 segments, bounds (0.25, 4)
    >>> x0.shape, x0[:4].tolist(), x0[4:8].tolist()
    ((20,), [1.0, 1.0, 1.0, 1.0], [1.0, 0.0, 0.0, 0.0])
    """
    lo, hi = adaptive_bounds(config)
    m0 = config.adaptive_inverse.initial_slope
    m0 = math.sqrt(lo * hi) if m0 is None else m0
    if not lo <= m0 <= hi:
        raise ValueError(f"AdaptiveInverseParams.initial_slope = {m0!r} is outside the bounds "
                         f"[{lo!r}, {hi!r}]")
    n = len(adaptive_knots(config)) + 1
    return np.concatenate((np.full(n, m0), np.eye(n).ravel()))


@jitable
def adaptive_regressor(u, knots, out):
    """``φ(u)`` into ``out``: the signed length of ``[0, u]`` within each segment.

    ``φ_j(u) = clip(u, a_j, b_j) - clip(0, a_j, b_j)`` for segment ``j =
    [a_j, b_j]`` (``a_0 = -inf``, ``b_K = +inf``); the entries add up to
    ``u``, and ``θᵀφ(u)`` is the map of slopes ``θ`` with ``P(0) = 0``.

    Parameters
    ----------
    u : float
        The actuator's input.
    knots : numpy.ndarray
        The ``K`` breakpoints, increasing.
    out : numpy.ndarray
        Where ``φ`` is written, ``K + 1`` entries.

    Examples
    --------
    >>> knots, phi = np.array([-0.6, 0.0, 0.7]), np.empty(4)   # the paper's breakpoints
    >>> adaptive_regressor(-1.0, knots, phi)
    >>> phi.tolist()
    [-0.4, -0.6, 0.0, 0.0]
    """
    K = knots.shape[0]
    for j in range(K + 1):
        a = -np.inf if j == 0 else knots[j - 1]
        b = np.inf if j == K else knots[j]
        out[j] = min(max(u, a), b) - min(max(0.0, a), b)


@jitable
def adaptive_map_values(knots, theta, out):
    """``P̂`` at the knots, into ``out``: the integral from 0 of the estimated slopes.

    Parameters
    ----------
    knots : numpy.ndarray
        The ``K`` breakpoints, increasing.
    theta : numpy.ndarray
        The ``K + 1`` segment slopes, leftmost first.
    out : numpy.ndarray
        Where the ``K`` values are written: ``P̂(knots[i])`` of the
        continuous map with slopes ``theta`` and ``P̂(0) = 0``.

    Examples
    --------
    >>> knots, slopes = np.array([-0.6, 0.0, 0.7]), np.array([0.5, 0.7, 1.0, 2.0])
    >>> values = np.empty(3)
    >>> adaptive_map_values(knots, slopes, values)
    >>> values.tolist()                                        # the paper's map
    [-0.42, 0.0, 0.7]
    """
    K = knots.shape[0]
    j0 = np.searchsorted(knots, 0.0, side="right")     # segment j0 holds u = 0+
    for i in range(j0, K):
        out[i] = (theta[j0] * knots[i] if i == j0
                  else out[i - 1] + theta[i] * (knots[i] - knots[i - 1]))
    for i in range(j0 - 1, -1, -1):
        out[i] = (theta[j0] * knots[i] if i == j0 - 1
                  else out[i + 1] - theta[i + 1] * (knots[i + 1] - knots[i]))


@jitable(nrt=True)
def adaptive_inverse_output(T_c, theta, knots, m_lo, m_hi):
    """``u = P̂⁻¹(T_c)``: the inverse of the estimated map, estimates clipped into the box.

    Parameters
    ----------
    T_c : float
        The output asked for (the clipped ``T_des``).
    theta : numpy.ndarray
        The estimated slopes ``θ̂``, ``len(knots) + 1`` of them; each is
        clipped to ``[m_lo, m_hi]`` before the map is inverted.
    knots : numpy.ndarray
        The known breakpoints, increasing.
    m_lo, m_hi : float
        The projection's bounds, ``0 < m_lo < m_hi``.

    Returns
    -------
    float
        The command ``u`` with ``P̂(u) = T_c`` (a ``numpy.float64``).

    Examples
    --------
    >>> knots, slopes = np.array([-0.6, 0.0, 0.7]), np.array([0.5, 0.7, 1.0, 2.0])
    >>> float(adaptive_inverse_output(1.3, slopes, knots, 0.25, 4.0))   # P(1) = 1.3
    1.0
    """
    n = theta.shape[0]
    tc = np.empty(n)
    inv = np.empty(n)
    for j in range(n):
        tc[j] = min(max(theta[j], m_lo), m_hi)
        inv[j] = 1.0 / tc[j]
    values = np.empty(knots.shape[0])
    adaptive_map_values(knots, tc, values)
    return pwl_map(T_c, values, knots, inv)


@jitable(nrt=True)
def adaptive_rates_into(out, state, u, T, knots, gamma, m_lo, m_hi):
    """``d/dt [θ̂, P]`` into ``out``: least squares with projection (module docstring).

    ``state = [θ̂ (n), P (n x n, row-major)]``.

    With ``φ = φ(u)`` (:func:`adaptive_regressor`), ``ε = T - θ̂ᵀφ`` and
    ``N = 1 + φᵀPφ``: ``θ̂̇ = γ P φ ε / N``, then projected bound by bound
    (in index order): where ``θ̂_j <= m_lo`` and ``θ̂̇_j < 0``, or ``θ̂_j >=
    m_hi`` and ``θ̂̇_j > 0``, column ``j`` of ``P`` times ``θ̂̇_j / P_jj`` is
    subtracted from ``θ̂̇`` (which sets ``θ̂̇_j`` to 0). ``Ṗ = -γ (Pφ)(Pφ)ᵀ /
    N``, or zero when a bound was active. (With ``P`` held at ``I`` the
    ``θ̂`` law would be the plain normalised gradient; least squares was chosen
    because the regressor's components are strongly correlated: in the outer
    left segment ``φ`` also carries the full length of the inner one, and a
    gradient law corrected the inner slope instead, leaving the outer one near
    its start, 0.99 instead of 0.5 after 20 s of the sine, measured.)

    Parameters
    ----------
    out : numpy.ndarray
        Where ``d/dt [θ̂, P]`` is written, at least ``n + n²`` entries.
    state : numpy.ndarray
        ``[θ̂ (n), P (n²)]`` (further entries are not read).
    u : float
        The command that produced ``T`` (the regressor's input).
    T : float
        The measured actuator output.
    knots : numpy.ndarray
        The ``n - 1`` known breakpoints, increasing.
    gamma : float
        The adaptation gain ``γ`` (:func:`adaptive_rate`).
    m_lo, m_hi : float
        The projection's bounds (:func:`adaptive_bounds`).
    """
    n = knots.shape[0] + 1
    theta = state[:n]
    phi = np.empty(n)
    adaptive_regressor(u, knots, phi)
    Pphi = np.zeros(n)
    for i in range(n):
        for j in range(n):
            Pphi[i] += state[n + i * n + j] * phi[j]
    pred = 0.0
    norm = 1.0
    for j in range(n):
        pred += theta[j] * phi[j]
        norm += phi[j] * Pphi[j]
    eps = T - pred
    for i in range(n):
        out[i] = gamma * Pphi[i] * eps / norm    # τ = γ P φ ε / (1 + φᵀPφ)
    active = False
    for j in range(n):                           # the P-weighted projection, bound by bound
        if (theta[j] <= m_lo and out[j] < 0.0) or (theta[j] >= m_hi and out[j] > 0.0):
            active = True
            c = out[j] / state[n + j * n + j]
            for i in range(n):
                out[i] -= state[n + i * n + j] * c
    for i in range(n):
        for j in range(n):
            out[n + i * n + j] = 0.0 if active else -gamma * Pphi[i] * Pphi[j] / norm


def adaptive_state_names(n: int) -> list[str]:
    """``['theta[0]', ..., 'theta[n-1]', 'P[0,0]', ..., 'P[n-1,n-1]']``.

    Parameters
    ----------
    n : int
        Number of segments.

    Returns
    -------
    list of str
    """
    return [f"theta[{j}]" for j in range(n)] + [f"P[{i},{j}]" for i in range(n)
                                                 for j in range(n)]


def adaptive_inverse_compensator(config: PaperConfig, name: str = "adaptive"):
    """The adaptive inverse as a ``control.NonlinearIOSystem`` (continuous time).

    ::

        T_des ──▶┌──────────────────────────────────┐
        T ──────▶│ u = P̂⁻¹(T_c; θ̂),  θ̂̇ = Proj(...)  │──▶ u
                 └──────────────────────────────────┘

    Parameters
    ----------
    config : PaperConfig
        Its ``adaptive_inverse`` settings and the actuator model (its
        breakpoints, its output range, the default bounds).
    name : str
        Block name (states ``<name>_theta[j]``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``T_des, T``; output ``u``; states ``theta[j]`` and ``P[i,j]``.
    """
    import control as ct  # noqa: PLC0415 - blocks only

    knots = adaptive_knots(config)
    n = len(knots) + 1
    m_lo, m_hi = adaptive_bounds(config)
    gamma = adaptive_rate(config)
    lo, hi = config.actuator.output_range

    def command(x, u):
        return adaptive_inverse_output(min(max(u[0], lo), hi), np.asarray(x[:n], dtype=float),
                                       knots, m_lo, m_hi)

    def updfcn(t, x, u, params):
        x = np.asarray(x, dtype=float)
        rates = np.empty(x.shape[0])
        adaptive_rates_into(rates, x, command(x, u), u[1], knots, gamma, m_lo, m_hi)
        return rates

    def outfcn(t, x, u, params):
        return np.array([command(x, u)])

    x0 = adaptive_initial_state(config)
    sys = ct.NonlinearIOSystem(updfcn, outfcn, inputs=["T_des", "T"], outputs=["u"],
                               states=adaptive_state_names(n), name=name)
    sys.x0 = x0
    return sys


@jitable
def adaptive_update_into(xn, xc, T_des, T, knots, Ts, gamma, m_lo, m_hi, T_lo, T_hi, n, n_hist,
                         scratch):
    """The adaptive inverse's step; its state ``[θ̂ (n), P (n²), u_{k-1} ... u_{k-n_hist}]``.

    The measured ``T`` is the actuator output over the previous interval,
    produced by the command issued ``n_hist = delay + 1`` samples ago: that
    command is the regressor's ``u`` (the controller remembers what it sent).
    ``θ̂, P`` move one Euler step of :func:`adaptive_rates_into`; the command
    is the inverse with the updated estimates. Returns ``u``.

    The command is :func:`adaptive_inverse_output` of ``clip(T_des, T_lo,
    T_hi)`` with the updated ``θ̂``; it becomes the newest entry of the
    history, whose other entries move one place back (the oldest is dropped).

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
        (:func:`adaptive_knots`).
    Ts : float
        Sample time (s).
    gamma, m_lo, m_hi : float
        The adaptation rate and the slopes' bounds (:func:`adaptive_rate`,
        :func:`adaptive_bounds`).
    T_lo, T_hi : float
        The actuator's output range (``±inf`` when unbounded).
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
    adaptive_rates_into(scratch, xc, xc[m + n_hist - 1], T, knots, gamma, m_lo, m_hi)
    for i in range(m):
        xn[i] = xc[i] + Ts * scratch[i]
    u = adaptive_inverse_output(min(max(T_des, T_lo), T_hi), xn[:n], knots, m_lo, m_hi)
    for i in range(n_hist - 1, 0, -1):
        xn[m + i] = xc[m + i - 1]
    xn[m] = u
    return u


class AdaptiveInverse(Compensator):
    """The rival adaptive inverse, mode ``"adaptive_inverse"`` (block ``adaptive``).

    Continuous: :func:`adaptive_inverse_compensator`. Sampled
    (:func:`adaptive_update_into`): one Euler step of the estimates; the
    controller also remembers the ``delay + 1`` commands it sent
    (``u_sent[i]``, newest first), the oldest being the one the measured
    ``T`` answers. It reads no ``dT_des``.
    """

    mode = "adaptive_inverse"
    block_name = "adaptive"

    def uses_filter(self, config, model):
        return False

    def state_names(self, config, sampled=False):
        names = adaptive_state_names(len(adaptive_knots(config)) + 1)
        if sampled:
            names += [f"u_sent[{i}]" for i in range(sampling_of(config).delay + 1)]
        return names

    def initial_state(self, config, sampled=False):
        x0 = list(adaptive_initial_state(config))
        if sampled:
            x0 += [0.0] * (sampling_of(config).delay + 1)
        return np.array(x0, dtype=float)

    def block(self, config, model):
        return adaptive_inverse_compensator(config, name=self.block_name)

    def discrete_block(self, config, model, measured_T="T_m"):
        import control as ct  # noqa: PLC0415 - blocks only

        p = self.compiled_params(config, model)
        knots, n, n_hist = p["knots"], p["n_theta"], p["n_hist"]
        gamma, m_lo, m_hi = p["gamma"], p["m_lo"], p["m_hi"]
        Ts = sampling_of(config).Ts
        lo, hi = config.actuator.output_range

        update = compiled(adaptive_update_into)

        @remember_last
        def step(x, u):
            xn = np.empty(x.shape[0])
            u_k = update(xn, x, u[0], u[1], knots, Ts, gamma, m_lo, m_hi, lo, hi, n, n_hist,
                         np.empty(x.shape[0]))
            return xn, u_k

        sys = ct.nlsys(lambda t, x, u, params: step(x, u)[0],
                       lambda t, x, u, params: np.array([step(x, u)[1]]),
                       inputs=["T_des", measured_T], outputs=["u"],
                       states=self.state_names(config, True), name=self.block_name, dt=Ts)
        sys.x0 = self.initial_state(config, True)
        return sys

    def compiled_params(self, config, model):
        lo, hi = adaptive_bounds(config)
        knots = np.ascontiguousarray(adaptive_knots(config), dtype=float)
        return {"gamma": adaptive_rate(config), "m_lo": lo, "m_hi": hi, "knots": knots,
                "n_theta": len(knots) + 1,
                "n_hist": sampling_of(config).delay + 1 if config.sampled else 1}


#: the adaptive inverse (:class:`AdaptiveInverse`)
ADAPTIVE_INVERSE = AdaptiveInverse()
