"""The compensators' parameters: the paper's NN (Eqs. 24-33) and the two rivals."""

from __future__ import annotations

from dataclasses import dataclass

from .. import _validate as _v
from ._base import _set

__all__ = ["MAX_HIDDEN", "CompensatorParams", "TorqueLoopParams", "AdaptiveInverseParams"]


#: most hidden nodes, so that every accepted network finishes a 20 s run in under a
#: minute: the loop has 7 L + 5 states and LSODA factors a dense (7 L + 5)^2
#: Jacobian, so the cost grows far faster than L. Measured (benchmarks/bench_hidden.py,
#: fused backend, 20 s nn run, sine / square, the project's 2-core machine, shared):
#: L = 8: 0.1 / 0.1 s; 16: 0.2 / 0.3 s; 32: 4-11 / 4 s; 48: 8-12 / 7-9 s;
#: 64: 25-47 / 2-37 s; 128: 91 s (sine); 256: 239 s (sine). 64 is within a minute
#: on a quiet machine but not with a margin (47 s under load), hence 48. The blocks
#: backend (python-control's interconnection, for cross-checks) is far slower from
#: 32 nodes on (83 s; 48: 166 s): simulate says so up front (SlowRunWarning).
MAX_HIDDEN = 48


@dataclass(frozen=True)
class CompensatorParams:
    """The NN compensator of Eqs. (24), (27), (32), (33).

    Parameters
    ----------
    hidden : int
        ``L``, the number of tanh hidden nodes (paper: 8), at most
        :data:`MAX_HIDDEN`.
    S, Q : float
        Scalar gains of ``S = S·I`` and ``Q = Q·I`` in the tuning law (33).
    k : float
        The e-modification gain ``k`` of Eq. (33).
    Kb : float
        ``K_b`` of Eq. (27).
    KZ1, KZ2, KZ3 : float
        Robustifying gains of Eq. (32).
    ZM : float
        Bound ``Z_M`` on the ideal weights (not stated in the paper).
    delta : float
        The sign functions of ``v_2`` are ``tanh(x / delta)``; 0 is the exact
        sign (discontinuous: expect slow, chattering integration).
    use_nn : bool
        Include the network term ``Ŵᵀσ̂`` (off: the weights are frozen at
        their initial values and do not act; an ablation).
    use_robust : bool
        Include ``v_2`` (off: an ablation).
    seed : int
        Seed of ``numpy.random.default_rng`` for the initial ``V`` ~ U[-1, 1].
    anti_windup : bool
        Demand only what the actuator can deliver: ``T̃ = clip(T_des, T_lo,
        T_hi) - T`` with the actuator's ``output_range``. No effect for
        actuators with an unbounded range (the paper's); it keeps ``u_hat``
        and the weights bounded under saturation (:readme:`Beyond the paper: other actuators`).

    Raises
    ------
    TypeError, ValueError
        For a value of the wrong type (``hidden`` and ``seed`` are ints, the
        switches bools) or out of range: ``1 <= hidden <= MAX_HIDDEN``,
        ``S, Q > 0``, every other gain and ``delta >= 0``, ``seed >= 0``.
    """

    hidden: int = 8
    S: float = 8.0
    Q: float = 9.0
    k: float = 0.002
    Kb: float = 0.4
    KZ1: float = 5.2
    KZ2: float = 3.5
    KZ3: float = 5.8
    ZM: float = 1.0
    delta: float = 0.01
    use_nn: bool = True
    use_robust: bool = True
    seed: int = 0
    anti_windup: bool = True

    def __post_init__(self):
        hidden = _v.integer("CompensatorParams.hidden", self.hidden, minimum=1)
        if hidden > MAX_HIDDEN:
            raise ValueError(
                f"CompensatorParams.hidden must be <= {MAX_HIDDEN}, got {_v.shown(hidden)}: "
                f"the loop has 7 L + 5 states and its implicit solver a dense Jacobian, so a "
                f"20 s run of a larger network takes over a minute (64 nodes: up to 47 s, "
                f"128: 91 s, 256: 4 min; params.MAX_HIDDEN)")
        _set(self, "hidden", hidden)
        for name in ("S", "Q"):
            value = _v.real(f"CompensatorParams.{name}", getattr(self, name), positive=True)
            _set(self, name, value)
        for name in ("k", "Kb", "KZ1", "KZ2", "KZ3", "ZM", "delta"):
            _set(
                self,
                name,
                _v.real(f"CompensatorParams.{name}", getattr(self, name), nonnegative=True),
            )
        for name in ("use_nn", "use_robust", "anti_windup"):
            _set(self, name, _v.boolean(f"CompensatorParams.{name}", getattr(self, name)))
        _set(self, "seed", _v.integer("CompensatorParams.seed", self.seed, minimum=0))


