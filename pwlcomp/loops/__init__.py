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
from .layout import Layout, layout
from .modes import LOOP_OUTPUTS, MODES, PAPER_MODES, check_mode
from .sampled import sampled_loop
from .scenario import Scenario

__all__ = ["closed_loop", "sampled_loop", "Scenario", "layout", "Layout", "MODES",
           "PAPER_MODES", "LOOP_OUTPUTS", "check_mode"]
