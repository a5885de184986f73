"""Backlash (play): the actuator with memory, its memory an ODE state of its block."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .. import _validate as _v
from .base import Nonlinearity, relative_factors
from .kernels import (
    BACKLASH_INVERSE_DELTA,
    PLAY,
    ActuatorKernel,
    InverseKernel,
    backlash_inverse,
    backlash_output,
    backlash_rate,
)
from .kernels import as_arrays as _arrays

__all__ = ["Backlash"]


@dataclass(frozen=True)
class Backlash(Nonlinearity):
    """Backlash of total ``width`` (in ``u``) and ``slope``, memory as an ODE state.

    The output is ``T = clamp(m, slope (u - width/2), slope (u + width/2))``
    and the memory ``m`` (the block's state) obeys
    ``dm/dt = (T - m) / time_constant``. The output is exact whenever
    ``m`` is inside the band; when ``u`` drives the band past ``m``, ``m``
    follows within ``time_constant``, so a reversal is seen at most
    ``time_constant`` late. No Python-side memory: trial steps of the solver
    cannot corrupt it. Calling the model (``bl(u)``) is a ``TypeError``: its
    output depends on the memory; use :meth:`output`.

    Parameters
    ----------
    width : float
        Total play, ``> 0`` (in units of ``u``).
    slope : float
        Gain while in contact, ``> 0``.
    initial_output : float
        The memory at ``t = 0``; must lie in the play at ``u = 0``.
    time_constant : float
        ``> 0``: how fast the memory follows once in contact (s).

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real or not positive, or an
        ``initial_output`` outside the play (``|initial_output| >
        slope * width / 2``).

    Examples
    --------
    >>> bl = Backlash(0.1)
    >>> bl.output(0.0, 0.5), bl.output(0.45, 0.4)   # pushing up, then inside the play
    (0.45, 0.45)
    """

    width: float
    slope: float = 1.0
    initial_output: float = 0.0
    time_constant: float = 1e-3

    nstates = 1
    state_names = ("m",)
    inverse_needs_rate = True

    def __post_init__(self):
        w = _v.real("Backlash.width", self.width, positive=True)
        m = _v.real("Backlash.slope", self.slope, positive=True)
        y0 = _v.real("Backlash.initial_output", self.initial_output)
        tau = _v.real("Backlash.time_constant", self.time_constant, positive=True)
        if abs(y0) > m * w / 2:
            raise ValueError(
                f"Backlash.initial_output must lie in the play at u = 0, "
                f"|initial_output| <= slope*width/2 = {m * w / 2!r}, got {self.initial_output!r}"
            )
        for name, v in (("width", w), ("slope", m), ("initial_output", y0),
                        ("time_constant", tau)):
            object.__setattr__(self, name, v)

    # -- the interface ---------------------------------------------------
    def kernel(self) -> ActuatorKernel:
        """A play: ``params = (width / 2, slope, time_constant)``.

        Returns
        -------
        ActuatorKernel
            Of kind :data:`~pwlcomp.nonlinearity.kernels.PLAY`.
        """
        return ActuatorKernel(PLAY, *_arrays((), (), (self.slope,),
                                             (self.width / 2, self.slope, self.time_constant)))

    def inverse_kernel(self) -> InverseKernel:
        """The right-inverse ``T/slope + (width/2) sgn(rate)``, smoothed by
        :data:`BACKLASH_INVERSE_DELTA`.

        Returns
        -------
        InverseKernel
            Of kind :data:`~pwlcomp.nonlinearity.kernels.PLAY`, ``params =
            (width / 2, slope, BACKLASH_INVERSE_DELTA)``.
        """
        return InverseKernel(PLAY, *_arrays((), (), (self.slope,),
                                            (self.width / 2, self.slope,
                                             BACKLASH_INVERSE_DELTA)))

    def initial_state(self) -> np.ndarray:
        """The memory at ``t = 0``.

        Returns
        -------
        numpy.ndarray
            ``[initial_output]``.
        """
        return np.array([self.initial_output])

    def rest_output_bound(self) -> float:
        """The output a backlash holds at rest: ``|initial_output|``.

        Returns
        -------
        float
        """
        return abs(self.initial_output)

    def scaled(self, scale: float) -> Backlash:
        """A copy whose slope is multiplied by ``scale`` (the width is kept).

        Parameters
        ----------
        scale : float
            The factor on the slope, ``> 0``.

        Returns
        -------
        Backlash

        Raises
        ------
        TypeError, ValueError
            If ``scale`` is not a positive real, or the initial output no
            longer lies in the play of the scaled copy.
        """
        scale = _v.real("scale", scale, positive=True)
        return Backlash(self.width, self.slope * scale, self.initial_output,
                        self.time_constant)

    def perturbed(self, rng, spread_slopes, spread_breakpoints):
        """Width and slope drawn; the width plays the part of the breakpoints.

        The initial output is clipped into the drawn play.

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the draw.
        spread_slopes, spread_breakpoints : float
            Relative half-widths of the factors on the slope and on the width,
            in ``[0, 1)``.

        Returns
        -------
        Backlash
        """
        fb = relative_factors(rng, spread_breakpoints, 1)
        fs = relative_factors(rng, spread_slopes, 1)
        width, slope = float(self.width * fb[0]), float(self.slope * fs[0])
        y0 = min(max(self.initial_output, -slope * width / 2), slope * width / 2)
        return replace(self, width=width, slope=slope, initial_output=float(y0))

    # -- evaluation --------------------------------------------------------
    def output(self, memory, u):
        """``T`` for memory ``m`` and input ``u``.

        Parameters
        ----------
        memory : float
            The memory ``m`` (the block's state).
        u : float
            The input.

        Returns
        -------
        float
            :func:`~pwlcomp.nonlinearity.kernels.backlash_output`.

        Raises
        ------
        TypeError, ValueError
            If an argument is not a finite real.
        """
        return float(backlash_output(_v.real("memory", memory), _v.real("u", u),
                                     self.width / 2, self.slope))

    def rate(self, memory, u):
        """``dm/dt`` for memory ``m`` and input ``u``.

        Parameters
        ----------
        memory : float
            The memory ``m``.
        u : float
            The input.

        Returns
        -------
        float
            :func:`~pwlcomp.nonlinearity.kernels.backlash_rate`: 0 inside the play.

        Raises
        ------
        TypeError, ValueError
            If an argument is not a finite real.
        """
        return float(backlash_rate(_v.real("memory", memory), _v.real("u", u),
                                   self.width / 2, self.slope, self.time_constant))

    def inverse(self, T, rate=0.0, delta=0.0):
        """Right-inverse ``T/slope + (width/2) sgn(rate)`` (needs the direction).

        Parameters
        ----------
        T : float
            The demanded output.
        rate : float
            ``dT/dt``: its sign says which side of the play must be in contact
            (0 gives ``T/slope``, the middle of the play, with the exact sign).
        delta : float
            Width of the smooth sign ``tanh(rate / delta)``, ``>= 0``; 0 is the
            exact sign.

        Returns
        -------
        float
            ``u``.

        Raises
        ------
        TypeError, ValueError
            If an argument is not a finite real, or ``delta < 0``.

        Examples
        --------
        >>> Backlash(0.1, slope=2.0).inverse(1.0, rate=1.0)
        0.55
        """
        return float(backlash_inverse(_v.real("T", T), _v.real("rate", rate),
                                      self.width / 2, self.slope,
                                      _v.real("delta", delta, nonnegative=True)))
