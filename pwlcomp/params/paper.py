"""Parameter sets: frozen, validated dataclasses; ``PaperConfig`` holds them all.

Each dataclass checks its fields in ``__post_init__``, which
``dataclasses.replace`` runs again, so an object that exists is valid.
Defaults are the values of the paper's Section 5; the values the paper does not
state are listed, with the reason for each choice, in the README.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

from .. import _validate as _v
from ..nonlinearity import Nonlinearity, PiecewiseLinear, check_actuator
from .compensators import AdaptiveInverseParams, CompensatorParams, TorqueLoopParams
from .loop import FilterParams, PIParams, PlantParams
from .sampling import SamplingParams

__all__ = ["PaperConfig", "as_config", "sampling_of", "observer_plant"]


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
        no ``dw_d/dt``), ``filter.pole * sampling.Ts >= 2`` (the forward
        Euler filter would be unstable), or ``sampling.observer`` reads the
        configuration's plant and its ``B`` is 0.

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
        if s.observer is not None and s.observer.plant is None and not self.plant.B > 0:
            raise ValueError(
                f"PaperConfig.sampling.observer: the torque observer's model is the "
                f"configuration's plant (observer.plant = None), whose B = {self.plant.B!r}; "
                "it needs B > 0 (it inverts the ZOH step exp(-B Ts/M)): give "
                "ObserverParams(plant=PlantParams(M, B)) with B > 0")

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


def observer_plant(config: PaperConfig) -> tuple[float, float] | None:
    """``(M̂, B̂)`` of the torque observer, ``None`` without one (or without sampling).

    Parameters
    ----------
    config : PaperConfig

    Returns
    -------
    tuple of float or None
        The observer's model plant (:class:`~pwlcomp.params.sampling.ObserverParams`):
        its ``plant``, or the configuration's (friction not included).

    Examples
    --------
    >>> from pwlcomp import ObserverParams, PlantParams, SamplingParams
    >>> observer_plant(PaperConfig(sampling=SamplingParams(1e-3, observer=ObserverParams())))
    (0.015, 0.951)
    >>> observer_plant(PaperConfig()) is None
    True
    """
    s = config.sampling
    if s is None or s.observer is None:
        return None
    p = config.plant if s.observer.plant is None else s.observer.plant
    return p.M, p.B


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
