"""Theorem 2 of the paper: its gain conditions and the ultimate bounds (49)-(50).

:func:`theorem2` checks the gain conditions ``K_Z1 > √L``, ``K_Z2 > 1``,
``K_Z3 > c1 √L`` and evaluates the ultimate bounds of Eqs. (49) and (50)::

    a       = (Z_M k + C1) / (2 k)
    |T̃|    <= (k a² + C0) / K_b                  (49)
    ‖Z̃‖_F  <= a + sqrt(a² + C0 / k)             (50)
    C0 = ε_N + 2 Z_M √L,   C1 = √L (c0 + Θ_d)

The paper leaves ``ε_N``, ``c0``, ``c1`` and ``Z_M`` open. Here they are
fixed as follows (and every value is returned, so a reader can redo them):

* ``c0, c1`` from Eq. (31) and the NN input ``x_nn = [1, e, w_d, T̃, T, ‖Ẑ‖_F]``:
  ``‖x_nn‖ <= 1 + |e| + |w_d| + |T̃| + |T| + ‖Ẑ‖_F`` and ``‖Ẑ‖_F <= Z_M + ‖Z̃‖_F``
  give ``c1 = 1`` and ``c0 = 1 + T_M + Z_M``, where ``T_M`` bounds ``|T|``.
* ``T_M`` (assumed): the worst-case ``|T_des|`` of the *ideal* loop (slope 1)
  for ``|w_d| <= Θ_d``, i.e. ``Θ_d`` times the L1 norm of its ``w_d -> T_des``
  impulse response. That is exact for the ideal loop; for the compensated loop
  it assumes ``T ≈ T_des``.
* ``ε_N`` (assumed): 0, the value most favourable to the paper (any ``ε_N > 0``
  only raises both bounds).
* ``Z_M`` (assumed): ``CompensatorParams.ZM``, the value the robustifying
  term ``v2`` uses (the paper does not state one).
* ``Θ_d``: the reference amplitude, 1 for the built-in references.
"""

from __future__ import annotations

import math
from typing import Any

from .. import _validate as _v
from ..params.paper import PaperConfig, as_config
from .bounds import ideal_torque_bound

__all__ = ["theorem2", "eq49_bound", "eq50_bound", "theorem2_warnings"]


def _completed_square_centre(k: float, ZM: float, C1: float) -> float:
    """``a = (Z_M k + C1) / (2k)``, the centre of the square completed in Eq. (46)."""
    return (ZM * k + C1) / (2.0 * k)


def eq49_bound(Kb: float, *, k: float, ZM: float, C0: float, C1: float) -> float:
    """Eq. (49): ``|T̃| <= (k a² + C0) / K_b`` with ``a = (Z_M k + C1) / (2k)``.

    Parameters
    ----------
    Kb, k : float
        ``K_b > 0`` and the e-modification gain ``k > 0``.
    ZM, C0, C1 : float
        The constants of the proof (see the module docstring).

    Returns
    -------
    float

    Examples
    --------
    >>> eq49_bound(2.0, k=1.0, ZM=1.0, C0=0.0, C1=1.0)
    0.5
    """
    Kb = _v.real("Kb", Kb, positive=True)
    k = _v.real("k", k, positive=True)
    a = _completed_square_centre(k, ZM, C1)
    return (k * a * a + C0) / Kb


def eq50_bound(*, k: float, ZM: float, C0: float, C1: float) -> float:
    """Eq. (50): ``‖Z̃‖_F <= a + sqrt(a² + C0 / k)``, ``a = (Z_M k + C1) / (2k)``.

    Parameters
    ----------
    k : float
        The e-modification gain, ``> 0``.
    ZM, C0, C1 : float
        The constants of the proof (see the module docstring).

    Returns
    -------
    float

    Examples
    --------
    >>> eq50_bound(k=1.0, ZM=1.0, C0=0.0, C1=1.0)
    2.0
    """
    k = _v.real("k", k, positive=True)
    a = _completed_square_centre(k, ZM, C1)
    return a + math.sqrt(a * a + C0 / k)


