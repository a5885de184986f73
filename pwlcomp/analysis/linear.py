"""The linearised PI-only loop, segment by segment, and the report of ``pwlcomp analyze``.

Linear analysis
---------------
The actuator ``P`` is piecewise linear, so a single linearisation at the
origin is not the whole story: ``control.linearize`` takes a one-sided finite
difference and, at the kink ``u = 0``, silently returns the slope on one side.
:func:`segment_loops` therefore builds, for every segment slope ``m``, the
loop ``PI -> T = m·T_des -> plant`` from the same python-control blocks the
simulations use (:func:`pwlcomp.pi_controller`, :func:`pwlcomp.actuator`
with ``PiecewiseLinear((), (m,))``, :func:`pwlcomp.plant`) and linearises it
with ``control.linearize``. Poles, damping, margins, bandwidth and step
figures then come from python-control's own ``poles``, ``damp``,
``stability_margins``, ``bandwidth`` and ``step_info``.

Only the PI law ``Kp e + Ki ∫e`` is linearised: the optional feedforward
``f̂`` and the robustifying ``v1`` of :class:`~pwlcomp.PIParams` are left out
(the first is an exogenous input, the second a sign function). Without
friction the closed-loop characteristic polynomial is
``M s² + (B + Kp m) s + Ki m``; with friction the plant is linearised at
``w = 0``, where the smooth Coulomb term adds ``Fc / velocity_scale`` to ``B``.

Theorem 2's conditions and bounds are :mod:`pwlcomp.analysis.theorem`'s.
"""

from __future__ import annotations

import copy
import math
import warnings

import control as ct
import numpy as np

from .. import _validate as _v
from ..blocks.actuation import actuator as actuator_block
from ..blocks.pi import pi_controller
from ..blocks.servo import plant as plant_block
from ..nonlinearity import PiecewiseLinear
from ..params.loop import PIParams
from ..params.paper import PaperConfig, as_config
from ._freqpoly import omega_scale
from .absolute import absolute_stability
from .cycles import (
    harmonic_caveat,
    phase_crossovers,
    predict_limit_cycles,
    real_negative_everywhere,
)
from .lure import loop_transfer_function, numden
from .theorem import theorem2

__all__ = [
    "MAX_ANALYZED_SLOPES",
    "FREQUENCY_RANGE",
    "analyzed_slopes",
    "segment_loops",
    "analyze_segment",
    "analyze",
    "sector_report",
    "limit_cycle_report",
    "beyond_linearisation_text",
]


#: most distinct segment slopes :func:`analyze` (and ``pwlcomp analyze --plot``)
#: linearises: each costs a linearisation, margins and a step response, about 0.07 s
#: (measured, 2-core machine), so 64 take about 5 s; segments with equal slopes share
#: one analysis (they are the same linear loop). A 3 000-breakpoint actuator with
#: 3 001 different slopes would take about 4 min: it is refused, with this number.
MAX_ANALYZED_SLOPES = 64
#: seconds per analysed slope (measured), for that message
_SECONDS_PER_SLOPE = 0.07


def analyzed_slopes(config: PaperConfig | None) -> list[float]:
    """The distinct segment slopes of the actuator, in order, as :func:`analyze` sees them.

    Parameters
    ----------
    config : PaperConfig or None

    Returns
    -------
    list of float

    Raises
    ------
    ValueError
        If there are more than :data:`MAX_ANALYZED_SLOPES` of them (the message
        says how long they would take, and how to analyse chosen slopes).

    Examples
    --------
    >>> analyzed_slopes(PaperConfig(actuator=PiecewiseLinear((-1.0, 1.0), (2.0, 1.0, 2.0))))
    [2.0, 1.0]
    """
    cfg = as_config(config)
    segments = cfg.actuator.segments
    slopes = list(dict.fromkeys(float(m) for _, _, m in segments))
    if len(slopes) > MAX_ANALYZED_SLOPES:
        seconds = len(slopes) * _SECONDS_PER_SLOPE
        took = f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min"
        raise ValueError(
            f"config.actuator has {len(segments)} segments with {len(slopes)} distinct "
            f"slopes; analyze linearises the loop once per distinct slope, at most "
            f"{MAX_ANALYZED_SLOPES} (about {_SECONDS_PER_SLOPE:g} s each: these would take "
            f"about {took}); analyse chosen slopes "
            "with pwlcomp.analysis.linear.analyze_segment(config, m)")
    return slopes


