"""The loop's own parameters: the plant (Eq. 7) and its friction, the PI law, the filter."""

from __future__ import annotations

from dataclasses import dataclass

from .. import _validate as _v
from ._base import _set

__all__ = ["Friction", "PlantParams", "PIParams", "FilterParams"]


@dataclass(frozen=True)
class Friction:
    """Smooth Coulomb + viscous friction ``T_f = Fc tanh(w / vs) + Fv w``.

    Parameters
    ----------
    coulomb : float
        Coulomb level ``Fc >= 0`` (torque units).
    viscous : float
        Extra viscous coefficient ``Fv >= 0`` (on top of the plant's ``B``).
    velocity_scale : float
        ``vs > 0``: the velocity over which the Coulomb term changes sign; the
        ``tanh`` keeps the right-hand side smooth for the ODE solver.

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real, or negative (``velocity_scale``:
        not positive); the message names the field.

    Examples
    --------
    >>> f = Friction(coulomb=0.02, viscous=0.1)
    >>> f.velocity_scale, PlantParams(friction=f).friction.coulomb
    (0.01, 0.02)
    """

    coulomb: float = 0.0
    viscous: float = 0.0
    velocity_scale: float = 0.01

    def __post_init__(self):
        _set(self, "coulomb", _v.real("Friction.coulomb", self.coulomb, nonnegative=True))
        _set(self, "viscous", _v.real("Friction.viscous", self.viscous, nonnegative=True))
        _set(
            self,
            "velocity_scale",
            _v.real("Friction.velocity_scale", self.velocity_scale, positive=True),
        )


@dataclass(frozen=True)
class PlantParams:
    """Velocity servo ``M dw/dt + B w + T_f(w) + T_d = T`` (Eq. 7, ``w`` = θ̇).

    Parameters
    ----------
    M : float
        Inertia, ``> 0`` (paper: 0.015).
    B : float
        Viscous damping, ``>= 0`` (paper: 0.951).
    friction : Friction or None
        The friction ``T_f``; ``None`` (the default) is none.

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite real or out of range, or a
        ``friction`` that is neither a :class:`Friction` nor ``None``.
    """

    M: float = 0.015
    B: float = 0.951
    friction: Friction | None = None

    def __post_init__(self):
        _set(self, "M", _v.real("PlantParams.M", self.M, positive=True))
        _set(self, "B", _v.real("PlantParams.B", self.B, nonnegative=True))
        if self.friction is not None and not isinstance(self.friction, Friction):
            raise TypeError(
                f"PlantParams.friction must be a Friction or None, got {self.friction!r}"
            )


@dataclass(frozen=True)
class PIParams:
    """PI tracking loop ``T_des = Kp e + Ki ∫e`` (Eq. 10 with ``K_f e`` as PI).

    Parameters
    ----------
    Kp, Ki : float
        Proportional and integral gains, ``>= 0``.
    feedforward : bool
        Add the paper's estimate ``f̂ = M ẇ_d + B w_d + T_f(w_d)`` of Eq. (9),
        computed from the configured plant (the paper's simulation omits it).
    robust_gain : float
        ``f_M + τ_M >= 0`` of the robustifying term ``v_1`` of Eq. (11);
        ``T_des`` gains ``robust_gain * sgn(e)``. Zero (off) by default.
    delta : float
        Width of the smooth sign ``tanh(e / delta)`` in ``v_1``, ``>= 0``; 0 is
        the exact sign.

    Raises
    ------
    TypeError, ValueError
        For a gain that is not a finite real or is negative, or a
        ``feedforward`` that is not a bool.
    """

    Kp: float = 0.3
    Ki: float = 1.1
    feedforward: bool = False
    robust_gain: float = 0.0
    delta: float = 0.01

    def __post_init__(self):
        _set(self, "Kp", _v.real("PIParams.Kp", self.Kp, nonnegative=True))
        _set(self, "Ki", _v.real("PIParams.Ki", self.Ki, nonnegative=True))
        _set(self, "feedforward", _v.boolean("PIParams.feedforward", self.feedforward))
        _set(
            self,
            "robust_gain",
            _v.real("PIParams.robust_gain", self.robust_gain, nonnegative=True),
        )
        _set(self, "delta", _v.real("PIParams.delta", self.delta, nonnegative=True))


@dataclass(frozen=True)
class FilterParams:
    """The filter ``gain * s / (s + pole)`` that produces ``dT_des/dt``.

    The paper writes ``s/(s+100)`` (``gain = 1``), which is the derivative
    scaled by ``1/pole`` at low frequency; ``gain = pole`` gives a unit-slope
    derivative. pwlcomp keeps the literal form as the default and reports both.

    Parameters
    ----------
    pole : float
        The filter's pole (rad/s), ``> 0``; 100 by default.
    gain : float
        Its gain, ``> 0``; 1 by default (the paper's literal ``s/(s+100)``).

    Raises
    ------
    TypeError, ValueError
        For a value that is not a finite, positive real.
    """

    pole: float = 100.0
    gain: float = 1.0

    def __post_init__(self):
        _set(self, "pole", _v.real("FilterParams.pole", self.pole, positive=True))
        _set(self, "gain", _v.real("FilterParams.gain", self.gain, positive=True))