def theorem2(
    config: PaperConfig | None = None,
    *,
    theta_d: float = 1.0,
    eps_N: float = 0.0,
    T_max: float | None = None,
) -> dict:
    """Theorem 2's gain conditions and the bounds of Eqs. (49), (50).

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (paper's by default).
    theta_d : float
        ``Θ_d``, bound on ``|w_d|``.
    eps_N : float
        Assumed NN approximation error bound ``ε_N >= 0``.
    T_max : float, optional
        Bound ``T_M`` on ``|T|``; :func:`ideal_torque_bound` by default.

    Returns
    -------
    dict
        ``conditions``: a list of ``{"condition", "gain", "value",
        "threshold", "holds"}``; ``constants``: every number that went into
        the bounds (``L, k, Kb, Z_M, eps_N, Theta_d, T_M, c0, c1, C0, C1``);
        ``bound_T_tilde`` (Eq. 49), ``bound_Z_tilde`` (Eq. 50); and
        ``assumptions``, a list of sentences saying which values are assumed.

    Raises
    ------
    ValueError
        If ``k`` or ``K_b`` is zero (the bounds are then infinite).

    Examples
    --------
    >>> r = theorem2()
    >>> [c["holds"] for c in r["conditions"]]
    [True, True, True]
    """
    cfg = as_config(config)
    p = cfg.compensator
    theta_d = _v.real("theta_d", theta_d, positive=True)
    eps_N = _v.real("eps_N", eps_N, nonnegative=True)
    if p.k <= 0 or p.Kb <= 0:
        raise ValueError(
            f"Theorem 2 needs k > 0 and Kb > 0, got k = {p.k!r}, Kb = {p.Kb!r}"
        )
    T_M = (ideal_torque_bound(cfg, theta_d) if T_max is None
           else _v.real("T_max", T_max, positive=True))
    L = p.hidden
    sL = math.sqrt(L)
    c1 = 1.0
    c0 = 1.0 + T_M + p.ZM
    C0 = eps_N + 2.0 * p.ZM * sL
    C1 = sL * (c0 + theta_d)
    conditions: list[dict[str, Any]] = [
        {"condition": "K_Z1 > sqrt(L)", "gain": "KZ1", "value": p.KZ1, "threshold": sL},
        {"condition": "K_Z2 > 1", "gain": "KZ2", "value": p.KZ2, "threshold": 1.0},
        {"condition": "K_Z3 > c1 sqrt(L)", "gain": "KZ3", "value": p.KZ3,
         "threshold": c1 * sL},
    ]
    for c in conditions:
        c["holds"] = bool(c["value"] > c["threshold"])
    consts = dict(k=p.k, ZM=p.ZM, C0=C0, C1=C1)
    return {
        "conditions": conditions,
        "constants": {
            "L": L, "k": p.k, "Kb": p.Kb, "Z_M": p.ZM, "eps_N": eps_N,
            "Theta_d": theta_d, "T_M": T_M, "c0": c0, "c1": c1, "C0": C0, "C1": C1,
        },
        "bound_T_tilde": eq49_bound(p.Kb, **consts),
        "bound_Z_tilde": eq50_bound(**consts),
        "assumptions": [
            "c1 = 1 and c0 = 1 + T_M + Z_M follow from x_nn = [1, e, w_d, T~, T, |Z^|_F] "
            "and |Z^|_F <= Z_M + |Z~|_F (Eq. 31)",
            "T_M (a bound on |T|) is assumed to be the worst-case |T_des| of the ideal "
            "linear loop for |w_d| <= Theta_d",
            "eps_N = {:g} is assumed (the paper gives no value; larger only raises the "
            "bounds)".format(eps_N),
            "Z_M = CompensatorParams.ZM = {:g} is assumed (not stated in the paper)".format(
                p.ZM),
            "Theta_d = {:g} is the reference amplitude".format(theta_d),
        ],
        "use_robust": p.use_robust,
    }


def theorem2_warnings(result: dict) -> list[str]:
    """One sentence per violated gain condition of a :func:`theorem2` result.

    Parameters
    ----------
    result : dict
        From :func:`theorem2`.

    Returns
    -------
    list of str
        Empty when every condition holds (and ``v2`` is on).

    Examples
    --------
    >>> from dataclasses import replace
    >>> cfg = PaperConfig()
    >>> cfg = replace(cfg, compensator=replace(cfg.compensator, KZ2=0.5))
    >>> theorem2_warnings(theorem2(cfg))
    ['Theorem 2 condition K_Z2 > 1 is violated: KZ2 = 0.5 <= 1']
    """
    out = [
        f"Theorem 2 condition {c['condition']} is violated: "
        f"{c['gain']} = {c['value']:g} <= {c['threshold']:.4g}"
        for c in result["conditions"] if not c["holds"]
    ]
    if not result.get("use_robust", True):
        out.append("Theorem 2 assumes the robustifying term v2; use_robust is False")
    return out
