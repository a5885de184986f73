"""A sample-time design rule for the compensator: :func:`design_for_sampling`.

Why a rule is needed. The robustifying term ``v2`` of Eq. (32) makes the
compensator a high-gain inner torque loop: near ``T̃ = 0`` the ``u_hat``
update is ``g T̃`` with

    g = K_b + K_Z1 Z_b + K_Z3 Z_b² / δ,      Z_b = ‖Ẑ‖_F + Z_M,

about 1.45e4 s⁻¹ with the paper's δ = 0.01. Sampled with forward Euler, the
command the updated ``u_hat`` and ``d`` samples of computation delay, the inner
loop through an actuator of slope ``m`` has the characteristic polynomial
``z^(d+1) - z^d + a`` with ``a = g m Ts``, stable for ``a < a*(d)``
(:func:`pwlcomp.compensators.inner_loop.critical_gain`: 1 for one sample of delay). At
``Ts = 1 ms`` the paper's gains give ``a ≈ 29`` on the steepest segment: far
past the limit, and the loop chatters (rms deviation 20 % of the
uncompensated one on the sine, against 0.035 % in continuous time).

The rule. Keep ``a`` at ``MARGIN · a*(d)`` on the actuator's steepest slope
``m_max`` (the only actuator knowledge it uses): the admissible gain is

    g_max = MARGIN · a*(d) / (m_max Ts).

The linear part ``K_b + K_Z1 Z_b`` may take at most ``LIN_SHARE`` of it (else
``K_b`` and ``K_Z1`` are scaled down together: needed beyond ``Ts ≈ 19 ms`` on
the paper's loop, where the linear part alone would reach the limit); ``δ`` is
then the smallest that fits the rest, and never below the configured one:

    δ = max(δ₀, K_Z3 Z_b² / (g_max - K_b - K_Z1 Z_b)).

``Z_b`` is taken at the initial weights, ``‖V̂₀‖_F + Z_M`` (5.00 for the
paper's seed; the weights' norm only fell during the runs measured, to 3.6-3.9,
so this is slightly conservative). ``MARGIN = 0.7``: accuracy improves as
``a`` rises right up to instability, and the sine broke down at ``a`` ≈ 1-1.5,
the square at 0.9-1.2 and a dead zone (whose only slope is ``m_max``) at 0.9;
0.6 left the paper's 1 ms sine at 0.98 % (too close to the 1 % target), 0.5 at
1.28 %. What the rule gives is measured by ``pwlcomp deploy``
(:readme:`On a digital drive`); the ratio grows about in proportion to ``Ts``
(the inner loop's bandwidth is capped at about ``MARGIN a* / (m_max Ts)``).

Without a torque sensor. With ``sampling.observer`` set
(:class:`~pwlcomp.params.sampling.ObserverParams`) the compensator reads the
observer's estimate, the measured torque through the low-pass
``F(z) = (1 - c) z / (z - c)``, and ``g_max`` is the margin rule of
:mod:`pwlcomp.compensators.inner_loop`: the largest ``g`` for which
``L(z) = g m_max Ts F(z) / (z^d (z - 1))`` keeps the sensor design's phase
margin (28.5° at ``d = 1``) and a gain margin of at least ``1/MARGIN``
(246 / 169 / 114 / 71 s⁻¹ at τ = 2 / 5 / 10 / 20 ms, 1 ms, ``d = 1``, against
350 with the sensor; ``τ = 0`` is the sensor rule itself).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .. import _validate as _v
from ..params.paper import PaperConfig, as_config
from ..params.sampling import MAX_DELAY, ObserverParams, SamplingParams
from .inner_loop import gain_budget
from .nn import nn_initial_state

__all__ = ["design_for_sampling", "inner_loop_gain", "rule_delta", "LIN_SHARE"]
#: the most of the admissible gain the linear part K_b + K_Z1 Z_b may take
LIN_SHARE = 0.5


def _weights_bound(config: PaperConfig) -> float:
    """``Z_b = ‖V̂₀‖_F + Z_M`` at the configuration's initial weights."""
    p = config.compensator
    return float(np.linalg.norm(nn_initial_state(p)[1:])) + p.ZM


def inner_loop_gain(config: PaperConfig) -> float:
    """``g = K_b + K_Z1 Z_b + K_Z3 Z_b² / δ``: the compensator's gain on ``T̃`` near 0.

    Parameters
    ----------
    config : PaperConfig
        Its compensator gains and initial weights (``Z_b`` of the module
        docstring); ``δ = 0`` gives ``inf``.

    Returns
    -------
    float
        In 1/s.

    Examples
    --------
    >>> round(inner_loop_gain(PaperConfig()))
    14525
    """
    cfg = as_config(config)
    p = cfg.compensator
    Zb = _weights_bound(cfg)
    lin = p.Kb + p.KZ1 * Zb
    return lin + (p.KZ3 * Zb * Zb / p.delta if p.delta > 0 else math.inf)


