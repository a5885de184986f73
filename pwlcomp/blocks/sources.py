"""Signal sources (references, disturbances inside a loop) and the initial state of a diagram."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import control as ct
import numpy as np

__all__ = ["signal_source", "initial_state"]


def signal_source(
    func: Callable[[float], Sequence[float]], outputs: Sequence[str], name: str,
    dt: float = 0,
):
    """A block with no input whose outputs are ``func(t)`` (references, disturbances).

    Evaluating a signal inside the loop keeps its edges sharp: the solver sees
    the true discontinuity instead of a linear interpolation between samples.

    Parameters
    ----------
    func : callable
        ``t -> values``, one value per output (a sequence or array of
        ``len(outputs)`` numbers); a pure function of ``t``, since the solver
        evaluates it at trial times in any order.
    outputs : sequence of str
        The output signals' names.
    name : str
        Block name.
    dt : float
        python-control's time base: ``0`` (the default) for a continuous-time
        block, a sample time for a discrete-time one (a sampled loop's
        reference), whose output is then ``func`` at the sample instants.

    Returns
    -------
    control.NonlinearIOSystem
        No input and no state; the outputs ``outputs``.

    Examples
    --------
    >>> src = signal_source(lambda t: (t, 2.0 * t), ["a", "b"], "src")
    >>> src.output(1.5, [], []).tolist()
    [1.5, 3.0]
    """
    outputs = list(outputs)

    def outfcn(t, x, u, params):
        return np.asarray(func(t), dtype=float).reshape(len(outputs))

    sys = ct.NonlinearIOSystem(None, outfcn, inputs=0, outputs=outputs, name=name, dt=dt)
    sys.x0 = np.zeros(0)
    return sys


def initial_state(sys) -> np.ndarray:
    """The initial state of any system built from pwlcomp's blocks (a new array).

    ``control.interconnect`` keeps its subsystems but not their initial
    states, and ``control.input_output_response`` starts from zero by default,
    which silently zeroes the NN's random initial weights. This walks the
    interconnection (nested ones too): a pwlcomp block contributes its
    initial state (the NN's weights, a backlash's memory), any other block
    zeros. Pass the result as ``X0``.

    Parameters
    ----------
    sys : control.InputOutputSystem
        A pwlcomp block, a loop from :func:`closed_loop`, or your own
        ``control.interconnect`` of blocks.

    Returns
    -------
    numpy.ndarray
        ``sys.nstates`` values, in the order of ``sys.state_labels``.

    Raises
    ------
    ValueError
        If the blocks' initial states do not add up to ``sys.nstates`` (a
        block whose ``x0`` has the wrong length).

    Examples
    --------
    >>> import control as ct
    >>> from pwlcomp import CompensatorParams, nn_compensator, nn_initial_state
    >>> nn = nn_compensator()
    >>> mine = ct.interconnect([nn], inputs=list(nn.input_labels), outputs=["u"])
    >>> bool(np.array_equal(initial_state(mine), nn_initial_state(CompensatorParams())))
    True
    """
    subsystems = getattr(sys, "syslist", None)
    if subsystems is not None:
        parts = [initial_state(s) for s in subsystems]
        x0 = np.concatenate(parts) if parts else np.zeros(0)
    else:
        x0 = np.asarray(getattr(sys, "x0", np.zeros(sys.nstates)), dtype=float).reshape(-1)
    if x0.shape[0] != sys.nstates:
        raise ValueError(f"initial_state: {sys.name} has {sys.nstates} states but its "
                         f"blocks give {x0.shape[0]} initial values")
    return np.array(x0, dtype=float)