@dataclass(frozen=True)
class TorqueLoopParams:
    """The rival compensator ``"torque_loop"``: integral action on the torque error.

    ``u̇ = K_T (T_des - T) + (dT_des/dt) / m₀`` (:mod:`pwlcomp.compensators`): the
    simplest compensator that uses the measured actuator output.

    Parameters
    ----------
    gain : float, optional
        ``K_T > 0`` (1/s). ``None``: the rule of
        :func:`pwlcomp.compensators.torque_loop.torque_loop_gain` (an inner-loop bandwidth
        ``bandwidth_factor`` times the plant's ``B/M`` on the flattest segment).
    nominal_slope : float, optional
        ``m₀ > 0`` of the feed-forward; ``None``: the geometric mean of the
        actuator model's smallest and largest positive slopes.
    bandwidth_factor : float
        ``> 0``, the factor of the rule.

    Raises
    ------
    TypeError, ValueError
        For a value that is not a positive finite real.
    """

    gain: float | None = None
    nominal_slope: float | None = None
    bandwidth_factor: float = 20.0

    def __post_init__(self):
        for name in ("gain", "nominal_slope"):
            v = getattr(self, name)
            if v is not None:
                _set(self, name, _v.real(f"TorqueLoopParams.{name}", v, positive=True))
        _set(self, "bandwidth_factor", _v.real("TorqueLoopParams.bandwidth_factor",
                                               self.bandwidth_factor, positive=True))


@dataclass(frozen=True)
class AdaptiveInverseParams:
    """The rival compensator ``"adaptive_inverse"``: known breakpoints, adapted slopes.

    The inverse of the actuator model with the configured actuator's
    breakpoints and slope estimates ``θ̂`` adapted online by a normalised
    least-squares law with projection onto ``[slope_min, slope_max]``
    (:mod:`pwlcomp.compensators`).

    Parameters
    ----------
    gain : float
        ``γ > 0`` (1/s): the rate of the normalised least-squares law (it
        adapts at about ``γ`` per second; 2000 brings the paper's loop to 3 %
        of PI alone's deviation, 500 to 6 %, 100 to 12 %). A sampled loop
        caps it at ``0.7 / Ts`` (:func:`pwlcomp.compensators.adaptive_inverse.adaptive_rate`).
    slope_min, slope_max : float, optional
        The projection's bounds, ``0 < slope_min < slope_max``; ``None``: half
        the actuator model's smallest positive slope and twice its largest.
    initial_slope : float, optional
        Every estimate's initial value, within the bounds; ``None``: the
        geometric mean of the bounds.

    Raises
    ------
    TypeError, ValueError
        For a value that is not a positive finite real, bounds with
        ``slope_min >= slope_max``, or an initial slope outside them.
    """

    gain: float = 2000.0
    slope_min: float | None = None
    slope_max: float | None = None
    initial_slope: float | None = None

    def __post_init__(self):
        _set(self, "gain", _v.real("AdaptiveInverseParams.gain", self.gain, positive=True))
        for name in ("slope_min", "slope_max", "initial_slope"):
            v = getattr(self, name)
            if v is not None:
                _set(self, name, _v.real(f"AdaptiveInverseParams.{name}", v, positive=True))
        lo, hi = self.slope_min, self.slope_max
        if lo is not None and hi is not None and not lo < hi:
            raise ValueError(f"AdaptiveInverseParams.slope_min must be < slope_max, got "
                             f"slope_min = {lo!r} >= slope_max = {hi!r}")
        m0 = self.initial_slope
        if m0 is not None and ((lo is not None and m0 < lo) or (hi is not None and m0 > hi)):
            raise ValueError(f"AdaptiveInverseParams.initial_slope must lie in [slope_min, "
                             f"slope_max] = [{lo!r}, {hi!r}], got {m0!r}")
