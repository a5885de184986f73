"""The actuator's torque reconstructed from a speed log and the plant ``M w' + B w = T``.

Two ways, for the two kinds of command:

* ``u`` held over each sample (a digital drive's staircase): the plant's exact
  zero-order-hold solution ``w_{k+1} = a w_k + (1 - a) T_k / B``, ``a = exp(-B dt / M)``,
  inverted sample by sample, ``T_k = B (w_{k+1} - a w_k) / (1 - a)``
  (``T_k = M (w_{k+1} - w_k) / dt`` for ``B = 0``), paired with ``u_k``: no
  approximation at all, but the noise on ``w`` is amplified by ``1 / (1 - a)``;
* ``u`` smooth between samples: ``T = M w' + B w`` with ``w`` and ``w'`` from one
  Savitzky-Golay filter (quadratic, centred: zero phase, so a kink stays where it is),
  paired with ``u`` through the same filter (on a linear stretch of ``P`` the pair is
  then exact whatever the window).

Only ``P / B`` is identifiable from speed alone (``(M/B) w' + w = T / B``): ``B`` sets
the scale of every slope, and an error in ``B`` is the same relative error in the slopes
(the breakpoints do not depend on it). A plant's friction is subtracted, its viscous part
exactly (it adds to ``B``) and its Coulomb part at the sample's mid-point speed (an
approximation of order ``dt``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Reconstruction", "RECONSTRUCTIONS", "is_staircase", "zoh_torque",
           "smooth_torque", "torque_from_speed", "smoothing_window"]

#: how T is reconstructed: "auto" (by the command's shape), "zoh", "derivative"
RECONSTRUCTIONS = ("auto", "zoh", "derivative")
#: a command repeated in at least this fraction of consecutive samples is a staircase
STAIRCASE_SHARE = 0.5


@dataclass(frozen=True)
class Reconstruction:
    """The ``(u, T)`` pairs recovered from a speed log, and how.

    Parameters
    ----------
    u, T : numpy.ndarray
        The pairs to fit.
    method : str
        ``"zoh"`` or ``"derivative"``.
    window : int
        The smoothing window in samples (``1`` for ``"zoh"``).
    """

    u: np.ndarray
    T: np.ndarray
    method: str
    window: int


def is_staircase(u) -> bool:
    """Whether ``u`` is held over samples: a repeat in at least half of the steps.

    Parameters
    ----------
    u : array_like
        The command, one value per sample.

    Returns
    -------
    bool

    Examples
    --------
    >>> is_staircase([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]), is_staircase([0.0, 0.1, 0.2, 0.3])
    (True, False)
    """
    u = np.asarray(u, dtype=float)
    return len(u) > 1 and float(np.mean(np.diff(u) == 0)) >= STAIRCASE_SHARE


def _damping(plant) -> tuple[float, float, float]:
    """``M``, ``B`` plus the friction's viscous part, and its Coulomb level."""
    f = plant.friction
    return plant.M, plant.B + (f.viscous if f else 0.0), (f.coulomb if f else 0.0)


def _coulomb(plant, w) -> np.ndarray:
    f = plant.friction
    if f is None or f.coulomb == 0:
        return np.zeros_like(w)
    return f.coulomb * np.tanh(w / f.velocity_scale)


def zoh_torque(w, dt: float, plant) -> np.ndarray:
    """``T_k`` from ``w_k`` and ``w_{k+1}``: the exact inverse of the sampled plant.

    Parameters
    ----------
    w : array_like
        Speed samples ``w_0 ... w_{n-1}``.
    dt : float
        Sample time (s).
    plant : PlantParams
        ``M``, ``B`` (and friction).

    Returns
    -------
    numpy.ndarray
        ``T_0 ... T_{n-2}``: the torque held over each sample interval.

    Examples
    --------
    >>> from pwlcomp import PlantParams
    >>> plant = PlantParams(M=0.015, B=0.951)
    >>> a = math.exp(-0.951 * 1e-3 / 0.015)
    >>> w = [0.0, (1 - a) * 0.5 / 0.951]         # T = 0.5 held for one sample
    >>> round(float(zoh_torque(w, 1e-3, plant)[0]), 12)
    0.5
    """
    w = np.asarray(w, dtype=float)
    M, B, _ = _damping(plant)
    if B == 0:
        T = M * np.diff(w) / dt
    else:
        a = math.exp(-B * dt / M)
        T = B * (w[1:] - a * w[:-1]) / -math.expm1(-B * dt / M)
    return T + _coulomb(plant, (w[1:] + w[:-1]) / 2)


