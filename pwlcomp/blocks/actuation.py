"""The actuator ``T = P(u)`` as a block, computed from its kernel (:mod:`pwlcomp.nonlinearity`)."""

from __future__ import annotations

import math

import control as ct
import numpy as np

from ..nonlinearity import IDEAL, Nonlinearity, check_actuator
from ..nonlinearity.kernels import actuator_output, actuator_rate

__all__ = ["actuator"]


def actuator(
    nonlinearity: Nonlinearity | None = None,
    name: str = "actuator",
    input: str = "u",
    change=None,
):
    """The actuator ``T = P(u)`` as a block (static, or with its memory as states).

    ::

        u ──▶┌ P(·) ┐──▶ T

    Both backends compute the actuator from its :meth:`Nonlinearity.kernel
    <pwlcomp.Nonlinearity.kernel>` through
    :func:`~pwlcomp.nonlinearity.kernels.actuator_output` and
    :func:`~pwlcomp.nonlinearity.kernels.actuator_rate`.

    Parameters
    ----------
    nonlinearity : Nonlinearity, optional
        The actuator model; ``None`` is the ideal actuator ``T = u``.
    name : str
        Block name.
    input : str
        Name of the input signal (``"T_des"`` wires the actuator straight to
        the PI output in an implicit interconnection).
    change : pwlcomp.signals.faults.ActuatorChange, optional
        From ``change.time`` on, the actuator is ``change.actuator``.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``u`` (or the name given as ``input``); output ``T``; the
        model's states (``m`` for backlash).

    Raises
    ------
    TypeError
        If ``nonlinearity`` is not a simulable :class:`~pwlcomp.Nonlinearity`.
    ValueError
        If ``change.actuator`` cannot replace the actuator mid-run (another
        kind of kernel or other states).

    Examples
    --------
    >>> from pwlcomp import PiecewiseLinear
    >>> sys = actuator(PiecewiseLinear.from_paper())
    >>> float(sys.output(0, [], [1.0])[0])
    1.3
    """
    if nonlinearity is not None and not isinstance(nonlinearity, Nonlinearity):
        raise TypeError(f"nonlinearity must be a Nonlinearity or None, got {nonlinearity!r}")
    nl = IDEAL if nonlinearity is None else check_actuator("nonlinearity", nonlinearity)
    if change is not None:
        change.check_compatible(nl)
    before = nl.kernel()
    after = before if change is None else change.actuator.kernel()
    t_f = math.inf if change is None else change.time
    memory = nl.nstates > 0

    def updfcn(t, x, u, params):
        k = after if t >= t_f else before
        return np.array([actuator_rate(k.kind, x[0], u[0], k.knots, k.values, k.slopes,
                                       k.params)])

    def outfcn(t, x, u, params):
        k = after if t >= t_f else before
        m = x[0] if memory else 0.0
        return np.array([actuator_output(k.kind, m, u[0], k.knots, k.values, k.slopes,
                                         k.params)])

    sys = ct.NonlinearIOSystem(
        updfcn if memory else None, outfcn, inputs=[input], outputs=["T"],
        states=list(nl.state_names) if memory else None, name=name,
    )
    sys.x0 = nl.initial_state()
    return sys
