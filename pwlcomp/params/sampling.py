"""The digital drive: sample time, computation delay, quantisation, discretisation."""

from __future__ import annotations

from dataclasses import dataclass

from .. import _validate as _v
from ._base import _set
from .loop import PlantParams

__all__ = ["SAMPLING_METHODS", "SamplingParams", "ObserverParams", "MAX_DELAY",
           "MIN_TAU_SHARE", "MIN_QUANTUM"]


#: the discretisations of the digital controller (:mod:`pwlcomp.loops.discrete`)
SAMPLING_METHODS = ("euler", "capped")


#: the shortest observer filter time constant, as a share of ``Ts`` (0 itself: no filter)
MIN_TAU_SHARE = 0.01


@dataclass(frozen=True)
class ObserverParams:
    """A torque observer from the measured speed, for a drive without a torque sensor.

    Set as ``SamplingParams.observer``, it replaces the measured actuator
    output ``T`` read by every compensator that reads it (``nn``,
    ``torque_loop``, ``adaptive_inverse``) with the estimate
    (:func:`pwlcomp.blocks.observer.observer_step`)::

        T̂_k = c T̂_{k-1} + (1 - c) B̂ (w_k - â w_{k-1}) / (1 - â),
        â = exp(-B̂ Ts / M̂),   c = exp(-Ts / τ)   (c = 0 for τ = 0)

    from the measured speed ``w_k`` of this sample and the last one: the
    zero-order-hold inverse of the model plant ``M̂ ẇ + B̂ w = T̂``, low-passed.
    ``T̂`` is the torque that actually accelerates the plant, ``T - T_d - T_f``
    (a load step is rejected by the inner loop itself), and the loop then
    follows the linear loop of the *model* plant ``(M̂, B̂)``.

    Parameters
    ----------
    tau : float
        Time constant of the first-order low-pass (s), ``>= 0`` and finite;
        0: no filter; otherwise at least :data:`MIN_TAU_SHARE` ``· Ts``
        (checked by :class:`SamplingParams`).
    plant : PlantParams or None
        The model plant ``(M̂, B̂)`` (its friction is not used); ``None``: the
        configuration's plant. ``B̂`` must be ``> 0``.

    Raises
    ------
    TypeError, ValueError
        For a ``tau`` that is not a real ``>= 0`` or a ``plant`` that is not a
        :class:`~pwlcomp.PlantParams` with ``B > 0``; the message names the field.

    Examples
    --------
    >>> ObserverParams().tau
    0.002
    >>> ObserverParams(tau=-1e-3)
    Traceback (most recent call last):
    ...
    ValueError: ObserverParams.tau must be >= 0, got -0.001
    """

    tau: float = 2e-3
    plant: PlantParams | None = None

    def __post_init__(self):
        _set(self, "tau", _v.real("ObserverParams.tau", self.tau, nonnegative=True))
        if self.plant is not None:
            _v.instance("ObserverParams.plant", self.plant, PlantParams)
            if not self.plant.B > 0:
                raise ValueError(f"ObserverParams.plant.B must be > 0 (the observer inverts "
                                 f"the plant's ZOH step exp(-B Ts/M)), got {self.plant.B!r}")


@dataclass(frozen=True)
class SamplingParams:
    """The digital drive: sample time, computation delay, quantisation, discretisation.

    With ``PaperConfig.sampling`` set, the loop is sampled
    (:readme:`On a digital drive`; :mod:`pwlcomp.loops.sampled`): at ``t_k = k Ts`` the controller
    reads ``w_k = Q(w(t_k))``, ``w_d(t_k)`` and ``T_k = Q(T(t_k⁻))`` (the
    actuator output held over the previous interval), with
    ``Q(v) = q floor(v/q + 1/2)`` for the field's quantum ``q`` (none for
    ``q = 0``), and returns ``u_k``, applied ``delay`` intervals later and
    held (zero-order hold).

    Parameters
    ----------
    Ts : float
        Sample time (s), ``> 0`` and finite.
    delay : int
        Computation delay in samples, ``>= 0`` (1: ``u_k`` is applied on
        ``[t_{k+1}, t_{k+2})``; ``u = 0`` before the first command arrives).
    w_quantum : float
        Quantum of the velocity measurement (rad/s): 0 (exact) or at least
        :data:`MIN_QUANTUM`.
    T_quantum : float
        Quantum of the actuator-output measurement (N·m): 0 or at least
        :data:`MIN_QUANTUM`.
    method : {'euler', 'capped'}
        Discretisation of the controller (:mod:`pwlcomp.loops.discrete`):
        ``'euler'`` is forward Euler for every state; ``'capped'`` is forward
        Euler with the stiff, ``T̃``-driven part of the ``u_hat`` update capped
        so that its gain per sample stays below the stability limit of the
        delayed inner torque loop, for the actuator's largest slope.
    observer : ObserverParams or None
        ``None`` (the default): the compensators read the measured actuator
        output ``T``; set: they read the torque observer's estimate from the
        measured speed instead (:class:`ObserverParams`), and no torque
        sensor is needed.

    Raises
    ------
    TypeError, ValueError
        For a field of the wrong type or out of range, the message naming it
        and the value (``observer.tau`` must be 0 or at least ``Ts/100``; a
        quantum between 0 and :data:`MIN_QUANTUM` is refused: ``v / q``
        overflows and every quantised reading would be ``nan``).

    Examples
    --------
    >>> SamplingParams(1e-3).delay
    1
    >>> SamplingParams(0.0)
    Traceback (most recent call last):
    ...
    ValueError: SamplingParams.Ts must be > 0, got 0.0
    """

    Ts: float
    delay: int = 1
    w_quantum: float = 0.0
    T_quantum: float = 0.0
    method: str = "euler"
    observer: ObserverParams | None = None

    def __post_init__(self):
        _set(self, "Ts", _v.real("SamplingParams.Ts", self.Ts, positive=True))
        _set(self, "delay", _v.integer("SamplingParams.delay", self.delay, minimum=0,
                                       maximum=MAX_DELAY))
        for name in ("w_quantum", "T_quantum"):
            q = _v.real(f"SamplingParams.{name}", getattr(self, name), nonnegative=True)
            if 0.0 < q < MIN_QUANTUM:  # v / q overflows: every quantised reading is nan
                raise ValueError(f"SamplingParams.{name} must be 0 (exact measurements) or "
                                 f">= {MIN_QUANTUM:g}, got {q!r}: Q(v) = q floor(v/q + 1/2) "
                                 "overflows to nan for such a quantum")
            _set(self, name, q)
        _v.choice("SamplingParams.method", self.method, SAMPLING_METHODS)
        if self.observer is not None:
            _v.instance("SamplingParams.observer", self.observer, ObserverParams)
            tau = self.observer.tau
            if 0.0 < tau < MIN_TAU_SHARE * self.Ts:
                raise ValueError(
                    f"SamplingParams.observer.tau must be 0 (no filter) or at least Ts/100 = "
                    f"{MIN_TAU_SHARE * self.Ts:g} (a shorter filter does nothing), got {tau!r}")

    @property
    def observer_tau(self) -> float | None:
        """The torque observer's ``tau``; ``None`` for a measured ``T`` (no observer)."""
        return None if self.observer is None else self.observer.tau


#: most samples of computation delay (a longer one is a different controller)
MAX_DELAY = 100
#: the smallest nonzero measurement quantum: ``v / q`` stays finite for every ``|v|`` below the
#: divergence stop (1e6) with a wide margin (5e-324 made every reading nan: "diverged")
MIN_QUANTUM = 1e-290
