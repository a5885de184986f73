"""The derivative filter ``gain·s/(s + pole)`` (the paper's ``s/(s+100)``): kernels, step, block."""

from __future__ import annotations

import control as ct
import numpy as np

from .._jit import jitable
from ..params.loop import FilterParams
from ._common import _check

__all__ = [
    "filter_output",
    "filter_rate",
    "derivative_filter",
    "inverse_rate_scale",
    "filter_update",
]


@jitable
def filter_output(z, T_des, pole, gain):
    """Output of ``gain s/(s+pole)`` realised as ``ż = T_des - pole z``.

    Parameters
    ----------
    z : float
        The filter's state.
    T_des : float
        Its input.
    pole, gain : float
        As in :class:`~pwlcomp.FilterParams`.

    Returns
    -------
    float
        ``dT_des = gain (T_des - pole z)``.
    """
    return gain * (T_des - pole * z)


@jitable
def filter_rate(z, T_des, pole):
    """State equation of the derivative filter: ``ż = T_des - pole z``.

    Parameters
    ----------
    z : float
        The filter's state.
    T_des : float
        Its input.
    pole : float
        The filter's pole.

    Returns
    -------
    float
        ``ż``.
    """
    return T_des - pole * z


def derivative_filter(params: FilterParams | None = None, name: str = "filter"):
    """``dT_des = gain · s/(s + pole) · T_des``, the paper's ``s/(s+100)``.

    ::

        T_des ──▶┌ gain·s/(s+p) ┐──▶ dT_des

    With ``gain = pole`` the output is a unit-slope derivative below ``pole``
    rad/s; with the paper's literal ``gain = 1`` it is that derivative divided
    by ``pole``.

    Parameters
    ----------
    params : FilterParams, optional
        ``pole`` and ``gain``; the paper's ``s/(s+100)`` by default.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``T_des``; output ``dT_des``; state ``z``.

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`~pwlcomp.FilterParams`.

    Examples
    --------
    >>> sys = derivative_filter()
    >>> float(sys.output(0, [0.0], [1.0])[0])   # a step of T_des: gain * T_des at first
    1.0
    """
    p = _check(params, FilterParams, "params")
    pole, gain = p.pole, p.gain

    def updfcn(t, x, u, params):
        return np.array([filter_rate(x[0], u[0], pole)])

    def outfcn(t, x, u, params):
        return np.array([filter_output(x[0], u[0], pole, gain)])

    sys = ct.NonlinearIOSystem(
        updfcn, outfcn, inputs=["T_des"], outputs=["dT_des"], states=["z"], name=name
    )
    sys.x0 = np.zeros(1)
    return sys


def inverse_rate_scale(fp: FilterParams) -> float:
    """``pole / gain``: turns the derivative filter's output into ``dT_des/dt``.

    Parameters
    ----------
    fp : FilterParams
        The filter ``gain·s/(s + pole)``.

    Returns
    -------
    float
        The factor on the filter's output.
    """
    return fp.pole / fp.gain


@jitable
def filter_update(z, T_des, pole, Ts):
    """The derivative filter's step: forward Euler of ``z' = T_des - pole z``.

    Parameters
    ----------
    z : float
        The filter's state at this sample.
    T_des : float
        Its input at this sample.
    pole : float
        The filter's pole (1/s, :class:`~pwlcomp.FilterParams`).
    Ts : float
        Sample time (s).

    Returns
    -------
    float
        ``z + Ts (T_des - pole z)``, the state at the next sample
        (:func:`~pwlcomp.blocks.filter.filter_rate`).
    """
    return z + Ts * filter_rate(z, T_des, pole)