def design_for_sampling(config: PaperConfig | None, Ts: float, delay: int = 1, *,
                        method: str = "euler", w_quantum: float = 0.0,
                        T_quantum: float = 0.0,
                        observer: ObserverParams | None | bool = None) -> PaperConfig:
    """The configuration for a digital drive at sample time ``Ts``, compensator adapted.

    Returns ``config`` with ``sampling = SamplingParams(Ts, delay, w_quantum,
    T_quantum, method, observer)`` and, for ``method='euler'``, the compensator's ``δ``
    (and, at long sample times, ``K_b`` and ``K_Z1``) chosen by the rule of the
    module docstring. ``method='capped'`` keeps the configured gains (it caps
    the inner loop's gain per sample itself, :mod:`pwlcomp.loops.discrete`).

    Parameters
    ----------
    config : PaperConfig or None
        The continuous design (the paper's by default); its ``sampling`` is
        replaced.
    Ts : float
        Sample time (s).
    delay : int
        Samples of computation delay.
    method : {'euler', 'capped'}
        The controller's discretisation.
    w_quantum, T_quantum : float
        Measurement quanta, as in :class:`~pwlcomp.params.sampling.SamplingParams`.
    observer : ObserverParams, None or False
        A torque observer instead of the torque sensor; the inner loop's gain
        then follows the observer's margin rule (module docstring). ``None``
        (the default): the one of ``config.sampling``, if any; ``False``: none
        (a measured ``T``).

    Returns
    -------
    PaperConfig

    Raises
    ------
    ValueError, TypeError
        For a bad argument (each names it), or an actuator without a positive
        slope.

    Examples
    --------
    >>> cfg = design_for_sampling(None, 1e-3)
    >>> cfg.sampling.Ts, round(cfg.compensator.delta, 3)
    (0.001, 0.448)
    >>> round(design_for_sampling(None, 1e-3, observer=ObserverParams(2e-3)).compensator.delta, 3)
    0.661
    """
    cfg = as_config(config)
    obs = _observer(cfg, observer)
    sampling = SamplingParams(Ts, delay, w_quantum, T_quantum, method, obs)
    delay = _v.integer("delay", delay, minimum=0, maximum=MAX_DELAY)
    p = cfg.compensator
    if method == "capped":
        return dataclasses.replace(cfg, sampling=sampling)
    Kb, KZ1, delta = _rule(cfg, sampling, delay)
    comp = dataclasses.replace(p, delta=float(max(p.delta, delta)), Kb=float(Kb),
                               KZ1=float(KZ1))
    return dataclasses.replace(cfg, compensator=comp, sampling=sampling)


def _observer(cfg: PaperConfig, observer) -> ObserverParams | None:
    """``observer`` as :func:`design_for_sampling` reads it: ``None``, the configuration's;
    ``False``, none (a measured ``T``); else an ObserverParams."""
    if observer is None:
        return None if cfg.sampling is None else cfg.sampling.observer
    return None if observer is False else _v.instance("observer", observer, ObserverParams)


def _rule(cfg: PaperConfig, sampling: SamplingParams, delay: int
          ) -> tuple[float, float, float]:
    """``(K_b, K_Z1, δ)`` of the rule (module docstring) at ``sampling``'s ``Ts`` (and its
    observer's lag), δ before the configured floor."""
    p = cfg.compensator
    m_max = max(cfg.actuator.segment_slopes())
    if not m_max > 0:
        raise ValueError(f"design_for_sampling needs an actuator with a positive slope, got "
                         f"{cfg.actuator!r}")
    Zb = _weights_bound(cfg)
    budget = gain_budget(m_max, delay, sampling.Ts, tau=sampling.observer_tau)  # largest g
    Kb, KZ1 = p.Kb, p.KZ1
    lin = Kb + KZ1 * Zb
    if lin > LIN_SHARE * budget:                                     # slow sampling
        scale = LIN_SHARE * budget / lin
        Kb, KZ1, lin = Kb * scale, KZ1 * scale, lin * scale
    return Kb, KZ1, p.KZ3 * Zb * Zb / (budget - lin)


def rule_delta(config: PaperConfig | None, Ts: float, delay: int = 1, *,
               observer: ObserverParams | None | bool = None) -> float:
    """The ``δ`` the rule gives at ``Ts``, before :func:`design_for_sampling` keeps the
    configured one where it is larger.

    :func:`design_for_sampling` never lowers ``δ`` below the configuration's:
    for a configuration already designed for a longer sample time its ``δ``
    stays (0.448 from 1 ms where the rule gives 0.042 at 0.1 ms). Compare the
    two to see it (``pwlcomp deploy`` says so).

    Parameters
    ----------
    config : PaperConfig or None
        The configuration (the paper's by default).
    Ts : float
        Sample time (s), ``> 0``.
    delay : int
        Samples of computation delay.
    observer : ObserverParams, None or False
        As in :func:`design_for_sampling` (``None``: the configuration's;
        ``False``: a measured ``T``).

    Returns
    -------
    float

    Raises
    ------
    ValueError, TypeError
        As :func:`design_for_sampling`.

    Examples
    --------
    >>> designed = design_for_sampling(None, 1e-3)                # delta 0.448
    >>> round(rule_delta(designed, 1e-4), 3)
    0.042
    >>> round(design_for_sampling(designed, 1e-4).compensator.delta, 3)   # kept
    0.448
    """
    cfg = as_config(config)
    obs = _observer(cfg, observer)
    sampling = SamplingParams(Ts, delay, observer=obs)
    delay = _v.integer("delay", delay, minimum=0, maximum=MAX_DELAY)
    return float(_rule(cfg, sampling, delay)[2])