def smoothing_window(dt: float, plant, n: int) -> int:
    """The Savitzky-Golay window (odd, samples) of :func:`smooth_torque`.

    The smallest window whose derivative term ``M w'`` carries no more noise than the
    term ``B w`` (both from the same white noise on ``w``), ``W³ >= 12 (M / (B dt))²``,
    at least 7 samples and at most a tenth of the log (and 201 samples).

    Parameters
    ----------
    dt : float
        Sample time (s).
    plant : PlantParams
        ``M`` and ``B``.
    n : int
        Samples in the log.

    Returns
    -------
    int

    Examples
    --------
    >>> from pwlcomp import PlantParams
    >>> smoothing_window(1e-3, PlantParams(), 20001)
    15
    """
    M, B, _ = _damping(plant)
    ratio = M / (B * dt) if B > 0 else math.inf
    W = max(7.0, (12 * ratio ** 2) ** (1 / 3)) if math.isfinite(ratio) else 201.0
    W = min(W, 201.0, max(n // 10, 7))
    k = math.ceil(W)
    return k if k % 2 else k + 1


def smooth_torque(u, w, dt: float, plant, window: int | None = None):
    """``T = M w' + B w`` by a zero-phase Savitzky-Golay filter, and ``u`` filtered alike.

    Parameters
    ----------
    u, w : array_like
        Command and speed, one value per sample.
    dt : float
        Sample time (s).
    plant : PlantParams
        ``M``, ``B`` (and friction).
    window : int, optional
        Odd window in samples; :func:`smoothing_window` by default.

    Returns
    -------
    u_s, T : numpy.ndarray
        The filtered command and the torque, one per sample.
    window : int
        The window used.
    """
    from scipy.signal import savgol_filter

    u, w = np.asarray(u, dtype=float), np.asarray(w, dtype=float)
    W = smoothing_window(dt, plant, len(w)) if window is None else window
    M, B, _ = _damping(plant)
    w_s = savgol_filter(w, W, 2, mode="interp")
    dw = savgol_filter(w, W, 2, deriv=1, delta=dt, mode="interp")
    T = M * dw + B * w_s + _coulomb(plant, w_s)
    return savgol_filter(u, W, 2, mode="interp"), T, W


def torque_from_speed(u, w, dt: float, plant, method: str = "auto") -> Reconstruction:
    """The ``(u, T)`` pairs of a speed log: :func:`zoh_torque` for a staircase command,
    :func:`smooth_torque` for a smooth one.

    Parameters
    ----------
    u, w : numpy.ndarray
        Command and speed, one value per sample, finite, of one length.
    dt : float
        Sample time (s), ``> 0``.
    plant : PlantParams
        ``M``, ``B`` (and friction); ``B`` sets the scale of ``T``.
    method : {'auto', 'zoh', 'derivative'}
        ``'auto'``: ``'zoh'`` if :func:`is_staircase`, else ``'derivative'``.

    Returns
    -------
    Reconstruction
    """
    if method == "auto":
        method = "zoh" if is_staircase(u) else "derivative"
    if method == "zoh":
        return Reconstruction(np.asarray(u[:-1], dtype=float), zoh_torque(w, dt, plant),
                              "zoh", 1)
    u_s, T, W = smooth_torque(u, w, dt, plant)
    half = W // 2  # the ends: the filter's polynomial extrapolation, left out
    return Reconstruction(u_s[half:len(u_s) - half], T[half:len(T) - half], "derivative", W)
