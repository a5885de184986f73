"""Fault scenarios for :func:`pwlcomp.simulate`: disturbances, sensor noise, actuator wear.

Each is a frozen, validated dataclass and every signal it produces is a pure
function of time, so the ODE solver may evaluate it at any trial time, in any
order, as often as it likes:

* :class:`StepDisturbance` — a load torque ``T_d`` switched on at ``time``.
* :class:`MeasurementNoise` — seeded Gaussian noise on the measured velocity
  (the PI loop and the compensator see ``w + n_w``) and on the measured actuator
  output (the compensator sees ``T + n_T``). Samples are drawn every
  ``sample_time`` seconds and joined linearly (band-limited noise: white noise
  has no meaning inside an ODE right-hand side). Chunks of 1024 samples come
  from ``default_rng([seed, chunk])``, so the value at ``t`` never depends on
  which times were asked for before, and costs the same at any ``t``.
* :class:`ActuatorChange` — at ``time`` the actuator becomes another one (for
  example its slopes scaled, as wear would do). The compensator and a fixed
  inverse keep their original model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from .._jit import jitable
from ..nonlinearity import Nonlinearity, check_actuator
from .references import step_breaks

__all__ = ["StepDisturbance", "MeasurementNoise", "ActuatorChange", "signal_values"]

_CHUNK = 1024
_KEEP = 8  # chunks kept in memory per MeasurementNoise


@dataclass(frozen=True)
class StepDisturbance:
    """``T_d(t) = magnitude`` for ``t >= time``, else 0 (a callable ``t -> T_d``).

    Parameters
    ----------
    time : float
        When the step happens (s), ``>= 0``; 0 by default.
    magnitude : float
        The load torque from then on (N·m), any finite real; 0.1 by default.

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real, or a negative ``time``.

    Examples
    --------
    >>> d = StepDisturbance(time=8.0, magnitude=0.3)
    >>> d(7.9), d(8.0), d.breaks(20.0)
    (0.0, 0.3, [8.0])
    """

    time: float = 0.0
    magnitude: float = 0.1

    def __post_init__(self):
        object.__setattr__(self, "time",
                           _v.real("StepDisturbance.time", self.time, nonnegative=True))
        object.__setattr__(self, "magnitude",
                           _v.real("StepDisturbance.magnitude", self.magnitude))

    def __call__(self, t: float) -> float:
        """``T_d`` at time ``t``.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        float
            ``magnitude`` for ``t >= time``, else 0.
        """
        return self.magnitude if t >= self.time else 0.0

    def values(self, t) -> np.ndarray:
        """``T_d`` at each time of ``t``: ``__call__`` over an array, value for value.

        Parameters
        ----------
        t : array_like
            Times (s).

        Returns
        -------
        numpy.ndarray

        Examples
        --------
        >>> StepDisturbance(8.0, 0.3).values([7.9, 8.0]).tolist()
        [0.0, 0.3]
        """
        return np.where(np.asarray(t, dtype=float) >= self.time, self.magnitude, 0.0)

    def breaks(self, t_end: float) -> list[float]:
        """The step's time, if it falls inside the run.

        Parameters
        ----------
        t_end : float
            End of the run (s).

        Returns
        -------
        list of float
            ``[time]`` if ``0 < time < t_end``, else empty.
        """
        return step_breaks(self.time, t_end)


def signal_values(signal, t) -> np.ndarray:
    """``signal`` at every time of ``t``: its ``values(t)`` where it has one (pwlcomp's
    disturbances and noise: their ``__call__`` elementwise, bit for bit), else one call
    per time.

    Parameters
    ----------
    signal : callable
        ``t -> value`` (a disturbance's float, the noise's ``(n_w, n_T)``).
    t : array_like
        Times (s).

    Returns
    -------
    numpy.ndarray
        ``(len(t),)`` for a scalar signal, ``(2, len(t))`` for a pair-valued one
        (the noise: row 0 ``n_w``, row 1 ``n_T``).

    Examples
    --------
    >>> signal_values(StepDisturbance(1.0, 0.5), [0.0, 2.0]).tolist()
    [0.0, 0.5]
    >>> signal_values(lambda s: 2 * s, [1.0, 2.0]).tolist()
    [2.0, 4.0]
    """
    vectorised = getattr(signal, "values", None)
    if vectorised is not None:
        return vectorised(t)
    out = np.array([signal(s) for s in np.asarray(t, dtype=float)], dtype=float)
    return out.T if out.ndim == 2 else out


@jitable
def noise_point(t, sample_time):
    """``(k, frac)``: ``t`` lies ``frac`` of the way from noise sample ``k`` to ``k + 1``.

    The one rule of where the sensor noise is between its samples, for
    :class:`MeasurementNoise` and the compiled loop alike.

    Parameters
    ----------
    t : float
        Time (s); a negative time is treated as 0.
    sample_time : float
        The noise's sample time (s).

    Returns
    -------
    (int, float)

    Examples
    --------
    >>> noise_point(0.25, 0.1)[0], round(noise_point(0.25, 0.1)[1], 12)
    (2, 0.5)
    """
    s = max(t, 0.0) / sample_time
    k = int(math.floor(s))
    return k, s - k


@jitable
def noise_join(a, b, frac):
    """``a (1 - frac) + b frac``: the noise's samples joined linearly.

    Parameters
    ----------
    a, b : float or numpy.ndarray
        The samples at ``k`` and ``k + 1``.
    frac : float
        From :func:`noise_point`.

    Returns
    -------
    float or numpy.ndarray
    """
    return a * (1.0 - frac) + b * frac


@dataclass(frozen=True)
class MeasurementNoise:
    """Seeded noise of standard deviations ``w_std`` and ``T_std`` on the measurements.

    A callable ``t -> (n_w, n_T)``: standard normal samples every
    ``sample_time`` seconds, joined linearly, scaled by the two deviations
    (see the module docstring for how the samples are drawn).

    Parameters
    ----------
    w_std : float
        Standard deviation of the noise on the measured velocity (rad/s),
        ``>= 0``; 0 by default.
    T_std : float
        Standard deviation of the noise on the measured actuator output
        (N·m), ``>= 0``; 0 by default.
    seed : int
        Seed of the samples, ``>= 0``.
    sample_time : float
        Spacing of the samples (s), ``> 0``; 0.01 by default.

    Raises
    ------
    TypeError, ValueError
        For a value of the wrong type or out of range.

    Examples
    --------
    >>> noise = MeasurementNoise(w_std=0.01, seed=3)
    >>> noise(1.234) == noise(1.234), noise(1.234)[1] == 0.0   # T_std = 0: no noise on T
    (True, True)
    """

    w_std: float = 0.0
    T_std: float = 0.0
    seed: int = 0
    sample_time: float = 0.01
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "w_std",
                           _v.real("MeasurementNoise.w_std", self.w_std, nonnegative=True))
        object.__setattr__(self, "T_std",
                           _v.real("MeasurementNoise.T_std", self.T_std, nonnegative=True))
        object.__setattr__(self, "seed",
                           _v.integer("MeasurementNoise.seed", self.seed, minimum=0))
        object.__setattr__(self, "sample_time", _v.real(
            "MeasurementNoise.sample_time", self.sample_time, positive=True))

    def _chunk(self, c: int) -> np.ndarray:
        """Samples ``c * _CHUNK ... (c + 1) * _CHUNK - 1``: a pure function of ``c``.

        Each chunk has its own generator, so a sample at any time costs one
        chunk whatever was asked before (no chain back to t = 0), and only the
        last few chunks are kept (memory stays bounded on long runs).
        """
        got = self._cache.get(c)
        if got is None:
            got = np.random.default_rng([self.seed, c]).standard_normal((2, _CHUNK))
            if len(self._cache) >= _KEEP:
                self._cache.pop(next(iter(self._cache)), None)  # the oldest
            self._cache[c] = got
        return got

    def _sample(self, k: int) -> np.ndarray:
        c, i = divmod(k, _CHUNK)
        return self._chunk(c)[:, i]

    def standard_samples(self, t_end: float) -> np.ndarray:
        """The standard-normal samples behind the noise on ``[0, t_end]``, shape ``(2, K)``.

        Row 0 for ``w``, row 1 for ``T``; sample ``k`` is at ``k sample_time``
        (one past ``t_end`` included), exactly the values ``__call__``
        interpolates, so compiled code can evaluate the same noise.

        Parameters
        ----------
        t_end : float
            The last time needed (s).

        Returns
        -------
        numpy.ndarray
        """
        K = int(math.floor(max(float(t_end), 0.0) / self.sample_time)) + 2
        out = np.empty((2, K))
        for c in range(K // _CHUNK + 1):
            lo, hi = c * _CHUNK, min((c + 1) * _CHUNK, K)
            if lo < hi:
                out[:, lo:hi] = np.random.default_rng([self.seed, c]).standard_normal(
                    (2, _CHUNK))[:, :hi - lo]
        return out

    def __call__(self, t: float) -> tuple[float, float]:
        """``(n_w, n_T)`` at time ``t >= 0``.

        Parameters
        ----------
        t : float
            Time (s); a negative time is treated as 0.

        Returns
        -------
        (float, float)
            The noise on ``w`` and on ``T``: a pure function of ``t``.
        """
        k, frac = noise_point(t, self.sample_time)
        z = noise_join(self._sample(k), self._sample(k + 1), frac)
        return float(self.w_std * z[0]), float(self.T_std * z[1])

    def values(self, t) -> np.ndarray:
        """``(n_w, n_T)`` at each time of ``t``, shape ``(2, len(t))``: ``__call__``
        over an array, bit for bit (the same samples, the same arithmetic elementwise).

        Parameters
        ----------
        t : array_like
            Times (s), one-dimensional; negative ones are treated as 0.

        Returns
        -------
        numpy.ndarray

        Examples
        --------
        >>> noise = MeasurementNoise(w_std=0.01, T_std=0.02, seed=3)
        >>> noise.values([0.0, 1.234])[:, 1].tolist() == list(noise(1.234))
        True
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        if not t.size:
            return np.zeros((2, 0))
        s = np.maximum(t, 0.0) / self.sample_time          # noise_point, elementwise
        k = np.floor(s)
        frac = s - k
        k = k.astype(np.int64)
        z = self.standard_samples(float(t.max()))
        joined = noise_join(z[:, k], z[:, k + 1], frac)
        return np.stack((self.w_std * joined[0], self.T_std * joined[1]))


