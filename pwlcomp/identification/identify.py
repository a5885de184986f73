"""``identify_actuator``: from a log of ``u`` and ``T`` (or ``w``) to a fitted actuator."""

from __future__ import annotations

import contextlib

import numpy as np

from .fit import Candidate, fit_piecewise
from .result import ActuatorFit, coverage_warnings, weak_kink_warnings
from .zones import fit_dead_zone, fit_saturation

__all__ = ["identify_actuator", "fitted_pairs", "IdentificationError", "KINDS", "MIN_SAMPLES",
           "MAX_SEGMENTS", "BIC_EVIDENCE", "choose"]

#: the actuator kinds the fit can return
KINDS = ("PiecewiseLinear", "DeadZone", "Saturation")
#: the fewest samples accepted
MIN_SAMPLES = 50
#: the most segments a fit may have
MAX_SEGMENTS = 16
#: the BIC drop that counts as strong evidence for a richer model (Kass & Raftery 1995,
#: "Bayes factors", J. Am. Stat. Assoc. 90, sec. 3.2: a difference of 2 to 6 is "positive",
#: 6 to 10 "strong"): ``segments="auto"`` takes the simplest model within this of the least
BIC_EVIDENCE = 6.0
#: a fitted slope of exactly 0 in a PiecewiseLinear (which needs > 0) becomes this
#: fraction of its largest slope
SLOPE_FLOOR = 1e-6


class IdentificationError(RuntimeError):
    """No model of the kinds asked for could be fitted to the data."""


def _array(name: str, value, n: int | None = None) -> np.ndarray:
    from ._deps import _validate

    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a 1-d array of numbers, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a 1-d array of numbers, got {value!r:.80}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-d, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if len(bad):
        raise ValueError(f"{name}[{bad[0]}] must be finite, got {float(arr[bad[0]])!r}")
    if n is not None and len(arr) != n:
        raise ValueError(f"{name} must have as many samples as u ({n}), got {len(arr)}")
    _validate.integer(f"len({name})", len(arr), minimum=MIN_SAMPLES)
    return arr


def _options(segments, max_segments, kinds, seed, reconstruct):
    from ._deps import _validate as v
    from .torque import RECONSTRUCTIONS

    max_segments = v.integer("max_segments", max_segments, minimum=1, maximum=MAX_SEGMENTS)
    if not (isinstance(segments, str) and segments == "auto"):
        if isinstance(segments, str):
            raise ValueError(f"segments must be 'auto' or an integer, got {segments!r}")
        segments = v.integer("segments", segments, minimum=1, maximum=MAX_SEGMENTS)
    if isinstance(kinds, str) or not hasattr(kinds, "__iter__"):
        raise TypeError(f"kinds must be a sequence of kind names, got {kinds!r}")
    kinds = tuple(kinds)
    for k in kinds:
        v.choice("kind", k, KINDS)
    if not kinds or len(set(kinds)) != len(kinds):
        raise ValueError(f"kinds must name each of {', '.join(KINDS)} at most once, and at "
                         f"least one, got {kinds!r}")
    seed = v.integer("seed", seed, minimum=0)
    v.choice("reconstruct", reconstruct, RECONSTRUCTIONS)
    return segments, max_segments, kinds, seed


def fitted_pairs(u, T=None, *, w=None, dt=None, plant=None, reconstruct="auto"):
    """The ``(u, T)`` pairs that :func:`identify_actuator` fits, checked (for a figure).

    Parameters
    ----------
    u, T, w, dt, plant, reconstruct : object
        As for :func:`identify_actuator`.

    Returns
    -------
    u, T : numpy.ndarray
        The pairs: as given, or ``T`` reconstructed from ``w``.
    how : str
        ``"measured"``, ``"zoh"`` or ``"derivative (Savitzky-Golay, N samples)"``.
    notes : list of str
        What the reconstruction cannot tell (the scale set by ``B``).

    Raises
    ------
    TypeError, ValueError
        For a bad argument (the message names it).
    """
    from ._deps import _validate

    _validate.choice("reconstruct", reconstruct, ("auto", "zoh", "derivative"))
    return _pairs(u, T, w, dt, plant, reconstruct)


def _pairs(u, T, w, dt, plant, reconstruct):
    """The ``(u, T)`` pairs to fit, how ``T`` was found, and the warnings of that."""
    from ._deps import PlantParams, _validate

    if (T is None) == (w is None):
        raise ValueError("give exactly one of T (a torque log) and w (a speed log), got "
                         + ("both" if T is not None else "neither"))
    u = _array("u", u)
    if T is not None:
        if dt is not None or plant is not None:
            raise ValueError("dt and plant are for a speed log (w); with T give neither")
        return u, _array("T", T, len(u)), "measured", []
    w = _array("w", w, len(u))
    if dt is None:
        raise ValueError("dt is required with a speed log (w): the sample time in seconds")
    dt = _validate.real("dt", dt, positive=True)
    if plant is None:
        raise ValueError("plant is required with a speed log (w): PlantParams(M=..., B=...) "
                         "of the servo that was logged")
    _validate.instance("plant", plant, PlantParams)
    from .torque import torque_from_speed

    rec = torque_from_speed(u, w, dt, plant, reconstruct)
    note = (f"only P/B is identifiable from speed alone: every slope is scaled by the plant's "
            f"B = {plant.B:g} (an error in B is the same relative error in the slopes; the "
            f"breakpoints do not depend on it)")
    how = "zoh" if rec.method == "zoh" else f"derivative (Savitzky-Golay, {rec.window} samples)"
    return rec.u, rec.T, how, [note]


