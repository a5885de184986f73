"""The inner loop's margins and the observer's design rule (issue 22, item 3).

Independent references: python-control's ``control.margin`` of the same
``L(z) = g m_max Ts F(z) / (z^d (z - 1))`` built as transfer functions (it
finds the crossovers from the frequency response, another method than the
code's closed forms and bisection), the roots of the characteristic polynomial
for the critical gain, the closed-form sensor margins (GM = 1/0.7, PM =
90° - (d + 1/2)·2 asin(0.35) at d = 1), and the issue's prototype values
(``g_crit = 500 s⁻¹`` for every τ; rule gains ≈ 246 / 169 / 114 / 71 s⁻¹).
Tolerances: 1e-6 relative against ``control.margin`` (both are exact up to
rounding and the crossovers' bisection; control.margin interpolates its
crossings to ~1e-10 here), 0.5 s⁻¹ against the issue's rounded gains.
"""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.compensators.inner_loop import (
    MARGIN,
    capped_gain,
    gain_budget,
    inner_loop_margins,
    sensor_phase_margin,
)
from pwlcomp.compensators.torque_loop import torque_loop_gain

TS, M_MAX = 1e-3, 2.0
# control.margin's own numerics notes (its 'frd' fallback, a 0/0 at z = 1) are not ours
pytestmark = [pytest.mark.filterwarnings("ignore:stability_margins:UserWarning"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]


def loop_tf(g, tau, d, Ts=TS, m=M_MAX):
    """``L(z)`` as python-control transfer functions, built from the issue's formula."""
    c = math.exp(-Ts / tau) if tau > 0 else 0.0
    F = ct.tf([1.0 - c, 0.0], [1.0, -c], Ts)
    den = ct.tf([1.0, -1.0], [1.0], Ts)
    for _ in range(d):
        den = den * ct.tf([1.0, 0.0], [1.0], Ts)
    return g * m * Ts * F / den


@pytest.mark.parametrize("tau", [0.0, 2e-3, 5e-3, 10e-3, 20e-3])
@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("g", [60.0, 200.0, 350.0])
def test_margins_are_control_margin_of_the_same_loop(tau, d, g):
    gm, pm, wpc, wgc = ct.margin(loop_tf(g, tau, d))
    mine = inner_loop_margins(g, M_MAX, TS, d, tau)
    assert mine["gain_margin"] == pytest.approx(gm, rel=1e-6)
    assert mine["w_phase_crossover"] == pytest.approx(wpc, rel=1e-6)
    if math.isnan(pm):      # |L| never crosses 1 on (0, π): no phase margin either way
        assert math.isnan(mine["phase_margin"])
    else:
        assert mine["phase_margin"] == pytest.approx(pm, rel=1e-6, abs=1e-6)
        assert mine["w_gain_crossover"] == pytest.approx(wgc, rel=1e-6)


def test_without_delay_the_phase_crosses_at_nyquist():
    """d = 0: the phase reaches -180° only at ω = π (control.margin reports inf there); the
    critical gain is where a root of (z - c)(z - 1) + k (1 - c) z leaves through z = -1."""
    tau = 2e-3
    c = math.exp(-TS / tau)
    m = inner_loop_margins(100.0, M_MAX, TS, 0, tau)
    assert m["w_phase_crossover"] == pytest.approx(math.pi / TS, rel=1e-12)
    g_crit = m["critical_gain"]
    for share, inside in ((0.99, True), (1.01, False)):
        k = share * g_crit * M_MAX * TS
        roots = np.roots([1.0, -(1.0 + c) + k * (1.0 - c), c])
        assert (np.max(np.abs(roots)) < 1.0) == inside
    assert g_crit == pytest.approx(2 * (1 + c) / ((1 - c) * M_MAX * TS), rel=1e-12)


@pytest.mark.parametrize("tau", [0.0, 2e-3, 5e-3, 10e-3, 20e-3])
def test_critical_gain_is_500_for_every_tau(tau):
    """m_max = 2, 1 ms, d = 1 (the issue's prototype): a root of z² - (1 + c) z + c + a(1 - c)
    reaches the unit circle at a = 1 whatever c, i.e. g = 1/(m_max Ts) = 500 s⁻¹."""
    assert inner_loop_margins(100.0, M_MAX, TS, 1, tau)["critical_gain"] == pytest.approx(
        500.0, rel=1e-9)


def test_sensor_margins_closed_form():
    """The sensor design (g = 0.7 a*(d) / (m_max Ts)) has GM = 1/0.7 and the closed-form PM."""
    for d in (0, 1, 2):
        g = gain_budget(M_MAX, d, TS)
        gm, pm, _, _ = ct.margin(loop_tf(g, 0.0, d))
        if d > 0:    # (d = 0: the crossing at Nyquist, see above)
            assert gm == pytest.approx(1 / MARGIN, rel=1e-9)
        assert pm == pytest.approx(sensor_phase_margin(d), rel=1e-9)
    assert sensor_phase_margin(1) == pytest.approx(
        90.0 - 1.5 * math.degrees(2 * math.asin(0.35)), rel=1e-12)
    assert sensor_phase_margin(1) == pytest.approx(28.5, abs=0.05)


@pytest.mark.parametrize("tau, want", [(2e-3, 246.0), (5e-3, 169.0), (10e-3, 114.0),
                                       (20e-3, 71.0)])
def test_rule_gains_are_the_prototypes(tau, want):
    assert gain_budget(M_MAX, 1, TS, tau=tau) == pytest.approx(want, abs=0.5)


@pytest.mark.parametrize("tau", [2e-3, 5e-3, 20e-3])
@pytest.mark.parametrize("d", [0, 1, 2])
def test_rule_is_the_largest_gain_within_both_margins(tau, d):
    """At the rule's gain both margins hold (control.margin), one of them with equality;
    0.1 % more gain breaks one of them."""
    g = gain_budget(M_MAX, d, TS, tau=tau)
    pm_need, gm_need = sensor_phase_margin(d), 1 / MARGIN

    def margins(gain):
        if d == 0:  # control.margin misses the crossing at Nyquist: the closed-form GM
            m = inner_loop_margins(gain, M_MAX, TS, d, tau)
            return m["gain_margin"], ct.margin(loop_tf(gain, tau, d))[1]
        gm, pm, _, _ = ct.margin(loop_tf(gain, tau, d))
        return gm, pm

    gm, pm = margins(g)
    assert gm >= gm_need * (1 - 1e-9) and pm >= pm_need - 1e-6
    assert min(gm / gm_need, pm / pm_need) == pytest.approx(1.0, abs=1e-6)
    gm, pm = margins(1.001 * g)
    assert gm < gm_need or pm < pm_need


def test_tau_zero_is_the_sensor_rule_bit_for_bit():
    for d in (0, 1, 2):
        assert gain_budget(M_MAX, d, TS, tau=0.0) == gain_budget(M_MAX, d, TS)
    cfg = pc.PaperConfig()
    a = pc.design_for_sampling(cfg, TS)
    b = pc.design_for_sampling(cfg, TS, observer=pc.ObserverParams(0.0))
    assert a.compensator == b.compensator
    assert torque_loop_gain(a) == torque_loop_gain(b)
    assert capped_gain(cfg.actuator, 1, TS, 0.0) == capped_gain(cfg.actuator, 1)


def test_designs_follow_the_rule():
    """The NN's δ puts g = K_b + K_Z1 Z_b + K_Z3 Z_b²/δ at the rule's gain; the torque loop's
    K_T is the rule's gain (its own rule, 2536 s⁻¹, is larger); the capped method's cap is
    the rule's gain per sample."""
    from pwlcomp.compensators.design import inner_loop_gain

    obs = pc.ObserverParams(5e-3)
    cfg = pc.design_for_sampling(None, TS, observer=obs)
    g = gain_budget(M_MAX, 1, TS, tau=5e-3)
    assert inner_loop_gain(cfg) == pytest.approx(g, rel=1e-12)
    assert torque_loop_gain(cfg) == pytest.approx(g, rel=1e-15)
    assert capped_gain(cfg.actuator, 1, TS, 5e-3) == pytest.approx(g * TS, rel=1e-15)
    assert cfg.sampling.observer == obs


def test_design_keeps_or_drops_the_configured_observer():
    obs = pc.ObserverParams(5e-3)
    with_obs = pc.design_for_sampling(None, TS, observer=obs)
    assert pc.design_for_sampling(with_obs, 2e-3).sampling.observer == obs      # kept
    assert pc.design_for_sampling(with_obs, 2e-3, observer=False).sampling.observer is None
    plain = pc.design_for_sampling(None, TS)
    assert plain.sampling.observer is None
    assert dataclasses.replace(with_obs, sampling=plain.sampling).compensator != plain.compensator


@pytest.mark.parametrize("make, exc, match", [
    (lambda: inner_loop_margins(0.0, 2.0, 1e-3), ValueError, r"gain must be > 0"),
    (lambda: inner_loop_margins(1.0, 2.0, 1e-3, tau=-1.0), ValueError, r"tau must be >= 0"),
    (lambda: inner_loop_margins(1.0, 2.0, math.nan), ValueError, r"Ts must be finite"),
    (lambda: inner_loop_margins(1.0, 2.0, 1e-3, delay=-1), ValueError, r"delay must be >= 0"),
    (lambda: gain_budget(2.0, 1, None, tau=2e-3), ValueError, r"needs Ts with an observer"),
    (lambda: pc.design_for_sampling(None, 1e-3, observer="2 ms"), TypeError,
     r"observer must be a ObserverParams, got '2 ms'"),
])
def test_bad_input(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


def test_public_face():
    assert pc.inner_loop_margins is inner_loop_margins
    assert pc.ObserverParams is pc.params.ObserverParams