def segment_loops(config: PaperConfig | None, slope: float):
    """The PI-only loop with actuator gain ``slope``, linearised by python-control.

    Parameters
    ----------
    config : PaperConfig or None
        Plant and PI gains (the paper's by default).
    slope : float
        Actuator slope ``m >= 0`` of one segment (0: a flat segment, e.g. a
        dead zone, where the loop is open).

    Returns
    -------
    open_loop : control.StateSpace
        ``e -> w`` (the loop transfer function ``L = m C P``).
    closed_loop : control.StateSpace
        ``w_d -> [w, T_des]`` with ``e = w_d - w``. With ``Ki = 0`` both are
        first order: the PI block's integrator state, which then feeds
        nothing, is removed (exactly).

    Raises
    ------
    TypeError, ValueError
        For a wrong config or a negative (or non-finite) slope.

    Examples
    --------
    >>> ol, cl = segment_loops(None, 1.0)
    >>> sorted(np.round(np.real(cl.poles()), 3))
    [np.float64(-82.511), np.float64(-0.889)]
    """
    cfg = as_config(config)
    m = _v.real("slope", slope, nonnegative=True)
    pi = pi_controller(PIParams(Kp=cfg.pi.Kp, Ki=cfg.pi.Ki), name="pi")
    if m > 0:
        act = actuator_block(PiecewiseLinear((), (m,)), input="T_des", name="actuator")
    else:  # a flat segment: T = 0 (PiecewiseLinear needs slopes > 0)
        act = ct.nlsys(None, lambda t, x, u, params: np.zeros(1), inputs=["T_des"],
                       outputs=["T"], name="actuator")
    pl = plant_block(cfg.plant, name="plant")
    err = ct.summing_junction(inputs=["w_d", "-w"], output="e", name="error")
    tag = f"m{m:g}".replace(".", "p").replace("-", "_").replace("+", "")  # no '.' in names
    ol = ct.interconnect(
        [pi, act, pl], inputs=["e"], outputs=["w"], ignore_inputs=["T_d"],
        name=f"open_loop_{tag}",
    )
    cl = ct.interconnect(
        [err, pi, act, pl], inputs=["w_d"], outputs=["w", "T_des"],
        ignore_inputs=["T_d"], name=f"closed_loop_{tag}",
    )
    ol_lin = ct.linearize(ol, np.zeros(ol.nstates), [0.0], copy_names=True,
                          name=ol.name)
    cl_lin = ct.linearize(cl, np.zeros(cl.nstates), [0.0], copy_names=True,
                          name=cl.name)
    if cfg.pi.Ki == 0:  # a P-only loop: the integral of e feeds nothing
        return _without_state(ol_lin, "pi_xi"), _without_state(cl_lin, "pi_xi")
    return ol_lin, cl_lin


def _without_state(lin, name):
    """``lin`` without a state that drives nothing (its column of A and C is zero).

    With ``Ki = 0`` the PI block's ``xi = ∫e`` is integrated but never used: it
    would stay in the linearisation as a pole at 0 (uncontrollable from the loop's
    output's point of view, unobservable), make the loop look marginally stable
    and its step response never settle. Removing it is exact: what is left is the
    first-order P loop ``M ẇ + (B + m Kp) w = m Kp w_d``.
    """
    i = lin.state_labels.index(name)
    keep = [j for j in range(lin.nstates) if j != i]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (lin.A, lin.B, lin.C, lin.D))
    if np.any(A[keep, i]) or np.any(C[:, i]):  # pragma: no cover - Ki = 0 guarantees it
        raise RuntimeError(f"state {name!r} drives the loop; it cannot be dropped")
    return ct.ss(A[np.ix_(keep, keep)], B[keep, :], C[:, keep], D, name=lin.name,
                 inputs=lin.input_labels, outputs=lin.output_labels,
                 states=[lin.state_labels[j] for j in keep])


def _num(x):
    """A plain float (inf and nan kept; the JSON writer maps them to null)."""
    return float(x)


