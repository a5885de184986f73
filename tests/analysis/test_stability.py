"""Absolute stability and limit cycles of the PI-only loop, each checked another way.

The independent references:

* closed forms by hand for the paper's second-order loop (``Re G(jω)`` and
  the Popov polynomials) and for ``1/(s+1)^3`` (circle bound 4, Popov 8);
* Routh–Hurwitz (roots of the linear loop's characteristic polynomial,
  bisected in the gain): no criterion may guarantee a sector past the
  linear loop's own stability limit, and here Popov reaches it;
* a brute-force dense frequency grid for the infima the module finds from
  polynomial roots;
* python-control's ``describing_function_response`` for an intersection;
* simulations (``simulate_lure``, kept under ~1 s each) for every verdict.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re

import control as ct
import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.analysis import (
    absolute_stability,
    actuator_sector,
    circle_criterion,
    limit_cycles,
    loop_transfer_function,
    lure_loop,
    map_sector,
    oscillation,
    phase_crossovers,
    popov_criterion,
    popov_polynomials,
    predict_limit_cycles,
    simulate_lure,
)
from pwlcomp.nonlinearity.kernels import STATIC_MAP, ActuatorKernel, as_arrays

PAPER = pc.PaperConfig()


def _with(actuator, plant=None):
    return dataclasses.replace(PAPER, actuator=actuator,
                               plant=PAPER.plant if plant is None else plant)


#: odd maps: steep outside (N rises 0.7 -> 2), soft outside (N falls 2 -> 0.3)
STEEP = _with(pc.PiecewiseLinear((-0.5, 0.5), (2.0, 0.7, 2.0)))
SOFT = _with(pc.PiecewiseLinear((-0.5, 0.5), (0.3, 2.0, 0.3)))
SAT = _with(pc.Saturation(-0.5, 0.5))
#: a frictionless inertia (B = 0) with gear play: PI + backlash hunts
PLAY = _with(pc.Backlash(0.2), plant=pc.PlantParams(M=0.015, B=0.0))
TWO_LAGS = (2.0, 2.0)


def _hurwitz_limit(cfg, lag, k_hi=100.0):
    """Largest k with s(Ms+B)Π(τs+1) + k(Kp s + Ki) Hurwitz, by bisection on its roots."""
    M, B, Kp, Ki = cfg.plant.M, cfg.plant.B, cfg.pi.Kp, cfg.pi.Ki
    base = np.polymul([M, B, 0.0], np.polymul(*[[t, 1.0] for t in lag]) if len(lag) > 1
                      else [lag[0], 1.0])

    def stable(k):
        return np.all(np.roots(np.polyadd(base, k * np.array([Kp, Ki]))).real < 0)

    lo, hi = 1e-6, k_hi
    assert stable(lo) and not stable(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


# ------------------------------------------------------------- the sector
def test_paper_sector_is_its_outer_slopes():
    s = actuator_sector(PAPER.actuator)
    assert (s["m_min"], s["m_max"]) == (0.5, 2.0)
    assert s["static"] and s["open_sector"] and s["zero_interval"] is None


def test_map_sector_is_the_range_of_p_over_u_not_of_the_slopes():
    # slopes 0.5, 3, 0.5 with knots ±0.5: P(0.5)/0.5 = 3, P(u)/u -> 0.5 at ±inf
    assert map_sector((-0.5, 0.5), (-1.5, 1.5), (0.5, 3.0, 0.5)) == (0.5, 3.0)
    # a steep stretch away from 0 is diluted: slopes span [1, 5], the sector
    # only [1, P(0.6)/0.6 = 1/0.6]
    k1, k2 = map_sector((0.5, 0.6), (0.5, 1.0), (1.0, 5.0, 1.0))
    assert (k1, k2) == (1.0, pytest.approx(1 / 0.6, rel=1e-15))
    u = np.concatenate((-np.logspace(-4, 4, 4001), np.linspace(0.01, 3.0, 30001), [0.6]))
    ratio = pc.PiecewiseLinear((0.5, 0.6), (1.0, 5.0, 1.0))(u) / u
    assert k1 <= ratio.min() * (1 + 1e-12) and ratio.max() <= k2 * (1 + 1e-12)
    assert ratio.max() == pytest.approx(k2, rel=1e-6)


@pytest.mark.parametrize("act, m_min, m_max, zero", [
    (pc.DeadZone(-0.15, 0.2), 0.0, 1.0, [-0.15, 0.2]),
    (pc.Saturation(-0.5, 0.8), 0.0, 1.0, None),
])
def test_flat_segments_give_a_zero_lower_bound(act, m_min, m_max, zero):
    s = actuator_sector(act)
    assert (s["m_min"], s["m_max"], s["zero_interval"]) == (m_min, m_max, zero)
    assert s["open_sector"] is (zero is None)


def test_backlash_has_no_sector():
    s = actuator_sector(pc.Backlash(0.2))
    assert s["static"] is False and s["m_min"] is None and "has memory" in s["note"]
    r = absolute_stability(_with(pc.Backlash(0.2)))
    assert r["circle"]["holds"] is None and r["popov"]["holds"] is None
    assert r["guaranteed_sector"] is None


# ------------------------------------------------- the paper's loop (2nd order)
def test_paper_loop_transfer_function_and_its_real_part_by_hand():
    # G = (Kp s + Ki)/(s (M s + B)); Re G(jw) = (Kp B - Ki M)/(B² + w² M²) > 0
    M, B, Kp, Ki = 0.015, 0.951, 0.3, 1.1
    G = loop_transfer_function()
    w = np.logspace(-3, 4, 2001)
    np.testing.assert_allclose(G(1j * w).real, (Kp * B - Ki * M) / (B**2 + w**2 * M**2),
                               rtol=1e-9)
    # and the Popov polynomials, critical case (the pole at 0 divided out):
    # Re[(1 + jwq) G] = [(Kp B - Ki M) + q (Ki B + x Kp M)] / (B² + x M²), x = w²
    A, Bq, Q = popov_polynomials(G.num[0][0], G.den[0][0])
    np.testing.assert_allclose(A, [Kp * B - Ki * M], rtol=1e-12)
    np.testing.assert_allclose(Bq, [Ki * B, Kp * M], rtol=1e-12)
    np.testing.assert_allclose(Q, [B**2, M**2], rtol=1e-12)


def test_paper_loop_is_absolutely_stable_on_every_sector():
    r = absolute_stability()
    assert r["circle"]["holds"] and r["popov"]["holds"]
    assert r["popov"]["q"] == 0.0  # Re G_T > 0 already: the circle's q = 0 suffices
    assert r["guaranteed_sector"] == {"lower": 0.5, "upper": None, "lower_open": False}
    # Popov's critical case: every map in the open sector (0, 2] ... and beyond
    z = r["popov_from_zero"]
    assert z["holds"] and z["case"] == "critical" and z["guaranteed_upper"] is None
    assert z["residue"] == pytest.approx(1.1 / 0.951)
    # Routh-Hurwitz agrees: M s² + (B + Kp m) s + Ki m is Hurwitz for every m > 0
    for m in (1e-3, 0.5, 2.0, 1e3):
        assert np.all(np.roots([0.015, 0.951 + 0.3 * m, 1.1 * m]).real < 0)
    json.dumps(r, allow_nan=False)  # JSON-ready: no inf / nan


def test_paper_loop_predicts_no_limit_cycle_because_its_phase_stays_above_minus_90():
    G = loop_transfer_function()
    w = np.logspace(-4, 5, 20001)
    phase = np.degrees(np.unwrap(np.angle(G(1j * w))))
    # by hand: phase = atan(w Kp/Ki) - 90° - atan(w M/B), and Kp/Ki > M/B
    assert -90.0 < phase.min() and phase.max() < 0.0
    assert phase_crossovers(G) == []
    assert predict_limit_cycles() == []
    # a static map's N is real > 0 and a backlash's -1/N lies in the third
    # quadrant: G stays in the fourth, so no actuator gives a cycle here
    for act in (pc.DeadZone(-0.15, 0.2), pc.Saturation(-0.5, 0.5), pc.Backlash(0.2)):
        assert predict_limit_cycles(_with(act)) == []


def test_paper_loop_simulation_settles():
    r = simulate_lure(t_final=10.0, w0=1.0, xi0=2.0, n_points=1001)
    assert not r.diverged
    assert np.max(np.abs(r.outputs[1][-100:])) < 1e-3  # T_des -> 0


# --------------------------------------------- known answers on 1/(s+1)^3
def test_circle_and_popov_on_a_textbook_system():
    G = ct.tf([1], [1, 3, 3, 1])
    # Re G = (1 - 3x)/(1 + x)^3 has its minimum -1/4 at w = 1: circle bound 4
    c = circle_criterion(G, 0.0, 3.9)
    assert c["holds"] and c["guaranteed_upper"] == pytest.approx(4.0, rel=1e-12)
    assert c["frequency"] == pytest.approx(1.0, rel=1e-9)
    assert not circle_criterion(G, 0.0, 4.1)["holds"]
    # q = 1: Re[(1 + jw)G] = (1 - x)/(1 + x)² has its minimum -1/8 at w = sqrt 3
    p = popov_criterion(G, 0.0, 7.9)
    assert p["holds"] and p["guaranteed_upper"] == pytest.approx(8.0, rel=1e-9)
    assert not popov_criterion(G, 0.0, 8.1)["holds"]
    assert popov_criterion(G, 0.0, 8.1)["frequency"] == pytest.approx(math.sqrt(3), rel=1e-6)
    # and Routh-Hurwitz: s³ + 3s² + 3s + 1 + k is Hurwitz iff 9 > 1 + k
    assert np.all(np.roots([1, 3, 3, 1 + 7.99]).real < 0)
    assert not np.all(np.roots([1, 3, 3, 1 + 8.01]).real < 0)


def test_circle_with_a_positive_lower_bound_matches_the_disk_on_a_grid():
    # circle criterion, [k1, k2]: G(jw) must stay outside the disk on [-1/k1, -1/k2]
    G = ct.tf([1], [1, 3, 3, 1])
    k1 = 0.5
    k2 = circle_criterion(G, k1, 7.0)["guaranteed_upper"]
    g = G(1j * np.logspace(-3, 3, 200001))

    def outside(k):
        c, r = -(1 / k1 + 1 / k) / 2, (1 / k1 - 1 / k) / 2
        return np.all(np.abs(g - c) > r)

    assert outside(k2 * (1 - 1e-6)) and not outside(k2 * (1 + 1e-3))


# --------------------------------------------- configurations where it fails
def test_one_slow_lag_fails_the_circle_but_not_popov_and_the_loop_settles():
    r = absolute_stability(actuator_lag=10.0)
    assert r["circle"]["holds"] is False and r["popov"]["holds"] is True
    assert r["circle"]["frequency"] == pytest.approx(0.296, abs=1e-3)
    assert r["guaranteed_sector"]["upper"] is None
    sim = simulate_lure(actuator_lag=10.0, t_final=300.0, xi0=5.0, n_points=3001)
    assert not sim.diverged and np.max(np.abs(sim.outputs[1][-300:])) < 0.05 * 5.5


def test_two_lags_fail_popov_at_the_routh_hurwitz_limit():
    r = absolute_stability(actuator_lag=TWO_LAGS)
    k_lin = _hurwitz_limit(PAPER, TWO_LAGS)
    assert k_lin == pytest.approx(1.16135, abs=1e-5)
    assert r["popov"]["holds"] is False and r["circle"]["holds"] is False
    # no guarantee past the linear limit, and Popov reaches it
    gu = r["guaranteed_sector"]["upper"]
    assert gu <= k_lin * (1 + 1e-9) and gu == pytest.approx(k_lin, rel=1e-8)
    # the failing frequency is the phase crossover
    assert r["popov"]["frequency"] == pytest.approx(phase_crossovers(
        loop_transfer_function(actuator_lag=TWO_LAGS))[0], rel=1e-6)


def test_popov_infimum_agrees_with_a_dense_frequency_grid():
    G = loop_transfer_function(actuator_lag=TWO_LAGS)
    p = popov_criterion(G, 0.5, 2.0)
    Gt = ct.feedback(G, 0.5)
    w = np.logspace(-4, 4, 400001)
    g = Gt(1j * w)
    brute = np.min(g.real - p["q"] * w * g.imag) + 1 / 1.5
    assert p["margin"] == pytest.approx(brute, abs=1e-8)
    # and a brute scan over q finds no better bound than the module's
    best = max(np.min(g.real - q * w * g.imag) for q in np.linspace(0.0, 20.0, 401))
    k_brute = 0.5 + 1 / -best
    assert k_brute <= p["guaranteed_upper"] * (1 + 1e-9)
    assert k_brute == pytest.approx(p["guaranteed_upper"], rel=1e-3)


def test_failing_popov_with_the_paper_map_still_settles_and_df_says_why():
    # the integrator biases an oscillation onto the map's soft side: the
    # first-harmonic gain at zero mean output stays <= 0.865 < 1.161
    from pwlcomp.nonlinearity.descfcn import pwl_biased_describing_function, zero_mean_bias

    kv = PAPER.actuator.kernel_arrays()
    n_eff = [pwl_biased_describing_function(*kv, a, zero_mean_bias(*kv, a))[1]
             for a in np.logspace(-2, 4, 61)]
    assert max(n_eff) < 0.866 < _hurwitz_limit(PAPER, TWO_LAGS)
    assert predict_limit_cycles(actuator_lag=TWO_LAGS) == []
    # python-control's analysis with the unbiased N(A) (0.85 -> 1.25) sees an
    # unstable cycle at A = 4.14, a threshold past which the loop would diverge
    G = loop_transfer_function(actuator_lag=TWO_LAGS)
    resp = ct.describing_function_response(G, PAPER.actuator,
                                           np.logspace(-2, 3, 100), np.logspace(-2, 2, 1000),
                                           warn_nyquist=False)
    ((a_unbiased, _),) = resp.intersections
    # (exactly: N(A) = 1.16135 at A = 4.14426; python-control refines loosely)
    assert a_unbiased == pytest.approx(4.14426, rel=0.01)
    # ... but started 25 times beyond it the loop settles, as the biased DF says
    sim = simulate_lure(actuator_lag=TWO_LAGS, t_final=300.0, xi0=100.0, n_points=3001)
    u = sim.outputs[1]
    assert abs(u[0]) > 25 * a_unbiased
    assert not sim.diverged and np.max(np.abs(u[-300:])) < 0.01 * np.max(np.abs(u))


def test_steep_map_with_two_lags_misbehaves_as_predicted():
    # N rises from 0.7 to 2 with A: an UNSTABLE cycle where N = 1.161; inside
    # it the loop settles, outside it the oscillation grows without bound
    assert absolute_stability(STEEP, actuator_lag=TWO_LAGS)["popov"]["holds"] is False
    (lc,) = predict_limit_cycles(STEEP, actuator_lag=TWO_LAGS)
    assert not lc["stable"] and lc["amplitude"] == pytest.approx(0.9379, abs=1e-4)
    Ki = STEEP.pi.Ki
    small = simulate_lure(STEEP, actuator_lag=TWO_LAGS, t_final=150.0,
                          xi0=0.5 * lc["amplitude"] / Ki, n_points=1501)
    large = simulate_lure(STEEP, actuator_lag=TWO_LAGS, t_final=400.0,
                          xi0=2.0 * lc["amplitude"] / Ki, n_points=4001, blow_up=1e3)
    assert not small.diverged and np.max(np.abs(small.outputs[1][-100:])) < 0.05
    assert large.diverged  # |T_des| passed 1e3


# -------------------------------------------- predicted vs simulated cycles
@pytest.mark.parametrize("cfg, lag, t_final", [
    (SAT, (3.0, 3.0), 300.0),
    (SOFT, TWO_LAGS, 200.0),
    (PLAY, 0.05, 40.0),
    # breakpoints 1e4 apart: the cycle sits near the small ones (the amplitude grid once
    # started at 1e-3 of the largest breakpoint only, and missed it)
    (_with(pc.PiecewiseLinear((-100.0, -0.01, 0.01, 100.0), (0.3, 0.3, 2.0, 0.3, 0.3))),
     (2.0, 2.0), 300.0),
], ids=["saturation", "soft_map", "backlash", "two_scales"])
def test_predicted_limit_cycle_matches_a_long_simulation(cfg, lag, t_final):
    (lc,) = [d for d in predict_limit_cycles(cfg, actuator_lag=lag) if d["stable"]]
    sim = simulate_lure(cfg, actuator_lag=lag, t_final=t_final, xi0=0.3,
                        n_points=int(200 * t_final) + 1, rtol=1e-7, atol=1e-9)
    osc = oscillation(sim.time, sim.outputs[1], settle=0.6)
    assert abs(osc["drift"]) < 1e-3 and osc["cycles"] >= 5  # a settled cycle
    # the describing function neglects the harmonics: 15 % is the bound
    # (measured: saturation +0.8 % / -0.6 %, soft map +0.9 % / -0.6 %,
    # backlash -4.0 % / -3.9 %, two scales +0.9 % / -0.6 % in amplitude / frequency)
    assert osc["amplitude"] == pytest.approx(lc["amplitude"], rel=0.15)
    assert osc["frequency"] == pytest.approx(lc["frequency"], rel=0.15)
    assert abs(osc["bias"]) < 1e-3 * osc["amplitude"]  # odd maps, play: no bias


def test_backlash_without_a_lag_is_the_known_frequency_miss():
    # the honest miss (limit_cycles' docstring): G = (Kp s + Ki)/(M s²) does not
    # filter the play's harmonics; measured: amplitude -6.7 %, frequency -24.5 %
    # (the same with time_constant 1e-4: the method's miss, not the model's)
    (lc,) = predict_limit_cycles(PLAY)
    assert lc["stable"] and lc["frequency"] == pytest.approx(5.5285, abs=1e-3)
    sim = simulate_lure(PLAY, t_final=40.0, xi0=0.3, n_points=8001, rtol=1e-7, atol=1e-9)
    osc = oscillation(sim.time, sim.outputs[1], settle=0.6)
    assert abs(osc["drift"]) < 1e-3 and osc["cycles"] >= 5
    assert osc["amplitude"] / lc["amplitude"] - 1 == pytest.approx(-0.067, abs=0.01)
    assert osc["frequency"] / lc["frequency"] - 1 == pytest.approx(-0.245, abs=0.01)


def test_backlash_intersection_agrees_with_python_control():
    G = loop_transfer_function(PLAY, actuator_lag=0.05)
    (ours,) = limit_cycles(G, PLAY.actuator)
    amps = 0.1 * (1 + np.logspace(-3, 2, 200))
    resp = ct.describing_function_response(G, PLAY.actuator, amps,
                                           np.logspace(-1, 3, 2000), warn_nyquist=False)
    ((a, w),) = resp.intersections
    assert ours["amplitude"] == pytest.approx(a, rel=1e-4)
    assert ours["frequency"] == pytest.approx(w, rel=1e-4)


def test_saturation_cycle_sits_at_the_phase_crossover():
    (lc,) = predict_limit_cycles(SAT, actuator_lag=(3.0, 3.0))
    G = loop_transfer_function(actuator_lag=(3.0, 3.0))
    (w,) = phase_crossovers(G)
    assert lc["frequency"] == pytest.approx(w, rel=1e-12)
    # N(A) = 1 / |G(jw)|, with the textbook N of a saturation of limit 0.5
    x = 0.5 / lc["amplitude"]
    assert 2 / math.pi * (math.asin(x) + x * math.sqrt(1 - x * x)) == pytest.approx(
        1 / abs(G(1j * w)), rel=1e-10)
    # an odd map balances at b = 0 exactly; zero_mean_bias's brentq stops within its
    # xtol = 1e-14 (-4.4e-16 on one CPU, 0.0 on another)
    assert lc["stable"] and abs(lc["bias"]) <= 1e-14


def test_saturation_and_dead_zone_in_the_critical_case():
    sat = absolute_stability(SAT, actuator_lag=TWO_LAGS)
    assert sat["circle"]["holds"] is None and "critical" in sat["circle"]["reason"]
    assert sat["popov"]["holds"] is True and sat["popov"]["q"] > 0
    assert sat["guaranteed_sector"]["lower_open"] is True
    dz = absolute_stability(_with(pc.DeadZone(-0.15, 0.2)))
    assert dz["popov"]["holds"] is False and "equilibrium" in dz["popov"]["reason"]
    assert dz["guaranteed_sector"] is None
    # and indeed: a PI state inside the dead zone stays put
    sim = simulate_lure(_with(pc.DeadZone(-0.15, 0.2)), t_final=5.0, xi0=0.1 / 1.1,
                        n_points=51)
    np.testing.assert_allclose(sim.states[0], 0.1 / 1.1, rtol=1e-12)


# ------------------------------------------------ the python-control loop
def test_lure_loop_from_pwlcomp_blocks_matches_simulate_lure():
    for cfg, lag, method in ((SOFT, TWO_LAGS, "RK45"), (PLAY, 0.05, "LSODA")):
        sys = lure_loop(cfg, actuator_lag=lag)
        t = np.linspace(0.0, 3.0, 301)
        x0 = np.zeros(sys.nstates)
        x0[sys.state_labels.index("pi_xi")] = 0.3
        ref = ct.input_output_response(sys, t, 0.0, x0, solve_ivp_method=method,
                                       solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
        ours = simulate_lure(cfg, actuator_lag=lag, t_final=3.0, xi0=0.3, n_points=301,
                             rtol=1e-10, atol=1e-12)
        assert ours.state_labels == sys.state_labels
        np.testing.assert_allclose(ours.outputs, ref.outputs, atol=1e-6)


@pytest.mark.parametrize("cfg", [PAPER, PLAY, _with(pc.DeadZone(-0.15, 0.2))],
                         ids=["paper", "backlash", "dead_zone"])
def test_without_lags_the_lure_loop_is_the_houses_pwl_loop(cfg):
    # pwlcomp.closed_loop(cfg, "pwl") from the same state at w_d = 0
    sys = pc.closed_loop(cfg, "pwl")
    t = np.linspace(0.0, 2.0, 201)
    x0 = np.array(sys.x0, dtype=float)
    x0[sys.state_labels.index("pi_xi")] = 0.3
    x0[sys.state_labels.index("plant_w")] = -0.2
    ref = ct.input_output_response(sys, t, 0.0, x0, solve_ivp_method="LSODA",
                                   solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    ours = simulate_lure(cfg, t_final=2.0, xi0=0.3, w0=-0.2, n_points=201,
                         rtol=1e-10, atol=1e-12)
    for name in ("w", "T_des", "T"):
        np.testing.assert_allclose(ours.outputs[["w", "T_des", "T"].index(name)],
                                   ref.outputs[sys.output_labels.index(name)], atol=1e-6)


def test_simulation_result_plots():
    import matplotlib

    matplotlib.use("Agg")
    cplt = simulate_lure(t_final=1.0, w0=1.0, n_points=11).plot()
    assert cplt.figure is not None


def test_oscillation_measures_a_known_signal():
    t = np.linspace(0.0, 50.0, 50001)
    d = oscillation(t, -0.2 + 1.5 * np.sin(2.0 * t + 0.3), settle=0.2)
    assert d["amplitude"] == pytest.approx(1.5, rel=1e-6)
    assert d["bias"] == pytest.approx(-0.2, abs=1e-6)
    assert d["frequency"] == pytest.approx(2.0, rel=1e-6)


# ------------------------------------------------------------- bad input
@pytest.mark.parametrize("lag, exc, match", [
    (0.0, ValueError, r"actuator_lag must be > 0, got 0\.0"),
    (-1.0, ValueError, r"actuator_lag must be > 0, got -1\.0"),
    (math.nan, ValueError, r"actuator_lag must be finite, got nan"),
    ((1.0, 0.0), ValueError, r"actuator_lag\[1\] must be > 0, got 0\.0"),
    (True, TypeError, r"actuator_lag must be a sequence of numbers, got True"),
    ("1", TypeError, r"actuator_lag must be a sequence of numbers, got '1'"),
])
def test_bad_actuator_lag(lag, exc, match):
    with pytest.raises(exc, match=match):
        absolute_stability(actuator_lag=lag)
    with pytest.raises(exc, match=match):
        predict_limit_cycles(actuator_lag=lag)


def test_bad_config_and_loops():
    with pytest.raises(TypeError, match=r"config must be a PaperConfig, got 3"):
        absolute_stability(3)
    no_loop = dataclasses.replace(PAPER, pi=pc.PIParams(Kp=0.0, Ki=0.0))
    with pytest.raises(ValueError, match=r"Kp = Ki = 0: there is no loop"):
        absolute_stability(no_loop)
    with pytest.raises(TypeError, match=r"G must be a SISO control.TransferFunction"):
        circle_criterion("G", 0.0, 1.0)
    with pytest.raises(ValueError, match=r"G must be proper"):
        popov_criterion(ct.tf([1, 0, 0], [1, 1]), 0.0, 1.0)
    with pytest.raises(ValueError, match=r"upper must be > lower = 1\.0, got 0\.5"):
        circle_criterion(ct.tf([1], [1, 1]), 1.0, 0.5)
    with pytest.raises(ValueError, match=r"lower must be >= 0, got -1"):
        popov_criterion(ct.tf([1], [1, 1]), -1, 1.0)
    with pytest.raises(TypeError, match=r"open_lower must be True or False, got 1"):
        popov_criterion(ct.tf([1], [1, 1]), 0.0, 1.0, open_lower=1)
    with pytest.raises(TypeError, match=r"actuator must be a Nonlinearity, got <object"):
        limit_cycles(ct.tf([1], [1, 1]), object())
    with pytest.raises(ValueError, match=r"amplitudes must have at least 2 elements, got 1"):
        predict_limit_cycles(amplitudes=[1.0])


@pytest.mark.parametrize("kv, match", [
    (((), (), (0.0,)), r"identically zero"),
    (((0.0,), (0.0,), (-1.0, 1.0)), r"negative value -1\.0"),
    (((1.0,), (2.0,), (1.0, 1.0)), r"P\(0\) = 0 to lie in a sector, got P\(0\) = 1\.0"),
])
def test_maps_without_a_sector(kv, match):
    with pytest.raises(ValueError, match=match):
        map_sector(*kv)


class _ZeroMap(pc.Nonlinearity):
    """An actuator that passes nothing: slope 0 everywhere, no sector."""

    def kernel(self):
        return ActuatorKernel(STATIC_MAP, *as_arrays((), (), (0.0,), ()))


def test_a_configuration_without_a_sector_has_a_documented_answer():
    # a map that is zero everywhere (a custom kind: the stock ones refuse slope 0
    # everywhere) and a backlash: holds None with the reason, never an exception
    for cfg, why in ((_with(_ZeroMap()), r"no sector, .*identically zero"),
                     (PLAY, r"Backlash has memory")):
        r = absolute_stability(cfg)
        assert r["sector"]["m_min"] is None and r["guaranteed_sector"] is None
        for v in (r["circle"], r["popov"]):
            assert v["holds"] is None and re.search(why, v["reason"])
        json.dumps(r, allow_nan=False)
    assert predict_limit_cycles(_with(_ZeroMap())) == []  # N = 0: the loop is open
    with pytest.raises(ValueError, match=r"identically zero"):
        _ZeroMap().sector()


def test_a_sampled_configuration_is_analysed_as_continuous_with_a_note():
    cfg = dataclasses.replace(PAPER, sampling=pc.SamplingParams(Ts=0.001))
    notes = absolute_stability(cfg)["notes"]
    assert any("sampled (Ts = 0.001 s)" in n for n in notes)


def test_a_linear_loop_unstable_at_the_lower_bound_fails_with_a_reason():
    G = loop_transfer_function(actuator_lag=(3.0, 3.0))  # linear limit 0.695
    r = popov_criterion(G, 0.8, 2.0)
    assert r["holds"] is False and r["case"] == "unstable" and "unstable" in r["reason"]


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(t_final=0.0), ValueError, r"t_final must be > 0, got 0\.0"),
    (dict(n_points=1), ValueError, r"n_points must be >= 2, got 1"),
    (dict(xi0=math.inf), ValueError, r"xi0 must be finite, got inf"),
    (dict(blow_up=-1.0), ValueError, r"blow_up must be > 0, got -1\.0"),
])
def test_bad_simulation_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        simulate_lure(**kwargs)


def test_bad_oscillation_arguments():
    with pytest.raises(ValueError, match=r"same length, got 3 and 2"):
        oscillation([0, 1, 2], [0, 1])
    with pytest.raises(ValueError, match=r"settle must be < 1, got 1\.0"):
        oscillation([0, 1, 2], [0, 1, 0], settle=1.0)


@pytest.mark.parametrize("kw, exc, match", [
    ({"rtol": float("nan")}, ValueError, r"rtol must be .*nan"),   # ran, w(1) = -3e6
    ({"rtol": -1.0}, ValueError, r"rtol must be > 0, got -1.0"),
    ({"atol": "a"}, TypeError, r"atol must be a real number, got 'a'"),
])
def test_simulate_lure_refuses_bad_tolerances(kw, exc, match):
    with pytest.raises(exc, match=match):
        simulate_lure(t_final=1.0, w0=1.0, **kw)
