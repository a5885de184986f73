"""The closed loops: the paper's Fig. 5 and its baselines, continuous and sampled.

:func:`closed_loop` wires the blocks with ``control.interconnect``
(:mod:`~.continuous`); with ``config.sampling`` set it builds the sampled-data
loop instead (:mod:`~.sampled`), whose digital controller is one pure step
(:mod:`~.discrete`).
"""

from .continuous import LOOP_OUTPUTS, MODES, closed_loop

__all__ = ["closed_loop", "MODES", "LOOP_OUTPUTS"]
