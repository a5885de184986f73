"""The ``"fused"`` backends: each loop as one numba-compiled function.

:mod:`~.continuous` packs the parameters and drives the continuous loop, whose
right-hand side is :mod:`~.rhs` and whose integrator is the compiled BDF of
:mod:`~.bdf`; :mod:`~.sampled` is the sampled loop over its samples;
:mod:`~.precompile` compiles both where the package is built.
"""

from .continuous import compiled_cache_is_warm, simulate_fused, warm_up
from .sampled import simulate_sampled_fused

__all__ = ["simulate_fused", "simulate_sampled_fused", "warm_up", "compiled_cache_is_warm"]
