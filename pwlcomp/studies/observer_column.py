"""The leaderboard's third column: the digital drive without a torque sensor.

Every compensator that reads the actuator output ``T`` reads, in this column,
the torque observer's estimate from the measured speed instead
(:class:`~pwlcomp.params.sampling.ObserverParams`, τ = 2 ms; its inner-loop
gain by the observer's design rule, :func:`pwlcomp.design_for_sampling`). The
observer estimates the torque that actually accelerates the plant,
``T - T_d``: a load step is rejected by the inner loop itself, and the loop
then follows the *no-load* linear loop. Measured against the linear loop under
the same load, as the other columns are, that rejection would count as a
deviation; so this column's step-load case is measured against the no-load
linear loop (PI alone's deviation, the ratio's denominator, too), and every
row of the column says which convention it uses (``baseline``).
"""

from __future__ import annotations

from ..params.sampling import ObserverParams

__all__ = ["OBSERVED", "OBSERVER", "SAME_FAULTS", "NO_LOAD", "observer_of", "baseline_of",
           "linear_faults", "with_baseline", "observer_note"]

#: the column's name
OBSERVED = "1 kHz, delay 1, no torque sensor (observer τ = 2 ms)"
#: its torque observer
OBSERVER = ObserverParams(2e-3)
#: the two conventions of a row's ``baseline``
SAME_FAULTS, NO_LOAD = "linear loop under the same faults", "no-load linear loop"


def observer_of(sampling: str):
    """The column's torque observer; ``False`` (a measured ``T``) in the other columns.

    Parameters
    ----------
    sampling : str
        A leaderboard column.

    Returns
    -------
    ObserverParams or False
        For :func:`pwlcomp.design_for_sampling`'s ``observer``.

    Examples
    --------
    >>> observer_of(OBSERVED).tau, observer_of("1 kHz, delay 1")
    (0.002, False)
    """
    return OBSERVER if sampling == OBSERVED else False


def baseline_of(sampling: str, faults) -> str:
    """Which linear loop a row of ``sampling`` with ``faults`` is measured against.

    Parameters
    ----------
    sampling : str
        A leaderboard column.
    faults : dict or iterable of (name, value)
        The case's faults (``disturbance``, ``noise``, ``actuator_change``).

    Returns
    -------
    str
        :data:`NO_LOAD` for a load in this column, else :data:`SAME_FAULTS`.

    Examples
    --------
    >>> baseline_of(OBSERVED, {"disturbance": lambda t: 0.3}) == NO_LOAD
    True
    >>> baseline_of("1 kHz, delay 1", {"disturbance": lambda t: 0.3}) == SAME_FAULTS
    True
    """
    return NO_LOAD if sampling == OBSERVED and "disturbance" in dict(faults) else SAME_FAULTS


def linear_faults(sampling: str, sim: dict) -> dict:
    """The keyword arguments of the linear baseline's run: ``sim`` without its load in this column.

    Parameters
    ----------
    sampling : str
        A leaderboard column.
    sim : dict
        The case's faults and options, as passed to :func:`pwlcomp.simulate`.

    Returns
    -------
    dict
    """
    if baseline_of(sampling, sim) == SAME_FAULTS:
        return sim
    return {k: v for k, v in sim.items() if k != "disturbance"}


def with_baseline(row: dict, case: dict, sampling: str) -> dict:
    """``row`` with its ``baseline`` in this column (other columns' rows as they are).

    Parameters
    ----------
    row : dict
        A leaderboard row (a claim job's ``pi_gain_scale`` record is left as it is).
    case : dict
        Its case (:func:`pwlcomp.studies.leaderboard.cases`).
    sampling : str
        Its column.

    Returns
    -------
    dict
    """
    if sampling == OBSERVED and "pi_gain_scale" not in row:
        row["baseline"] = baseline_of(sampling, case["faults"])
    return row


def observer_note(samplings) -> list[str]:
    """``leaderboard.md``'s paragraph on this column (none if it was not run).

    Parameters
    ----------
    samplings : sequence of str
        The columns run.

    Returns
    -------
    list of str
    """
    if OBSERVED not in samplings:
        return []
    return [f"*{OBSERVED}*: the compensators that read T read a torque observer's estimate "
            "from the measured speed instead (README, \"Without a torque sensor\"), their "
            "inner-loop gain by its design rule. It rejects a load inside the inner loop, so "
            f"its step-load rows (marked †) are measured against the {NO_LOAD} (PI alone's "
            f"too); every other row against the {SAME_FAULTS}.\n"]
