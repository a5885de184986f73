"""A scenario: one closed loop to build or run, validated once.

:class:`Scenario` holds what every loop and every backend is given — the
configuration, the mode, the reference, the faults (a load disturbance,
sensor noise, an actuator change) and the fixed inverse's assumed model —
and, set by :func:`pwlcomp.simulate`, the output grid. Its fields are checked
when it is made, so that :func:`~pwlcomp.loops.continuous.closed_loop`,
:func:`~pwlcomp.loops.layout.state_layout` and the backends take it as it is.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from .. import _validate as _v
from ..compensators import COMPENSATORS, Compensator
from ..nonlinearity import IDEAL, Nonlinearity, check_actuator
from ..params.paper import PaperConfig, as_config
from ..signals.faults import ActuatorChange, MeasurementNoise
from ..signals.references import make_reference
from .modes import check_mode

__all__ = ["Scenario", "Part"]


@dataclass(frozen=True, eq=False)
class Scenario:
    """One closed loop: its configuration, mode and signals, checked once.

    Parameters
    ----------
    config : PaperConfig or None
        All parameters; the paper's for ``None``.
    mode : str
        One of :data:`pwlcomp.MODES`.
    reference : None, str, Reference or callable
        ``None``: the loop's input is ``w_d``; otherwise the reference
        (:func:`~pwlcomp.signals.references.make_reference`'s result is kept).
    disturbance : callable, optional
        ``t -> T_d``.
    noise : MeasurementNoise, optional
        Sensor noise on ``w`` and ``T``.
    actuator_change : ActuatorChange, optional
        The actuator changes mid-run (of the same kind as the configured one).
    inverse_model : Nonlinearity, optional
        Mode ``"inverse"``: the model the fixed inverse inverts; the
        configured actuator by default.
    t : numpy.ndarray, optional
        The output grid (the sample instants of a sampled loop), as
        :func:`pwlcomp.simulate` made it.
    states : bool
        Whether a run's response keeps the loop's states (``pwlcomp.simulate``'s
        ``states``); ``False``: the outputs only.

    Raises
    ------
    ValueError
        For an unknown mode or reference, or an actuator change of another
        kind than the actuator.
    TypeError
        For a wrong config, model, disturbance, noise or actuator-change type.

    Examples
    --------
    >>> s = Scenario(PaperConfig(), "nn", "sine")
    >>> s.compensator.block_name, s.sampled, s.reference.name
    ('nn', False, 'sine')
    """

    config: PaperConfig
    mode: str = "nn"
    reference: Any = None
    disturbance: Callable | None = None
    noise: MeasurementNoise | None = None
    actuator_change: ActuatorChange | None = None
    inverse_model: Nonlinearity | None = None
    t: np.ndarray | None = None
    states: bool = True

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "config", as_config(self.config))
        set_(self, "states", _v.boolean("states", self.states))
        check_mode(self.mode)
        if self.reference is not None:
            set_(self, "reference", make_reference(self.reference))
        if self.disturbance is not None and not callable(self.disturbance):
            raise TypeError(f"disturbance must be callable t -> T_d, got {self.disturbance!r}")
        if self.noise is not None and not isinstance(self.noise, MeasurementNoise):
            raise TypeError(f"noise must be a MeasurementNoise, got {self.noise!r}")
        change = self.actuator_change
        if change is not None and not isinstance(change, ActuatorChange):
            raise TypeError(f"actuator_change must be an ActuatorChange, got {change!r}")
        if change is not None:
            change.check_compatible(self.config.actuator)
        if self.inverse_model is not None:
            check_actuator("inverse_model", self.inverse_model)

    @property
    def grid(self) -> np.ndarray:
        """The output grid ``t``; a ``ValueError`` if it was not set.

        Raises
        ------
        ValueError
            If ``t`` is ``None`` (a runner needs the grid
            :func:`pwlcomp.simulate` makes).
        """
        if self.t is None:
            raise ValueError("Scenario.t must be set to run the loop (pwlcomp.simulate sets "
                             "it); got None")
        return np.asarray(self.t, dtype=float)

    @property
    def sampled(self) -> bool:
        """Whether the loop is a sampled-data loop (``config.sampling`` set)."""
        return self.config.sampled

    @property
    def compensator(self) -> Compensator | None:
        """The mode's compensator; ``None`` for PI alone (``"linear"``, ``"pwl"``)."""
        return COMPENSATORS.get(self.mode)

    @property
    def model(self) -> Nonlinearity:
        """The actuator model the controller assumes (``inverse_model`` or the actuator)."""
        return self.config.actuator if self.inverse_model is None else self.inverse_model

    @property
    def actuator(self) -> Nonlinearity:
        """The actuator in the loop: the ideal ``T = u`` in mode ``"linear"``."""
        return IDEAL if self.mode == "linear" else self.config.actuator

    @property
    def change(self) -> ActuatorChange | None:
        """The actuator change, ``None`` in mode ``"linear"`` (its actuator is ideal)."""
        return None if self.mode == "linear" else self.actuator_change


class Part(NamedTuple):
    """One block of a loop that has states: its name, its states and how to build it.

    Parameters
    ----------
    name : str
        The block's name (its states' prefix in the interconnection).
    states : list of str
        Its states, in order.
    x0 : numpy.ndarray
        Their initial values.
    build : callable
        ``() -> control.NonlinearIOSystem``, the block itself.
    """

    name: str
    states: list
    x0: np.ndarray
    build: Callable
