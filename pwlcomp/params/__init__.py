"""Parameters: frozen, validated dataclasses, and the TOML files that hold them.

Each dataclass checks its fields in ``__post_init__``, which
``dataclasses.replace`` runs again, so an object that exists is valid; an
error names the field and the value. :class:`PaperConfig` holds them all, with
the paper's Section 5 as its defaults.

=========================  ====================================================
:mod:`~.loop`              the plant (Eq. 7) and its friction, the PI law, the
                           derivative filter
:mod:`~.compensators`      the NN compensator (Eqs. 24–33) and the two rivals
:mod:`~.sampling`          the digital drive (sample time, delay, quantisation)
:mod:`~.paper`             :class:`PaperConfig`, which holds them all
:mod:`~.toml`              configuration files: read and write a
                           :class:`PaperConfig`
=========================  ====================================================
"""

from .compensators import AdaptiveInverseParams, CompensatorParams, TorqueLoopParams
from .loop import FilterParams, Friction, PIParams, PlantParams
from .paper import PaperConfig
from .paper import as_config as as_config
from .paper import observer_plant as observer_plant
from .paper import sampling_of as sampling_of
from .sampling import ObserverParams, SamplingParams
from .toml import ConfigError, dumps_config, load_config, loads_config

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["Friction", "PlantParams", "PIParams", "FilterParams", "CompensatorParams",
           "TorqueLoopParams", "AdaptiveInverseParams", "SamplingParams", "ObserverParams",
           "PaperConfig", "ConfigError", "load_config", "loads_config", "dumps_config"]