@contextlib.contextmanager
def _one_blas_thread():
    """BLAS on one thread: the fit's matrices are small, and a pool of OpenBLAS threads
    on a busy machine costs more than it gives."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a dependency; without it, no cap
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _candidates(u, T, segments, max_segments, kinds, seed):
    """Every model tried: the piecewise-linear fits by count, the dead zone, the saturation."""
    rng = np.random.default_rng(seed)
    counts = range(1, max_segments + 1) if segments == "auto" else [segments]
    pwl: dict[int, Candidate] = {}
    if KINDS[0] in kinds:  # PiecewiseLinear
        start: tuple[float, ...] = ()
        for K in (range(1, segments + 1) if segments != "auto" else counts):
            c = fit_piecewise(u, T, K, rng=rng, start=start)
            if c is None:
                break
            start = c.breakpoints
            if K in counts:
                pwl[K] = c
    others: dict[str, Candidate] = {}
    if segments in ("auto", 3):
        for kind, fit in (("DeadZone", fit_dead_zone), ("Saturation", fit_saturation)):
            c = fit(u, T) if kind in kinds else None
            if c is not None:
                others[kind] = c
    return pwl, others


def _actuator(c: Candidate, warnings: list[str]):
    """The pwlcomp actuator of a fitted candidate (a flat PiecewiseLinear slope floored)."""
    from ._deps import DeadZone, PiecewiseLinear, Saturation

    build = {"DeadZone": lambda: DeadZone(c.breakpoints[0], c.breakpoints[1], c.slopes[0],
                                          c.slopes[2]),
             "Saturation": lambda: Saturation(*c.breakpoints),
             "PiecewiseLinear": lambda: PiecewiseLinear(c.breakpoints,
                                                        _floored(c.slopes, warnings))}
    return build[c.kind]()


def _floored(slopes, warnings: list[str]) -> tuple[float, ...]:
    """``slopes`` with each 0 (a flat segment, which PiecewiseLinear refuses) raised to
    :data:`SLOPE_FLOOR` times the largest, and a warning for each."""
    floor = SLOPE_FLOOR * max(max(slopes), 1e-300)
    slopes = list(slopes)
    for i, s in enumerate(slopes):
        if not s > 0:
            slopes[i] = floor
            warnings.append(f"segment {i} is flat (its fitted slope is 0): PiecewiseLinear "
                            f"needs slopes > 0, so it is given {floor:.3g}; a dead zone or a "
                            f"saturation of another shape than pwlcomp's DeadZone/Saturation?")
    return tuple(slopes)


def identify_actuator(u, T=None, *, w=None, dt=None, plant=None, segments="auto",
                      max_segments=8, kinds=KINDS, seed=0, reconstruct="auto") -> ActuatorFit:
    """Fit the actuator's map ``T = P(u)`` to a log: breakpoints, slopes, their errors.

    From ``(u, T)`` pairs directly, or from a speed log ``(u, w)`` sampled every ``dt``
    seconds on the plant ``M w' + B w = T`` (``plant``): ``T`` is then reconstructed
    (:mod:`pwlcomp.identification.torque`), exactly for a command held over each sample
    (a staircase), by a zero-phase smoothing derivative for a smooth one. **Only P/B is
    identifiable from speed alone**: ``B`` sets the scale of every slope (5 % too high a
    ``B`` gives slopes 5 % too high and the same breakpoints), and the result says so.

    The map passes through the origin. ``segments="auto"`` chooses the number of
    segments by the BIC (2 parameters a segment) between 1 and ``max_segments``, and a
    dead zone (flat middle) or a saturation (flat outside, unit slope between its limits,
    as pwlcomp's :class:`~pwlcomp.Saturation`) when one explains the data better; a richer
    model is taken only on strong evidence, a BIC lower by more than :data:`BIC_EVIDENCE`
    (:func:`choose`). Nothing outside the range of ``u`` in the data is identified: no
    breakpoint is placed beyond it (at least ``max(5, 0.5 %)`` of the samples lie beyond
    the outer ones and between any two), the map extrapolates its outer slopes there, and
    the warnings say so; a kink whose standard error exceeds its distance to a neighbour
    is flagged as weak.

    Deterministic for a given ``seed``; BLAS runs on one thread during the fit.

    Parameters
    ----------
    u : array_like
        The command, at least :data:`MIN_SAMPLES` finite samples.
    T : array_like, optional
        The measured actuator output, one per ``u`` (a torque log).
    w : array_like, optional
        The measured speed, one per ``u`` (a speed log), instead of ``T``.
    dt : float, optional
        The sample time (s) of a speed log.
    plant : PlantParams, optional
        The plant of a speed log (its ``M``, ``B`` and friction).
    segments : 'auto' or int
        The number of segments, or ``'auto'`` (the BIC's choice).
    max_segments : int
        The most segments ``'auto'`` tries (at most :data:`MAX_SEGMENTS`).
    kinds : sequence of str
        The kinds to consider, among :data:`KINDS`; a dead zone and a saturation have
        3 segments.
    seed : int
        Seed of the random starts of the breakpoint search.
    reconstruct : {'auto', 'zoh', 'derivative'}
        How a speed log's ``T`` is found (``'auto'``: ``'zoh'`` when ``u`` repeats in at
        least half of the steps).

    Returns
    -------
    ActuatorFit
        The map (``.actuator``, accepted by ``PaperConfig(actuator=...)``), its standard
        errors, the range covered, the BIC of every count tried and the warnings.

    Raises
    ------
    TypeError, ValueError
        For a bad argument (the message names it), fewer than :data:`MIN_SAMPLES`
        samples, or a count of segments the data cannot hold.
    IdentificationError
        If no model of the kinds asked for can be fitted.

    Examples
    --------
    >>> import numpy as np
    >>> from pwlcomp import PiecewiseLinear
    >>> u = np.linspace(-2, 2, 400)
    >>> fit = identify_actuator(u, PiecewiseLinear((-0.5, 0.8), (0.5, 1.0, 2.0))(u))
    >>> fit.kind, fit.segments, np.round(fit.breakpoints, 6).tolist()
    ('PiecewiseLinear', 3, [-0.5, 0.8])
    """
    segments, max_segments, kinds, seed = _options(segments, max_segments, kinds, seed,
                                                   reconstruct)
    u, T, how, notes = _pairs(u, T, w, dt, plant, reconstruct)
    with _one_blas_thread():
        pwl, others = _candidates(u, T, segments, max_segments, kinds, seed)
    if segments != "auto" and not pwl and not others:
        raise ValueError(f"segments = {segments}: the data cannot hold {segments - 1} "
                         f"breakpoint(s) with enough samples around each (u in "
                         f"[{u.min():.3g}, {u.max():.3g}], {len(u)} samples)")
    pool = list(pwl.values()) + list(others.values())
    if not pool:
        raise IdentificationError(f"none of the kinds {', '.join(kinds)} could be fitted to "
                                  f"the data (u in [{u.min():.3g}, {u.max():.3g}])")
    best = choose(pool)
    return _result(best, u, T, pwl, others, how, notes, seed, segments, max_segments)


def choose(pool: list[Candidate]) -> Candidate:
    """The simplest candidate (fewest parameters) whose BIC is within :data:`BIC_EVIDENCE`
    of the least: a richer model is taken only on strong evidence.

    A kink the data barely reach can lower the BIC by a little on one noise draw and not
    on the next (the paper's kink at 0.7 in a closed-loop log that passes it by 0.005:
    a drop of 2.1 on one seed in ten); a kink the data do cover lowers it by hundreds.

    Parameters
    ----------
    pool : list of Candidate
        The fitted models, of any kinds and counts.

    Returns
    -------
    Candidate

    Examples
    --------
    >>> from pwlcomp.identification.fit import Candidate
    >>> def c(k, rss):
    ...     return Candidate("PiecewiseLinear", (), (1.0,) * (k // 2), rss, 1000, k, (), ())
    >>> choose([c(2, 10.0), c(4, 9.9)]).k, choose([c(2, 10.0), c(4, 9.0)]).k
    (2, 4)
    """
    least = min(c.bic for c in pool)
    return min((c for c in pool if c.bic <= least + BIC_EVIDENCE), key=lambda c: (c.k, c.bic))


def _result(best, u, T, pwl, others, how, notes, seed, segments, max_segments):
    covered = (float(u.min()), float(u.max()))
    warnings = list(notes)
    actuator = _actuator(best, warnings)
    resid = T - np.asarray(actuator(u), dtype=float)
    warnings += coverage_warnings(covered, best.slopes)
    warnings += weak_kink_warnings(best.breakpoints, best.breakpoint_stderr, covered)
    if best.segments == 1:
        warnings.append(f"no breakpoint is identified in u in [{covered[0]:.3g}, "
                        f"{covered[1]:.3g}]: the map is one line of slope {best.slopes[0]:.4g}")
    if segments == "auto" and best.segments == max_segments and best is pwl.get(max_segments):
        warnings.append(f"the BIC chose the largest count tried, max_segments = {max_segments}: "
                        "more segments may fit better")
    return ActuatorFit(
        actuator=actuator, kind=best.kind, segments=best.segments,
        breakpoints=best.breakpoints, slopes=tuple(float(s) for s in actuator.segment_slopes()),
        covered=covered, breakpoint_stderr=best.breakpoint_stderr,
        slope_stderr=best.slope_stderr, rms_residual=float(np.sqrt(np.mean(resid ** 2))),
        bic={k: c.bic for k, c in pwl.items()}, kind_bic={k: c.bic for k, c in others.items()},
        warnings=tuple(warnings), reconstruction=how, samples=len(u), seed=seed)
