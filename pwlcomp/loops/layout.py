"""The state layout of a loop, without building it: what the compiled backends share.

The block diagram (:func:`pwlcomp.closed_loop`) and the compiled loops must
agree on the states' order, names and initial values. Both read them from the
same list of parts (:func:`pwlcomp.loops.continuous.parts`,
:func:`pwlcomp.loops.sampled.parts`), which :func:`state_layout` reads without
building a single ``NonlinearIOSystem``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import continuous, sampled
from .scenario import Scenario

__all__ = ["Layout", "state_layout"]


class Layout(NamedTuple):
    """A loop's name, inputs and states, as its diagram has them.

    Parameters
    ----------
    name : str
        The system's name (``loop_<mode>`` or ``sampled_<mode>``).
    input_labels : list of str
        Its external inputs (none when the reference is inside the loop).
    state_labels : list of str
        Every state, prefixed with its block's name, in the diagram's order.
    x0 : numpy.ndarray
        The initial state, in that order.
    """

    name: str
    input_labels: list
    state_labels: list
    x0: np.ndarray

    def position(self, label: str) -> int:
        """The position of the state ``label``, ``-1`` if the loop has none of that name.

        Parameters
        ----------
        label : str
            A state's label (``"plant_w"``).

        Returns
        -------
        int
        """
        return self.state_labels.index(label) if label in self.state_labels else -1


def state_layout(scenario: Scenario) -> Layout:
    """The name, inputs, state labels and initial state of ``scenario``'s loop.

    The same as those of :func:`pwlcomp.closed_loop` for the scenario (tested
    for every mode, continuous and sampled), read from the loop's parts.

    Parameters
    ----------
    scenario : Scenario
        The loop.

    Returns
    -------
    Layout

    Examples
    --------
    >>> from pwlcomp import PaperConfig
    >>> lay = state_layout(Scenario(PaperConfig(), "nn", "sine"))
    >>> lay.name, lay.state_labels[:4], len(lay.x0)
    ('loop_nn', ['plant_w', 'pi_xi', 'filter_z', 'nn_u_hat'], 61)
    """
    ps = (sampled.parts if scenario.sampled else continuous.parts)(scenario)
    labels = [f"{p.name}_{s}" for p in ps for s in p.states]
    x0 = np.concatenate([np.asarray(p.x0, dtype=float).reshape(-1) for p in ps])
    if scenario.reference is not None:
        inputs = []
    elif scenario.config.pi.feedforward and not scenario.sampled:
        inputs = ["w_d", "dw_d"]
    else:
        inputs = ["w_d"]
    prefix = "sampled" if scenario.sampled else "loop"
    return Layout(f"{prefix}_{scenario.mode}", inputs, labels, x0)
