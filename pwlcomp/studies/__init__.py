"""Studies built on :func:`pwlcomp.simulate`: metrics, sweeps, the leaderboard, deploy.

====================  ========================================================
:mod:`~.measure`      :func:`metrics` of a run against a baseline
:mod:`~.sweeps`       many configurations in parallel; Monte Carlo
:mod:`~.leaderboard`  every compensator on every case (``pwlcomp bench``)
:mod:`~.deploy`       the digital-drive study (``pwlcomp deploy``)
:mod:`~.plots`        figures of runs and of the analysis
====================  ========================================================
"""

from .measure import metrics
from .sweeps import draw_configs, monte_carlo, sweep

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["metrics", "sweep", "monte_carlo", "draw_configs"]