def analyze_segment(config: PaperConfig | None, slope: float) -> dict:
    """Linear figures of the PI loop with actuator gain ``slope``.

    Parameters
    ----------
    config : PaperConfig or None
        The configuration (paper's by default).
    slope : float
        The segment slope ``m``.

    Returns
    -------
    dict
        ``slope``; ``poles`` as ``[[re, im], ...]`` (closed loop ``w_d -> w``);
        ``natural_frequency`` (rad/s) and ``damping`` per pole (``ct.damp``);
        ``stable``; ``gain_margin`` (absolute; ``inf`` when the phase never
        crosses -180°), ``phase_margin_deg``, ``phase_crossover`` and
        ``gain_crossover`` (rad/s; ``nan`` when there is none); ``bandwidth``
        (rad/s, -3 dB of the closed loop); ``step`` (``ct.step_info`` of
        ``w_d -> w``: rise/settling times in s, overshoot in %, ...). A flat
        segment (``slope = 0``) has only its poles, ``stable`` and a ``note``
        (the loop is open); the other figures are ``nan`` or empty. A P-only
        loop (``Ki = 0``) is analysed as the first-order loop it is (the unused
        integrator state is dropped, :func:`segment_loops`), with a ``note``.

    Raises
    ------
    TypeError, ValueError
        For a wrong config or a negative (or non-finite) slope.

    Examples
    --------
    >>> d = analyze_segment(None, 2.0)
    >>> d["stable"], round(d["phase_margin_deg"], 1)
    (True, 126.4)
    """
    m = _v.real("slope", slope, nonnegative=True)
    cfg = as_config(config)
    with np.errstate(all="ignore"):  # an overflow is found below, and named
        ol, cl = segment_loops(cfg, m)
    cl_w = cl[0, 0]
    _check_finite(cfg, m, cl_w)
    if m == 0:
        poles = ct.poles(cl_w)
        nan = float("nan")
        return {
            "slope": m,
            "poles": [[float(p.real), float(p.imag)] for p in np.sort_complex(poles)],
            "natural_frequency": [], "damping": [],
            "stable": bool(np.all(np.real(poles) < 0)),
            "gain_margin": nan, "phase_margin_deg": nan, "phase_crossover": nan,
            "gain_crossover": nan, "bandwidth": nan, "step": {},
            "note": "flat segment: the actuator passes nothing, the loop is open",
        }
    poles = ct.poles(cl_w)
    poles = poles[np.lexsort((np.imag(poles), np.real(poles)))]
    with np.errstate(all="ignore"):  # |p| overflowing: a damping of nan (null), not a word
        wn, zeta, pd = ct.damp(cl_w, doprint=False)
    order = np.lexsort((np.imag(pd), np.real(pd)))
    failed: list[str] = []
    nan = float("nan")
    margins = _figure("margins", failed, lambda: ct.stability_margins(ol), (nan,) * 6)
    gm, pm, _sm, wpc, wgc, _wms = margins
    info = _figure("step response", failed, lambda: ct.step_info(cl_w), {})
    out = {
        "slope": m,
        "poles": [[float(p.real), float(p.imag)] for p in poles],
        "natural_frequency": [float(wn[i]) for i in order],
        "damping": [float(zeta[i]) for i in order],
        "stable": bool(np.all(np.real(poles) < 0)),
        "gain_margin": _num(gm),
        "phase_margin_deg": _num(pm),
        "phase_crossover": _num(wpc),
        "gain_crossover": _num(wgc),
        "bandwidth": _num(_figure("bandwidth", failed, lambda: ct.bandwidth(cl_w), nan)),
        "step": {k: float(v) for k, v in info.items()},
    }
    notes = []
    if failed:
        rates = np.abs(np.real(poles[np.real(poles) != 0]))
        span = (f"; its poles' decay rates span {rates.min():.3g} to {rates.max():.3g} 1/s"
                if rates.size else "")
        notes.append(f"python-control could not compute the {', '.join(failed)} of this "
                     f"loop (null here; {_keys(cfg)}, slope {m:g}{span})")
    if cfg.pi.Ki == 0:
        notes.append(f"P-only (Ki = 0): a first-order loop whose step settles at "
                     f"{float(np.real(ct.dcgain(cl_w))):.3g}, not 1 (no integral action)")
    if notes:
        out["note"] = "; ".join(notes)
    return out


def _figure(name: str, failed: list, compute, default):
    """``compute()``, or ``default`` (with ``name`` added to ``failed``) where
    python-control or scipy cannot evaluate the figure for this loop (a root
    search that finds no bracket, polynomial roots of overflowing coefficients, a
    step response too slow or fast for its time grid) or it comes out not finite."""
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            value = compute()
    except (ValueError, IndexError, ZeroDivisionError, FloatingPointError):
        failed.append(name)
        return default
    if isinstance(value, dict) and not all(np.isfinite(v) for v in value.values()):
        failed.append(name)  # step_info's NaN settling time of a loop that never settles
        return default
    return value


