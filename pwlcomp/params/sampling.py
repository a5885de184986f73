"""The digital drive: sample time, computation delay, quantisation, discretisation."""

from __future__ import annotations

from dataclasses import dataclass

from .. import _validate as _v
from ._base import _set

__all__ = ["SAMPLING_METHODS", "SamplingParams", "MAX_DELAY", "MIN_QUANTUM"]


#: the discretisations of the digital controller (:mod:`pwlcomp.loops.discrete`)
SAMPLING_METHODS = ("euler", "capped")


@dataclass(frozen=True)
class SamplingParams:
    """The digital drive: sample time, computation delay, quantisation, discretisation.

    With ``PaperConfig.sampling`` set, the loop is sampled (README, "On a
    digital drive"; :mod:`pwlcomp.loops.sampled`): at ``t_k = k Ts`` the controller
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

    Raises
    ------
    ValueError
        For a field out of its range (naming it and the value), e.g. a
        quantum between 0 and :data:`MIN_QUANTUM`, for which ``v / q``
        overflows and every quantised reading would be ``nan``.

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


#: most samples of computation delay (a longer one is a different controller)
MAX_DELAY = 100
#: the smallest nonzero measurement quantum: v / q stays finite for every |v| below the
#: divergence stop (1e6) with a wide margin (5e-324 made every reading nan: "diverged")
MIN_QUANTUM = 1e-290