@dataclass(frozen=True)
class ActuatorChange:
    """At ``time`` the actuator becomes ``actuator`` (same kind: static or backlash).

    Parameters
    ----------
    time : float
        When the change happens (s), ``>= 0``.
    actuator : Nonlinearity
        The actuator from then on; :meth:`check_compatible` (called when the
        loop is built) checks it can replace the configured one.

    Raises
    ------
    TypeError, ValueError
        For a ``time`` that is not a finite real ``>= 0``, or an ``actuator``
        that is not a simulable :class:`~pwlcomp.Nonlinearity`.

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> wear = ActuatorChange.scaled(PiecewiseLinear.from_paper(), 8.0, 0.6)
    >>> wear.time, wear.actuator.slopes
    (8.0, (0.3, 0.42, 0.6, 1.2))
    """

    time: float
    actuator: Nonlinearity

    def __post_init__(self):
        object.__setattr__(self, "time",
                           _v.real("ActuatorChange.time", self.time, nonnegative=True))
        check_actuator("ActuatorChange.actuator", self.actuator)

    @classmethod
    def scaled(cls, actuator: Nonlinearity, time: float, scale: float) -> ActuatorChange:
        """Every slope multiplied by ``scale`` (> 0) from ``time`` on: worn gearing.

        Parameters
        ----------
        actuator : Nonlinearity
            The actuator before the change; it must support
            :meth:`Nonlinearity.scaled` (``PiecewiseLinear`` and ``Backlash`` do).
        time : float
            When the wear sets in (s, ``>= 0``).
        scale : float
            The factor on every slope, ``> 0``.

        Returns
        -------
        ActuatorChange

        Raises
        ------
        TypeError
            If the actuator cannot be scaled (or is not an actuator).
        ValueError
            For a ``scale <= 0`` or a negative ``time``.
        """
        return cls(time, check_actuator("actuator", actuator).scaled(scale))

    def check_compatible(self, actuator: Nonlinearity) -> None:
        """Raise ``ValueError`` unless ``self.actuator`` can replace ``actuator`` mid-run
        (the same kind of kernel and the same states: the layout must not change).

        Parameters
        ----------
        actuator : Nonlinearity
            The configured actuator.

        Raises
        ------
        ValueError
            If the two actuators differ in kernel kind or states.
        """
        if not actuator.compatible_with(self.actuator):
            raise ValueError(
                "ActuatorChange.actuator must be of the same kind as the config's actuator "
                f"(static or backlash), got {type(self.actuator).__name__} after "
                f"{type(actuator).__name__}")

    def breaks(self, t_end: float) -> list[float]:
        """The change's time, if it falls inside the run.

        Parameters
        ----------
        t_end : float
            End of the run (s).

        Returns
        -------
        list of float
            ``[time]`` if ``0 < time < t_end``, else empty.
        """
        return step_breaks(self.time, t_end)
