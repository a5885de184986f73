"""Parameter sets: frozen, validated dataclasses; ``PaperConfig`` holds them all.

Each dataclass checks its fields in ``__post_init__``, which
``dataclasses.replace`` runs again, so an object that exists is valid.
Defaults are the values of the paper's Section 5; the values the paper does not
state are listed, with the reason for each choice, in the README.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

from . import _validate as _v
from .nonlinearity import Nonlinearity, PiecewiseLinear, check_actuator

__all__ = [
    "Friction",
    "PlantParams",
    "PIParams",
    "FilterParams",
    "CompensatorParams",
    "PaperConfig",
    "SamplingParams",
    "TorqueLoopParams",
    "AdaptiveInverseParams",
    "SAMPLING_METHODS",
    "MAX_DELAY",
    "as_config",
    "sampling_of",
    "MAX_HIDDEN",
]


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


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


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
        and the weights bounded under saturation (README, "Beyond the paper").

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

    ``u̇ = K_T (T_des - T) + (dT_des/dt) / m₀`` (:mod:`pwlcomp.rivals`): the
    simplest compensator that uses the measured actuator output.

    Parameters
    ----------
    gain : float, optional
        ``K_T > 0`` (1/s). ``None``: the rule of
        :func:`pwlcomp.rivals.torque_loop_gain` (an inner-loop bandwidth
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
    (:mod:`pwlcomp.rivals`).

    Parameters
    ----------
    gain : float
        ``γ > 0`` (1/s): the rate of the normalised least-squares law (it
        adapts at about ``γ`` per second; 2000 brings the paper's loop to 3 %
        of PI alone's deviation, 500 to 6 %, 100 to 12 %). A sampled loop
        caps it at ``0.7 / Ts`` (:func:`pwlcomp.rivals.adaptive_rate`).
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


#: the discretisations of the digital controller (:mod:`pwlcomp.discrete`)
SAMPLING_METHODS = ("euler", "capped")


@dataclass(frozen=True)
class SamplingParams:
    """The digital drive: sample time, computation delay, quantisation, discretisation.

    With ``PaperConfig.sampling`` set, the loop is sampled (README, "On a
    digital drive"; :mod:`pwlcomp.sampled`): at ``t_k = k Ts`` the controller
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
        Quantum of the velocity measurement (rad/s), ``>= 0``.
    T_quantum : float
        Quantum of the actuator-output measurement (N·m), ``>= 0``.
    method : {'euler', 'capped'}
        Discretisation of the controller (:mod:`pwlcomp.discrete`):
        ``'euler'`` is forward Euler for every state; ``'capped'`` is forward
        Euler with the stiff, ``T̃``-driven part of the ``u_hat`` update capped
        so that its gain per sample stays below the stability limit of the
        delayed inner torque loop, for the actuator's largest slope.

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
            _set(self, name, _v.real(f"SamplingParams.{name}", getattr(self, name),
                                     nonnegative=True))
        _v.choice("SamplingParams.method", self.method, SAMPLING_METHODS)


#: most samples of computation delay (a longer one is a different controller)
MAX_DELAY = 100


def _paper_actuator() -> PiecewiseLinear:
    return PiecewiseLinear.from_paper()


@dataclass(frozen=True)
class PaperConfig:
    """Everything a closed loop needs; the defaults are the paper's Section 5.

    Parameters
    ----------
    plant : PlantParams
        The servo of Eq. (7).
    pi : PIParams
        The PI law of Eq. (10).
    filter : FilterParams
        The filter that produces ``dT_des``.
    actuator : Nonlinearity
        The actuator ``T = P(u)``; by default the paper's four-segment map
        :meth:`PiecewiseLinear.from_paper() <pwlcomp.PiecewiseLinear.from_paper>`.
    compensator : CompensatorParams
        The NN compensator.
    sampling : SamplingParams or None
        ``None`` (the default): the paper's continuous loop; set, a sampled
        (digital) controller (see :class:`SamplingParams`).
    torque_loop : TorqueLoopParams
        The rival compensator of mode ``"torque_loop"``.
    adaptive_inverse : AdaptiveInverseParams
        The rival compensator of mode ``"adaptive_inverse"``.

    Raises
    ------
    TypeError
        If a part is not of its type (the actuator: not a simulable
        :class:`~pwlcomp.Nonlinearity`, see
        :func:`~pwlcomp.nonlinearity.check_actuator`).
    ValueError
        With ``sampling`` set: if ``pi.feedforward`` is on (a sampled loop has
        no ``dw_d/dt``) or ``filter.pole * sampling.Ts >= 2`` (the forward
        Euler filter would be unstable).

    Examples
    --------
    >>> cfg = PaperConfig()
    >>> cfg.plant.M, cfg.pi.Kp, cfg.compensator.hidden
    (0.015, 0.3, 8)
    >>> float(cfg.actuator(1.0))
    1.3
    """

    plant: PlantParams = field(default_factory=PlantParams)
    pi: PIParams = field(default_factory=PIParams)
    filter: FilterParams = field(default_factory=FilterParams)
    actuator: Nonlinearity = field(default_factory=_paper_actuator)
    compensator: CompensatorParams = field(default_factory=CompensatorParams)
    sampling: SamplingParams | None = None
    torque_loop: TorqueLoopParams = field(default_factory=TorqueLoopParams)
    adaptive_inverse: AdaptiveInverseParams = field(default_factory=AdaptiveInverseParams)

    def __post_init__(self):
        for f, kind in (
            ("plant", PlantParams),
            ("pi", PIParams),
            ("filter", FilterParams),
            ("compensator", CompensatorParams),
            ("torque_loop", TorqueLoopParams),
            ("adaptive_inverse", AdaptiveInverseParams),
        ):
            _v.instance(f"PaperConfig.{f}", getattr(self, f), kind)
        check_actuator("PaperConfig.actuator", self.actuator)
        if self.sampling is not None:
            _v.instance("PaperConfig.sampling", self.sampling, SamplingParams)
            self._check_sampling()

    def _check_sampling(self):
        s = self.sampling
        if self.pi.feedforward:
            raise ValueError("PaperConfig.sampling: the digital controller reads w_d, w and T "
                             "only, so PIParams.feedforward (which needs dw_d/dt) must be "
                             "False in a sampled loop")
        if not self.filter.pole * s.Ts < 2.0:  # forward Euler of z' = T_des - pole z
            raise ValueError(
                f"PaperConfig.sampling.Ts = {s.Ts!r} is too long for the derivative filter's "
                f"pole {self.filter.pole!r} rad/s: forward Euler needs pole * Ts < 2 (got "
                f"{self.filter.pole * s.Ts:.3g}); use a shorter Ts or a slower filter")

    @property
    def sampled(self) -> bool:
        """Whether the loop is a sampled-data loop (``sampling`` is set)."""
        return self.sampling is not None

    def to_dict(self) -> dict:
        """Every parameter as plain data (JSON-ready; ``sampling`` is ``None`` when unset).

        Returns
        -------
        dict
            ``{"plant", "pi", "filter", "actuator", "compensator", "sampling"}``,
            each a dict of its fields (``plant["friction"]`` a dict or ``None``;
            the actuator's from :meth:`~pwlcomp.Nonlinearity.to_dict`;
            ``sampling`` ``None`` for a continuous loop).
        """
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "actuator":
                out[f.name] = value.to_dict()
            else:
                out[f.name] = None if value is None else asdict(value)
        return out


def sampling_of(config: PaperConfig) -> SamplingParams:
    """``config.sampling``, which the caller needs set (a sampled loop, an export).

    Parameters
    ----------
    config : PaperConfig

    Returns
    -------
    SamplingParams

    Raises
    ------
    ValueError
        If ``config.sampling`` is ``None``.
    """
    if config.sampling is None:
        raise ValueError("config.sampling must be set here (a sampled loop): use "
                         "pwlcomp.design_for_sampling(config, Ts) or a [sampling] table")
    return config.sampling


def as_config(config, name: str = "config") -> PaperConfig:
    """``config`` if it is a :class:`PaperConfig`; ``None`` gives the paper's.

    Parameters
    ----------
    config : PaperConfig or None
        The configuration to check.
    name : str
        The argument's name, for the error message.

    Returns
    -------
    PaperConfig
        ``config``, or ``PaperConfig()`` for ``None``.

    Raises
    ------
    TypeError
        For anything else.
    """
    return _v.instance(name, config, PaperConfig, default=PaperConfig)