#: the frequencies (rad/s) between which analyze evaluates a loop: its frequency grids
#: reach 1e4 beyond the poles, in ω² (1e100 -> 1e208, well inside the float range)
FREQUENCY_RANGE = (1e-100, 1e100)


def _keys(cfg) -> str:
    """The configuration values the PI loop's coefficients come from, for a message."""
    p, pi = cfg.plant, cfg.pi
    fr = "" if p.friction is None else (
        f", plant.friction viscous = {p.friction.viscous:g}, coulomb = {p.friction.coulomb:g}"
        f", velocity_scale = {p.friction.velocity_scale:g}")
    return f"plant.M = {p.M:g}, plant.B = {p.B:g}{fr}, pi.Kp = {pi.Kp:g}, pi.Ki = {pi.Ki:g}"


def _check_magnitudes(cfg, slopes) -> None:
    """Refuse, naming the keys, a loop whose coefficients overflow or whose poles lie
    outside :data:`FREQUENCY_RANGE` (numpy's and python-control's polynomial roots and
    frequency grids then fail with messages about arrays, not about the config)."""
    p, pi = cfg.plant, cfg.pi
    B = p.B
    if p.friction is not None:  # linearised at w = 0, as segment_loops' plant
        B += p.friction.viscous + p.friction.coulomb / p.friction.velocity_scale
    lo, hi = FREQUENCY_RANGE
    for m in slopes:
        with np.errstate(all="ignore"):
            c = np.array([p.M, B + m * pi.Kp, m * pi.Ki])
            monic = c / c[0]  # what the roots are computed from
        if not (np.isfinite(c).all() and np.isfinite(monic).all()):
            raise ValueError(f"the PI loop with actuator slope {m:g} has coefficients beyond "
                             f"the float range (from {_keys(cfg)}: a product of them "
                             "overflows); analyze cannot linearise it")
        rates = np.abs(np.roots(np.trim_zeros(c, "b")))
        if rates.size and not (lo <= rates.min() and rates.max() <= hi):
            bad = rates.max() if rates.max() > hi else rates.min()
            raise ValueError(f"the PI loop with actuator slope {m:g} has a pole at "
                             f"|s| = {bad:.3g} rad/s (from {_keys(cfg)}); analyze evaluates "
                             f"loops between {lo:g} and {hi:g} rad/s: bring these values "
                             "closer together")


