"""Actuator models: the interface every actuator provides, and every kind of actuator.

:class:`Nonlinearity` spells out what the rest of pwlcomp asks an actuator
(python-control's ``DescribingFunctionNonlinearity`` is the model): the
compiled-kernel data (:meth:`~Nonlinearity.kernel`), its block's states, its
inverse model, its linear segments and slopes, a worn copy and a Monte Carlo
draw. Callers ask; they never test the type. A new actuator kind is one class
in this package (plus its tests) as long as its output is a piecewise-linear map or a
play (backlash); a genuinely new kind of kernel adds one branch to
:func:`~pwlcomp.nonlinearity.kernels.actuator_output` /
:func:`~pwlcomp.nonlinearity.kernels.actuator_rate`, which both backends call.

``PiecewiseLinear`` is the paper's actuator characteristic ``T = P(u)``
(Eq. 5) generalised to any number of segments. Its evaluation is the kernel
:func:`~pwlcomp.nonlinearity.kernels.pwl_map`, shared by the block-diagram and the
fused backends (:mod:`pwlcomp.nonlinearity.kernels` holds every actuator kernel).

::

          T
          |        / slope m_K
          |      /
          |    / m_1           P is continuous, P(0) = 0, and linear
     -----+--/--------- u      between consecutive breakpoints
         /|
   m_0 /  |

The package: :mod:`~pwlcomp.nonlinearity.base` (the interface and its checks),
:mod:`~pwlcomp.nonlinearity.maps` (the static piecewise-linear maps) and
:mod:`~pwlcomp.nonlinearity.backlash`.
"""

from .backlash import Backlash
from .base import Nonlinearity
from .base import check_actuator as check_actuator
from .base import check_inverse_kernel as check_inverse_kernel
from .base import relative_factors as relative_factors
from .describing import biased_describing_function
from .maps import IDEAL as IDEAL
from .maps import DeadZone, PiecewiseLinear, Saturation

#: the public names of this layer (part of ``pwlcomp.__all__``)
__all__ = ["PiecewiseLinear", "DeadZone", "Saturation", "Backlash", "Nonlinearity",
           "biased_describing_function"]
