"""The closed loops: the paper's Fig. 5 and its baselines, continuous and sampled.

====================================  =========================================
:mod:`~pwlcomp.loops.modes`           the modes there are, their codes in the
                                      compiled loops, the loops' outputs
:mod:`~pwlcomp.loops.scenario`        :class:`Scenario`: one loop to build or
                                      run, checked once
:mod:`~pwlcomp.loops.continuous`      :func:`closed_loop`: the continuous
                                      interconnection
:mod:`~pwlcomp.loops.sampled`         the sampled-data loop (``config.sampling``
                                      set)
:mod:`~pwlcomp.loops.discrete`        the digital controller's one pure step
:mod:`~pwlcomp.loops.layout`          a loop's states without building it (what
                                      the compiled backends read)
====================================  =========================================
"""

from .continuous import closed_loop
from .layout import Layout as Layout
from .layout import state_layout as state_layout
from .modes import LOOP_OUTPUTS, MODES
from .modes import PAPER_MODES as PAPER_MODES
from .modes import check_mode as check_mode
from .sampled import sampled_loop as sampled_loop
from .scenario import Scenario as Scenario

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["closed_loop", "MODES", "LOOP_OUTPUTS"]