def _check_finite(cfg, m, system) -> None:
    """Refuse a linearisation whose coefficients left the float range, naming the keys."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (system.A, system.B, system.C,
                                                         system.D))
    if all(np.isfinite(x).all() for x in (A, B, C, D)):
        return
    raise ValueError(
        f"the PI loop with actuator slope {m:g} has coefficients beyond the float range "
        f"(from {_keys(cfg)}: a product or quotient of them overflows); analyze cannot "
        "linearise it")


def analyze(config: PaperConfig | None = None, *, theta_d: float = 1.0,
            eps_N: float = 0.0) -> dict:
    """Everything ``pwlcomp analyze`` reports.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (paper's by default).
    theta_d, eps_N : float
        Passed to :func:`theorem2`.

    Returns
    -------
    dict
        ``segments``: one :func:`analyze_segment` dict per actuator segment,
        left to right, each with its ``u_low``/``u_high`` (``±inf`` at the
        ends); ``origin_linearization``: the slope ``control.linearize``
        reports for the true actuator at ``u = 0`` (``None`` for an actuator
        with memory); ``theorem2``: see :func:`theorem2`; ``sector``: the
        absolute-stability verdicts, :func:`sector_report`;
        ``limit_cycles``: the describing-function prediction,
        :func:`limit_cycle_report`. Values may be ``inf``/``nan`` (written as
        JSON ``null``).

    Raises
    ------
    ValueError
        For an actuator with more than :data:`MAX_ANALYZED_SLOPES` distinct
        segment slopes (:func:`analyzed_slopes`), or a loop whose coefficients
        overflow or whose poles lie outside :data:`FREQUENCY_RANGE` (the message
        names the configuration values). A figure python-control cannot compute
        for a valid but extreme loop (a step response that never settles on its
        grid, a bandwidth beyond its search) is ``nan`` with a ``note`` instead.

    Examples
    --------
    >>> [s["slope"] for s in analyze()["segments"]]
    [0.5, 0.7, 1.0, 2.0]
    """
    cfg = as_config(config)
    slopes = analyzed_slopes(cfg)
    _check_magnitudes(cfg, slopes)
    by_slope = {m: analyze_segment(cfg, m) for m in slopes}
    segments = []
    for i, (lo, hi, m) in enumerate(cfg.actuator.segments):
        d = {"index": i, "u_low": float(lo), "u_high": float(hi)}
        d.update(copy.deepcopy(by_slope[float(m)]))  # equal slopes: the same loop
        segments.append(d)
    origin = None
    if cfg.actuator.nstates == 0:  # a static map: what one linearisation at 0 sees
        lin = ct.linearize(actuator_block(cfg.actuator, name="actuator"), [], [0.0])
        origin = {
            "slope": float(lin.D[0, 0]),
            "note": "control.linearize at u = 0 returns one side's slope only",
        }
    return {
        "segments": segments,
        "origin_linearization": origin,
        "theorem2": theorem2(cfg, theta_d=theta_d, eps_N=eps_N),
        "sector": sector_report(cfg),
        "limit_cycles": limit_cycle_report(cfg),
    }


def sector_report(config: PaperConfig | None = None) -> dict:
    """The ``sector`` object of ``pwlcomp analyze``: is the loop stable for every map?

    :func:`pwlcomp.analysis.absolute_stability` of the PI-only loop (no
    added lag), flattened: the actuator's sector next to the verdicts.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (paper's by default).

    Returns
    -------
    dict (JSON-ready; ``None`` for infinite or not applicable)
        ``m_min``, ``m_max`` (the sector of ``P(u)/u``; ``None`` without
        one: a backlash, a map that is zero everywhere), ``slope_min``,
        ``slope_max``, ``static``, ``open_sector``, ``zero_interval``,
        ``note``; ``circle``, ``popov`` (each with ``holds``: True, False, or
        ``None`` where the criterion does not apply, then a ``reason``);
        ``guaranteed_sector`` (``{"lower", "upper", "lower_open"}``, upper
        ``None`` = unbounded; ``None`` when nothing is guaranteed);
        ``popov_from_zero``; ``notes``.

    Examples
    --------
    >>> s = sector_report()
    >>> s["m_min"], s["m_max"], s["circle"]["holds"], s["popov"]["holds"]
    (0.5, 2.0, True, True)
    >>> s["guaranteed_sector"]
    {'lower': 0.5, 'upper': None, 'lower_open': False}
    """
    r = absolute_stability(as_config(config))
    out = dict(r["sector"])
    out.update({k: r[k] for k in ("circle", "popov", "guaranteed_sector", "popov_from_zero",
                                  "notes")})
    return out


def limit_cycle_report(config: PaperConfig | None = None) -> dict:
    """The ``limit_cycles`` object of ``pwlcomp analyze``: cycles predicted, and why (not).

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (paper's by default).

    Returns
    -------
    dict (JSON-ready)
        ``predicted``: :func:`pwlcomp.analysis.predict_limit_cycles` (a list,
        empty when none is predicted); ``phase_crossovers`` (rad/s, where
        ``G(jω)`` is real and negative); ``phase_range_deg`` (the range of
        ``arg G(jω)`` over 10 decades around the loop's poles and zeros);
        ``note``: the reason in one sentence; ``caveat``: ``None``, or where a
        predicted cycle lies outside the describing function's reliable regime
        (:func:`pwlcomp.analysis.cycles.harmonic_caveat`: a backlash without a
        lag, say), what that means.

    Examples
    --------
    >>> r = limit_cycle_report()
    >>> r["predicted"], r["phase_crossovers"], [round(p, 1) for p in r["phase_range_deg"]]
    ([], [], [-90.0, -27.0])
    """
    cfg = as_config(config)
    G = loop_transfer_function(cfg)
    cycles = predict_limit_cycles(cfg)
    crossings = phase_crossovers(G)
    num, den = numden(G)
    w = omega_scale(num, den) * np.logspace(-5.0, 5.0, 2001)
    phase = np.degrees(np.unwrap(np.angle(G(1j * w))))
    if real_negative_everywhere(G):  # -180° throughout: no crossover is isolated
        lin = segment_loops(cfg, 1.0)[1][0, 0]  # the ideal actuator's loop
        poles = ", ".join(f"{complex(p):.3g}" for p in ct.poles(lin))
        note = ("none isolated: G(jω) is real and negative at every frequency (its phase is "
                "-180° throughout: the PI loop without the actuator's nonlinearity is "
                f"undamped, poles {poles}), so the harmonic balance N(A) = -1/G(jω) holds on "
                "a continuum of amplitudes and frequencies: the loop oscillates at whatever "
                "amplitude it starts with (marginal stability), it has no isolated limit "
                "cycle")
    elif cycles:
        stable = sum(d["stable"] for d in cycles)
        note = f"{len(cycles)} predicted ({stable} stable by Loeb's criterion)"
    elif cfg.actuator._isstatic() and not crossings:
        note = ("none: a static map's describing function is real and positive, so a cycle "
                "needs G(jω) on the negative real axis, and the phase of G stays in "
                f"[{phase.min():.1f}°, {phase.max():.1f}°], never -180°")
    elif cfg.actuator._isstatic():
        note = ("none: at the phase crossover(s) the first-harmonic gain (at the bias the "
                "integrator sets) never reaches -1/G(jω)")
    else:
        note = ("none: the curve -1/N(A) of the actuator with memory never meets G(jω) "
                f"(the phase of G stays in [{phase.min():.1f}°, {phase.max():.1f}°]; a "
                "backlash's -1/N(A) has its phase in [-180°, -90°))")
    return {"predicted": cycles, "phase_crossovers": crossings,
            "phase_range_deg": [float(phase.min()), float(phase.max())], "note": note,
            "caveat": harmonic_caveat(G, cycles)}


def _g(x, spec=".4g") -> str:
    return "inf" if x is None or x == math.inf else format(x, spec)


def _verdict(d: dict, sector: str) -> str:
    if d.get("case") == "linear":  # a one-slope actuator: no sector to speak of
        return f"{'holds' if d['holds'] else 'fails'}: {d['reason']}"
    if d["holds"] is None:
        return f"does not apply: {d['reason']}"
    where = "" if d.get("frequency") is None else f" at w = {d['frequency']:.4g} rad/s"
    q = "" if d.get("q") in (None, 0.0) else f"q = {d['q']:.4g}, "
    if d["holds"]:
        return f"holds on {sector} ({q}margin {d['margin']:.4g}{where})"
    if d.get("margin") is None:
        return f"fails: {d['reason']}"
    return f"fails on {sector} (best {q}margin {d['margin']:.4g}{where})"


def beyond_linearisation_text(result: dict) -> str:
    """The text of ``pwlcomp analyze`` for its ``sector`` and ``limit_cycles`` objects.

    Parameters
    ----------
    result : dict
        From :func:`analyze`.

    Returns
    -------
    str
        A few lines, no final newline.

    Examples
    --------
    >>> print(beyond_linearisation_text(analyze()))  # doctest: +ELLIPSIS
    Beyond linearisation (the PI-only loop, every static map in the sector):
      sector of P(u)/u: [0.5, 2] (segment slopes 0.5 .. 2)
      circle criterion: holds on [0.5, 2] (margin 0.6667)
      Popov criterion: holds on [0.5, 2] (margin 0.6667)
      guaranteed globally stable for every static map in [0.5, inf)
    Limit cycles (describing function at the bias the integrator sets):
      none: a static map's describing function is real and positive, ...
    """
    s, lc = result["sector"], result["limit_cycles"]
    lines = ["Beyond linearisation (the PI-only loop, every static map in the sector):"]
    if s["m_min"] is None:
        lines.append(f"  sector: none ({s['note']})")
    else:
        sector = f"[{s['m_min']:.4g}, {s['m_max']:.4g}]"
        lines.append(f"  sector of P(u)/u: {sector} (segment slopes {s['slope_min']:.4g} .. "
                     f"{s['slope_max']:.4g})" + (f"; {s['note']}" if s["note"] else ""))
        lines.append(f"  circle criterion: {_verdict(s['circle'], sector)}")
        lines.append(f"  Popov criterion: {_verdict(s['popov'], sector)}")
        gs = s["guaranteed_sector"]
        if gs is not None:
            lo = "(" if gs["lower_open"] else "["
            lines.append(f"  guaranteed globally stable for every static map in {lo}"
                         f"{gs['lower']:.4g}, {_g(gs['upper'])})")
    lines += [f"  note: {n}" for n in s["notes"]]
    lines.append("Limit cycles (describing function at the bias the integrator sets):")
    lines.append(f"  {lc['note']}")
    for d in lc["predicted"]:
        lines.append(f"  A = {d['amplitude']:.4g} around {d['bias']:.4g}, w = "
                     f"{d['frequency']:.4g} rad/s (period {d['period']:.4g} s): "
                     f"{'stable' if d['stable'] else 'unstable'}")
    if lc.get("caveat"):
        lines.append(f"  caveat: {lc['caveat']}")
    return "\n".join(lines)
