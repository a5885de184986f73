"""Numbers from runs: :func:`metrics`, and the small helpers every report uses.

:func:`rms` and :func:`ratio` are the one definition of each (the reproduction,
the sweeps and the leaderboard all call them), with their edge cases stated.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from .. import _validate as _v
from ..errors import OutputGridWarning

__all__ = ["metrics", "rms", "ratio", "total_variation", "smallest_scale", "scaled_pi",
           "pi_gain_match", "MIN_DEVIATION", "why_not_judged", "nothing_acted",
           "RESOLVED_SHARE"]

#: the smallest rms deviation of PI alone from the linear loop (rad/s) on which a
#: compensation verdict is given: 100 x the integration error in w (about 1e-5 at
#: simulate's rtol 1e-6), so that a 5 % criterion still resolves 5 x that error.
#: Below it the actuator's nonlinearity has not acted in the run (0.05 s of sin t
#: never leaves the unit-slope segment) and every ratio to it (claims, fault
#: recoveries, ablation, the leaderboard) is noise: "not judged", no number.
MIN_DEVIATION = 1e-3


def why_not_judged(deviation: float, actuator=None, *, baseline: str = "the linear loop",
                   longer: str = "a longer --duration") -> str | None:
    """Why a compensation ratio to ``deviation`` (PI alone's) is not judged, or ``None``.

    The one rule of :data:`MIN_DEVIATION` (the reproduction's claims and faults,
    ``pwlcomp bench``, ``pwlcomp deploy``): below it there is nothing to
    compensate and every ratio to it is noise. The reason says which: an ideal
    actuator (a memoryless map whose every slope is 1: PI alone *is* the linear
    loop, at any duration), or a run too short for the nonlinearity to act.

    Parameters
    ----------
    deviation : float
        PI alone's rms deviation from the ideal-actuator loop (rad/s; NaN counts
        as too small).
    actuator : pwlcomp.Nonlinearity, optional
        The actuator, to tell the two reasons apart.
    baseline : str
        What the deviation is from, for the message.
    longer : str
        How to ask for longer runs, for the message.

    Returns
    -------
    str or None

    Examples
    --------
    >>> why_not_judged(0.02) is None
    True
    >>> why_not_judged(0.0)[:66]
    'PI alone deviates from the linear loop by 0 rad/s rms, below MIN_D'
    """
    if deviation >= MIN_DEVIATION:
        return None
    head = (f"PI alone deviates from {baseline} by {deviation:.2g} rad/s rms, below "
            f"MIN_DEVIATION = {MIN_DEVIATION:g} rad/s")
    return f"{head}: {nothing_acted(actuator, longer)}"


def nothing_acted(actuator=None, longer: str = "a longer --duration") -> str:
    """Why PI alone did not deviate, in words: an ideal actuator, or runs too short.

    Parameters
    ----------
    actuator : pwlcomp.Nonlinearity, optional
        The actuator (``None``: not known, so the runs' length is blamed).
    longer : str
        How to ask for longer runs.

    Returns
    -------
    str

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> nothing_acted(PiecewiseLinear((0.0,), (1.0, 1.0)))[:37]
    'the actuator is ideal (every slope 1)'
    """
    if (actuator is not None and actuator.nstates == 0
            and set(actuator.segment_slopes()) == {1.0}):
        return ("the actuator is ideal (every slope 1), so PI alone is the linear loop and "
                "there is nothing to compensate, at any duration")
    return f"the actuator's nonlinearity has hardly acted in runs this short (use {longer})"


def rms(x) -> float:
    """Root mean square of ``x``; ``nan`` for an empty input.

    Parameters
    ----------
    x : array_like
        Real values.

    Returns
    -------
    float

    Examples
    --------
    >>> rms([1.0, -1.0, 1.0]), math.isnan(rms([]))
    (1.0, True)
    """
    a = np.asarray(x, dtype=float)
    if a.size == 0:
        return math.nan
    return float(math.sqrt(float(np.mean(np.square(a)))))


def ratio(a, b) -> float:
    """``a / b`` for non-negative figures such as two rms deviations.

    ``nan`` if either is ``nan``; ``0/0 = 0`` (nothing to remove, nothing left);
    ``a/0 = inf`` for ``a > 0``.

    Parameters
    ----------
    a, b : float
        Numerator and denominator, ``>= 0`` (or NaN).

    Returns
    -------
    float
        ``a / b`` with the edge cases above.

    Examples
    --------
    >>> ratio(1.0, 4.0), ratio(0.0, 0.0), ratio(2.0, 0.0), math.isnan(ratio(math.nan, 1.0))
    (0.25, 0.0, inf, True)
    """
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if b == 0.0:
        return 0.0 if a == 0.0 else math.inf
    return a / b


def smallest_scale(error_at, target: float, lo: float, hi: float, steps: int) -> dict:
    """The smallest scale ``s`` in ``[lo, hi]`` with ``error_at(s) <= target``, by log-bisection.

    Assumes ``error_at`` decreases with ``s`` (a PI gain scale against the
    tracking error it leaves). ``error_at(lo)`` is known to exceed ``target``
    (the caller checked); ``error_at(hi)`` is evaluated first.

    Parameters
    ----------
    error_at : callable
        ``s -> error``.
    target : float
        The error to reach.
    lo, hi : float
        The search range, ``0 < lo < hi``.
    steps : int
        Bisection steps (each halves the bracket on a log scale).

    Returns
    -------
    dict
        ``reached`` (bool), ``scale`` (``None`` if not reached),
        ``scale_interval`` ``[lo, hi]`` (``[hi, None]`` if not reached) and
        ``rms_error_at_scale`` (the error at ``scale``, or at ``hi``).

    Examples
    --------
    >>> r = smallest_scale(lambda s: 1.0 / s, 0.25, 1.0, 16.0, 8)
    >>> r["reached"], round(r["scale"], 2)
    (True, 4.0)
    """
    e_hi = error_at(hi)
    if e_hi > target:
        return {"reached": False, "scale": None, "scale_interval": [hi, None],
                "rms_error_at_scale": e_hi}
    e_at = e_hi
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        e = error_at(mid)
        if e <= target:
            hi, e_at = mid, e
        else:
            lo = mid
    return {"reached": True, "scale": hi, "scale_interval": [lo, hi], "rms_error_at_scale": e_at}


def scaled_pi(config, scale: float):
    """``config`` with both PI gains ``Kp`` and ``Ki`` multiplied by ``scale``.

    Parameters
    ----------
    config : PaperConfig
        The configuration.
    scale : float
        The factor on both gains.

    Returns
    -------
    PaperConfig
    """
    return dataclasses.replace(config, pi=dataclasses.replace(
        config.pi, Kp=config.pi.Kp * scale, Ki=config.pi.Ki * scale))


def pi_gain_match(error_at, target: float, at_one: float, lo: float, hi: float,
                  steps: int) -> dict:
    """The smallest scale of both PI gains at which PI alone's error reaches ``target``.

    The rule behind "PI alone requires much higher gain": scale 1 if the
    unscaled gains already meet it (``at_one <= target``), else
    :func:`smallest_scale` over ``[lo, hi]``.

    Parameters
    ----------
    error_at : callable
        ``s -> error`` of PI alone with its gains scaled by ``s``
        (:func:`scaled_pi`).
    target : float
        The error to reach (the compensated loop's).
    at_one : float
        ``error_at(1.0)``, already known.
    lo, hi : float
        The search range.
    steps : int
        Bisection steps.

    Returns
    -------
    dict
        As :func:`smallest_scale`.

    Examples
    --------
    >>> pi_gain_match(lambda s: 1.0 / s, 0.25, 1.0, 1.0, 16.0, 8)["scale"]
    4.0
    >>> pi_gain_match(lambda s: 1.0 / s, 2.0, 1.0, 1.0, 16.0, 8)["scale"]
    1.0
    """
    if at_one <= target:
        return {"reached": True, "scale": 1.0, "scale_interval": [1.0, 1.0],
                "rms_error_at_scale": at_one}
    return smallest_scale(error_at, target, lo, hi, steps)


def total_variation(x, duration: float) -> float:
    """``Σ |x[k+1] - x[k]|`` per second of ``duration``: how much a signal chatters.

    Parameters
    ----------
    x : array_like
        Samples of the signal.
    duration : float
        The time they span (s), ``> 0``.

    Returns
    -------
    float

    Examples
    --------
    >>> total_variation([0.0, 1.0, 0.0, 1.0], 3.0)
    1.0
    """
    duration = _v.real("duration", duration, positive=True)
    a = np.asarray(x, dtype=float).reshape(-1)
    return float(np.sum(np.abs(np.diff(a)))) / duration if a.size > 1 else 0.0


def _signal(resp, name):
    try:
        return np.asarray(resp.outputs[name], dtype=float)
    except (KeyError, ValueError, IndexError) as exc:
        raise ValueError(f"response has no output {name!r}") from exc


def metrics(resp, baseline=None, *, t_min: float | None = None) -> dict:
    """Tracking figures of a run, and its deviation from a baseline run.

    Parameters
    ----------
    resp : TimeResponseData
        A run from :func:`simulate`.
    baseline : TimeResponseData, optional
        Normally mode ``"linear"`` with the same reference and time grid.
    t_min : float, optional
        Only samples with ``t >= t_min`` count (e.g. the last half of a run).

    Returns
    -------
    dict
        ``rms_error`` and ``max_error`` of ``e = w_d - w``; with a baseline
        also ``rms_deviation``, ``max_deviation`` (of ``w``) and
        ``rms_actuator_deviation`` (of ``T``), all floats.

    Raises
    ------
    TypeError
        If ``resp`` or ``baseline`` is not a time response.
    ValueError
        If the baseline's time grid (and so its duration) differs, it followed
        another reference (their recorded ``w_d`` differ; without ``w_d``,
        their recorded reference names), or no sample is left.

    Warns
    -----
    OutputGridWarning
        With a baseline, when the output grid is coarser than half the loop's
        fastest time constant (``resp.fast_time_constant``, continuous loops)
        and the reference or disturbance jumps in the window (``resp.jumps``):
        the deviation's transient after each jump is sampled, not resolved,
        and the deviations depend on ``dt`` (the paper's square wave, nn: rms
        deviation 2.1e-4, 1.55e-3, 2.06e-3 at ``dt`` = 0.05, 0.01, 0.001 s;
        converged to 0.5 % at ``dt`` = τ/4). The numbers are not changed.
    """
    _check_response_like("resp", resp)
    if baseline is not None:
        _check_response_like("baseline", baseline)
    t = np.asarray(resp.time, dtype=float)
    keep = np.ones_like(t, dtype=bool)
    if t_min is not None:
        t_min = _v.real("t_min", t_min)
        keep = t >= t_min
        if not keep.any():
            raise ValueError(f"t_min = {t_min!r} leaves no sample (run ends at {t[-1]})")
    e = _signal(resp, "e")[keep]
    out = {
        "rms_error": rms(e),
        "max_error": float(np.max(np.abs(e))),
    }
    if baseline is not None:
        tb = np.asarray(baseline.time, dtype=float)
        if tb.shape != t.shape or not np.allclose(tb, t, rtol=0, atol=1e-12):
            raise ValueError(
                f"baseline must be on the same time grid as resp: resp has {t.size} samples "
                f"to t = {t[-1]:g} s, baseline {tb.size} to t = {tb[-1]:g} s (the same "
                "duration and dt)" if t.size and tb.size else
                "baseline must be on the same time grid as resp")
        _check_same_reference(resp, baseline)
        _warn_unresolved(resp, baseline, t, t[0] if t_min is None else t_min)
        dw = (_signal(resp, "w") - _signal(baseline, "w"))[keep]
        dT = (_signal(resp, "T") - _signal(baseline, "T"))[keep]
        out.update(
            rms_deviation=rms(dw),
            max_deviation=float(np.max(np.abs(dw))),
            rms_actuator_deviation=rms(dT),
        )
    return out


def _check_same_reference(resp, baseline) -> None:
    """A baseline that followed another reference measures nothing: refused."""
    names = getattr(resp, "reference", None), getattr(baseline, "reference", None)
    try:
        wd, wb = _signal(resp, "w_d"), _signal(baseline, "w_d")
    except ValueError:  # a response without a recorded w_d: only the names can tell
        wd = wb = None
    if wd is not None:
        gap = np.abs(wd - wb)
        i = int(np.argmax(gap)) if gap.size else 0
        scale = max(1.0, float(np.max(np.abs(wd))) if wd.size else 1.0)
        if gap.size and gap[i] > 1e-9 * scale:
            t = float(np.asarray(resp.time, dtype=float)[i])
            raise ValueError(
                f"baseline must follow the same reference as resp: their recorded w_d differ "
                f"by {gap[i]:.3g} at t = {t:g} s (resp: reference {names[0]!r}, baseline: "
                f"{names[1]!r}); simulate the baseline with resp's reference")
    elif None not in names and names[0] != names[1]:
        raise ValueError(f"baseline must follow the same reference as resp: resp's is "
                         f"{names[0]!r}, baseline's {names[1]!r}")


#: the finest output grid, as a share of the loop's fastest time constant, that
#: metrics takes as resolving the deviation after a jump without a word (measured on
#: the paper's square wave: -3.4 % at a half, -0.5 % at a quarter, against dt = 2e-4)
RESOLVED_SHARE = 0.5


def _warn_unresolved(resp, baseline, t, t_from) -> None:
    """An OutputGridWarning when a jump's deviation transient falls between the samples."""
    taus = [getattr(r, "fast_time_constant", None) for r in (resp, baseline)]
    if resp is baseline or taus[0] is None or taus[1] is None or t.size < 2:
        return
    tau = float(min(taus[0], taus[1]))
    dt = float(t[1] - t[0])
    jumps = np.concatenate([np.asarray(getattr(r, "jumps", ()), dtype=float)
                            for r in (resp, baseline)])
    if not (math.isfinite(tau) and dt > RESOLVED_SHARE * tau
            and np.any((jumps >= t_from) & (jumps < t[-1]))):
        return
    warnings.warn(
        f"the output grid (dt = {dt:g} s) is coarser than half the loop's fastest time "
        f"constant ({tau:.3g} s: its linear PI loop's fastest pole over the actuator's "
        "slopes), and the reference or disturbance jumps in the window: the deviation's "
        "transient after each jump is sampled, not resolved, so the deviations depend on dt "
        "(the paper's square wave, nn: rms deviation 2.1e-4, 1.55e-3, 2.06e-3 at dt = 0.05, "
        f"0.01, 0.001 s); simulate with dt <= {tau / 4:.2g} s to resolve it",
        OutputGridWarning, stacklevel=1)


def _check_response_like(name, obj):
    if not (hasattr(obj, "time") and hasattr(obj, "outputs")):
        raise TypeError(f"{name} must be a TimeResponseData from pwlcomp.simulate, got {obj!r}")
