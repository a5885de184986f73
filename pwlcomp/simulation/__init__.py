"""Running a loop: :func:`simulate`, its output grid, its guard and its backends.

================  ============================================================
:mod:`~.driver`   :func:`simulate`: checks the arguments once, hands the run to
                  a backend, checks the result
:mod:`~.grid`     the output grid (:func:`time_grid`) and the sample instants
:mod:`~.guard`    what every backend shares: the run guard, the final checks,
                  the solver settings
:mod:`~.blocks`   the ``"blocks"`` backends (python-control runs the diagrams)
:mod:`~.fused`    the ``"fused"`` backends (the loops compiled by numba)
================  ============================================================
"""

from .driver import simulate
from .grid import time_grid

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["simulate", "time_grid"]
