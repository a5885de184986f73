"""The fixed inverse ``u = P̂⁻¹(T_des)`` of an assumed actuator model (mode ``"inverse"``)."""

from __future__ import annotations

import control as ct
import numpy as np

from ..blocks._common import _check
from ..blocks.filter import inverse_rate_scale
from ..nonlinearity import Nonlinearity, check_actuator, check_inverse_kernel
from ..nonlinearity.kernels import inverse_output
from ..params.loop import FilterParams
from ..params.paper import sampling_of
from .base import Compensator

__all__ = ["inverse_actuator", "FixedInverse", "INVERSE"]


def inverse_actuator(
    model: Nonlinearity, name: str = "inverse", filter: FilterParams | None = None,
    dt: float = 0,
):
    """A fixed inverse ``u = P̂⁻¹(T_des)`` of an assumed actuator model.

    For a static model this is its (right-)inverse map. For a model whose
    inverse needs the direction of the demand (``model.inverse_needs_rate``:
    backlash, ``u = T_des/m + (width/2) sgn(dT_des/dt)``) the block also takes
    ``dT_des`` from the derivative filter, whose ``FilterParams`` (``filter``)
    rescale it to a unit-slope derivative.

    Parameters
    ----------
    model : Nonlinearity
        The assumed actuator model (its :meth:`~Nonlinearity.inverse_kernel`).
    name : str
        Block name.
    filter : FilterParams, optional
        The derivative filter feeding ``dT_des`` (the paper's by default).
    dt : float
        The block's timebase: 0 (continuous) or the sample time of a sampled
        loop (the block is static either way).

    Returns
    -------
    control.NonlinearIOSystem
        Input ``T_des`` (and ``dT_des`` when the inverse needs the rate);
        output ``u``.

    Raises
    ------
    TypeError
        If ``model`` is not a simulable actuator or has no inverse, or
        ``filter`` is not a :class:`~pwlcomp.FilterParams`.

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> inv = inverse_actuator(PiecewiseLinear.from_paper())
    >>> round(float(inv.output(0, [], [1.3])[0]), 12)
    1.0
    """
    model = check_actuator("model", model)
    k = check_inverse_kernel(model)
    fp = _check(filter, FilterParams, "filter")
    scale = inverse_rate_scale(fp)
    uses_rate = model.inverse_needs_rate

    def outfcn(t, x, u, params):
        rate = scale * u[1] if uses_rate else 0.0
        return np.array([inverse_output(k.kind, u[0], rate, k.knots, k.values, k.slopes,
                                        k.params)])

    inputs = ["T_des", "dT_des"] if uses_rate else ["T_des"]
    sys = ct.NonlinearIOSystem(None, outfcn, inputs=inputs, outputs=["u"], name=name, dt=dt)
    sys.x0 = np.zeros(0)
    return sys


class FixedInverse(Compensator):
    """The fixed inverse of an assumed actuator model, mode ``"inverse"`` (block ``inverse``).

    A static map of ``T_des`` (and, for a model whose inverse needs the demand's
    direction, of ``dT_des``): no state, no measured ``T``. The model is the
    scenario's ``inverse_model``, the configuration's actuator by default.
    """

    mode = "inverse"
    block_name = "inverse"
    measures_T = False
    #: the filter's block comes after the inverse and the actuator in the diagram
    filter_first = False

    def uses_filter(self, config, model):
        return bool(model.inverse_needs_rate)

    def state_names(self, config, sampled=False):
        return []

    def block(self, config, model):
        return inverse_actuator(model, name=self.block_name, filter=config.filter)

    def discrete_block(self, config, model, measured_T="T_m"):
        return inverse_actuator(model, name=self.block_name, filter=config.filter,
                                dt=sampling_of(config).Ts)

    def compiled_params(self, config, model):
        return {"inverse": check_inverse_kernel(model)}


#: the fixed inverse (:class:`FixedInverse`)
INVERSE = FixedInverse()
