"""The interface every compensator provides: what a loop and a backend ask of it.

A compensator sits between the PI law's ``T_des`` and the actuator's command
``u``. The loops (:mod:`pwlcomp.loops`) and the backends never branch on which
compensator it is in Python: they ask the object registered for the mode
(:data:`pwlcomp.compensators.COMPENSATORS`), the way they ask an actuator
(:class:`~pwlcomp.nonlinearity.Nonlinearity`). What they ask:

===========================  ==================================================
``mode``, ``block_name``     its mode in :data:`pwlcomp.MODES`; its block's name
                             (the prefix of its states: ``nn_u_hat``)
``measures_T``               whether it reads the measured actuator output
                             (the sensor noise on ``T`` then reaches it)
``uses_filter(c, model)``    whether it reads ``dT_des`` from the derivative
                             filter (the filter block is then in the loop)
``state_names(c, sampled)``  its states, in order (a sampled controller may
                             remember more: the adaptive inverse its commands)
``initial_state(...)``       their initial values
``block(c, model)``          the continuous block, a ``NonlinearIOSystem``
``discrete_block(...)``      the sampled block (``dt = Ts``): its step
``compiled_params(c, m)``    the named numbers the compiled loops read
===========================  ==================================================

A compensator's equations are its own module's kernels (``@jitable``), called
by its blocks from Python and compiled into both fused loops; the compiled
loops select them with one integer mode code each (the branches ARCHITECTURE.md
lists), because numba cannot dispatch on an object.
"""

from __future__ import annotations

import numpy as np

from ..nonlinearity import Nonlinearity
from ..params.paper import PaperConfig

__all__ = ["Compensator", "remember_last"]


class Compensator:
    """Base class: one compensator of the loop (one module of this package each).

    Subclasses set the class attributes and implement the methods that raise
    ``NotImplementedError``; the rest have defaults.

    Examples
    --------
    >>> from pwlcomp.compensators import COMPENSATORS
    >>> nn = COMPENSATORS["nn"]
    >>> nn.block_name, nn.measures_T, nn.state_names(PaperConfig())[:2]
    ('nn', True, ['u_hat', 'V[0,0]'])
    """

    #: the mode that selects it (one of :data:`pwlcomp.MODES`)
    mode: str = ""
    #: its block's name in a diagram: the prefix of its states
    block_name: str = ""
    #: whether it reads the measured actuator output ``T``
    measures_T: bool = True
    #: the derivative filter's block comes before the compensator's in the diagram
    #: (else after the actuator's): the order of the loop's states
    filter_first: bool = True

    def uses_filter(self, config: PaperConfig, model: Nonlinearity) -> bool:
        """Whether the compensator reads ``dT_des`` (the derivative filter's output).

        Parameters
        ----------
        config : PaperConfig
            The configuration.
        model : Nonlinearity
            The actuator model the controller assumes.

        Returns
        -------
        bool
        """
        return True

    def state_names(self, config: PaperConfig, sampled: bool = False) -> list[str]:
        """The names of its states, in order, without the block's prefix.

        Parameters
        ----------
        config : PaperConfig
            The configuration.
        sampled : bool
            For the digital controller (``True``) or the continuous block.

        Returns
        -------
        list of str

        Raises
        ------
        NotImplementedError
            In the base class.
        """
        raise NotImplementedError

    def initial_state(self, config: PaperConfig, sampled: bool = False) -> np.ndarray:
        """The initial values of :meth:`state_names`.

        Parameters
        ----------
        config : PaperConfig
            The configuration.
        sampled : bool
            For the digital controller or the continuous block.

        Returns
        -------
        numpy.ndarray
        """
        return np.zeros(len(self.state_names(config, sampled)))

    def block(self, config: PaperConfig, model: Nonlinearity):
        """The continuous-time block, named :attr:`block_name`.

        Parameters
        ----------
        config : PaperConfig
            The configuration.
        model : Nonlinearity
            The actuator model the controller assumes.

        Returns
        -------
        control.NonlinearIOSystem
            Its inputs by signal name (``T_des``, ``dT_des``, ``T``, ...);
            output ``u``; attribute ``x0``.

        Raises
        ------
        NotImplementedError
            In the base class.
        """
        raise NotImplementedError

    def discrete_block(self, config: PaperConfig, model: Nonlinearity, measured_T: str = "T_m"):
        """The block of the digital controller: one sample's step (``dt = Ts``).

        Parameters
        ----------
        config : PaperConfig
            With ``sampling`` set.
        model : Nonlinearity
            The actuator model the controller assumes.
        measured_T : str
            The name of its measured-torque input.

        Returns
        -------
        control.NonlinearIOSystem
            Output ``u``, the command of this sample; attribute ``x0``.

        Raises
        ------
        NotImplementedError
            In the base class.
        """
        raise NotImplementedError

    def compiled_params(self, config: PaperConfig, model: Nonlinearity) -> dict:
        """The named parameters the compiled loops read for this compensator.

        Names of the fused loop's and the digital controller's parameter
        arrays (``K_T``, ``m0``, ``gamma``, ``m_lo``, ``m_hi``), ``knots`` and
        ``n_theta`` (the adaptive inverse's), ``n_hist`` (commands a sampled
        controller remembers) or ``inverse`` (an
        :class:`~pwlcomp.nonlinearity.kernels.InverseKernel`); what is not
        given keeps a neutral placeholder.

        Parameters
        ----------
        config : PaperConfig
            The configuration.
        model : Nonlinearity
            The actuator model the controller assumes.

        Returns
        -------
        dict
        """
        return {}

    def __repr__(self) -> str:
        return f"<compensator {self.mode!r}>"


def remember_last(step):
    """A sampled block's step ``(x, u) -> (x_next, output)``, computed once per ``(x, u)``.

    python-control's discrete interconnection asks a block's output function many
    times per sample while it resolves the loop's signals (15 times for the nn
    loop), then its update function with the same arguments. The step is a pure
    function of ``(x, u)``, so the last result is kept and returned again for the
    same arguments (the state as a copy): the block stays pure, and its work is
    done once per sample.

    Parameters
    ----------
    step : callable
        ``(x, u) -> (x_next, output)``, ``x`` and ``u`` float arrays.

    Returns
    -------
    callable
        The same function, remembering its last call.

    Examples
    --------
    >>> calls = []
    >>> def step(x, u):
    ...     calls.append(1)
    ...     return x + u, float(u[0])
    >>> f = remember_last(step)
    >>> f(np.zeros(1), np.ones(1))[1], f(np.zeros(1), np.ones(1))[1], len(calls)
    (1.0, 1.0, 1)
    """
    last: dict = {}

    def remembered(x, u):
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        key = (x.tobytes(), u.tobytes())
        if last.get("key") != key:
            last["key"], last["value"] = key, step(x, u)
        x_next, out = last["value"]
        return x_next.copy(), out

    return remembered

