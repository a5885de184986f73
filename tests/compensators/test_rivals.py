"""The rival compensators: closed forms, an independent transcription, the loop targets.

Independent references: the regressor and the estimated map against the
actuator's own evaluation (exact arithmetic up to rounding: 1e-12); the
least-squares law against a transcription in matrix form written here
(1e-12); its Lyapunov property (V̇ = -ε²/n) by finite differences (1e-6);
the loops against the issue's targets.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.compensators.adaptive_inverse import (
    adaptive_bounds,
    adaptive_inverse_output,
    adaptive_knots,
    adaptive_map_values,
    adaptive_rates_into,
    adaptive_regressor,
)
from pwlcomp.compensators.torque_loop import nominal_slope, torque_loop_gain, torque_loop_rate
from pwlcomp.params.compensators import AdaptiveInverseParams, TorqueLoopParams
from pwlcomp.studies.sweeps import random_configs

PAPER = pc.PaperConfig()
SIX = pc.PiecewiseLinear([-1.0, -0.4, -0.1, 0.3, 0.9], [0.4, 1.6, 0.6, 1.2, 2.5, 0.8])


def _phi(u, knots):
    out = np.empty(len(knots) + 1)
    adaptive_regressor(u, knots, out)
    return out


def _rates(state, *args):
    out = np.empty(state.shape)
    adaptive_rates_into(out, state, *args)
    return out


@pytest.mark.parametrize("act", [PAPER.actuator, SIX, pc.PiecewiseLinear([0.5], [1.0, 3.0])])
def test_regressor_and_map_are_the_actuator(act):
    cfg = dataclasses.replace(PAPER, actuator=act)
    knots, theta = adaptive_knots(cfg), np.array(act.slopes)
    np.testing.assert_array_equal(knots, act.breakpoints)
    values = np.empty(len(knots))
    adaptive_map_values(knots, theta, values)
    np.testing.assert_allclose(values, act.kernel().values, atol=1e-12)
    for u in np.linspace(-3, 3, 61):
        phi = _phi(u, knots)
        assert theta @ phi == pytest.approx(act(u), abs=1e-12)
        T = act(u)
        assert adaptive_inverse_output(T, theta, knots, 0.01, 100.0) == pytest.approx(u, abs=1e-12)


def _ls_law(theta, P, phi, T, gamma, lo, hi):
    """The projected normalised least-squares law, transcribed in matrix form."""
    n = 1.0 + phi @ P @ phi
    eps = T - theta @ phi
    tau = gamma * P @ phi * eps / n
    active = False
    for j in range(len(theta)):
        if (theta[j] <= lo and tau[j] < 0) or (theta[j] >= hi and tau[j] > 0):
            active = True
            tau = tau - P[:, j] * tau[j] / P[j, j]
    dP = np.zeros_like(P) if active else -gamma * np.outer(P @ phi, P @ phi) / n
    return tau, dP


def test_least_squares_law_against_a_transcription():
    cfg = dataclasses.replace(PAPER, actuator=SIX)
    knots = adaptive_knots(cfg)
    rng = np.random.default_rng(3)
    for trial in range(40):
        n = len(knots) + 1
        A = rng.normal(size=(n, n))
        P = A @ A.T + 0.1 * np.eye(n)
        theta = rng.uniform(0.2, 3.0, n)
        if trial % 4 == 0:           # a component at each bound: the projection
            theta[0], theta[-1] = 0.2, 3.0
        u, T = rng.uniform(-2, 2), rng.uniform(-2, 2)
        state = np.concatenate((theta, P.ravel()))
        got = _rates(state, u, T, knots, 7.0, 0.2, 3.0)
        tau, dP = _ls_law(theta, P, _phi(u, knots), T, 7.0, 0.2, 3.0)
        np.testing.assert_allclose(got[:n], tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got[n:], dP.ravel(), rtol=1e-12, atol=1e-12)


def test_lyapunov_function_decreases_as_derived():
    """V = θ̃ᵀP⁻¹θ̃/γ: dV/dt = -ε²/(1 + φᵀPφ) inside the box (finite difference, 1e-5)."""
    knots, true = adaptive_knots(PAPER), np.array(PAPER.actuator.slopes)
    rng = np.random.default_rng(5)
    gamma, h = 50.0, 1e-5
    for _ in range(20):
        n = len(true)
        A = rng.normal(size=(n, n))
        P = A @ A.T + np.eye(n)
        theta = rng.uniform(0.6, 1.6, n)
        u = rng.uniform(-1.5, 1.5)
        T = PAPER.actuator(u)
        state = np.concatenate((theta, P.ravel()))
        d = _rates(state, u, T, knots, gamma, 0.01, 100.0)

        def V(s, n=n):
            th, PP = s[:n], s[n:].reshape(n, n)
            return (true - th) @ np.linalg.solve(PP, true - th) / gamma

        dV = (V(state + h * d) - V(state - h * d)) / (2 * h)
        phi = _phi(u, knots)
        # central difference, h = 1e-5: rounding ~ eps |V| / h ~ 1e-7 of dV here
        assert dV == pytest.approx(-(T - theta @ phi) ** 2 / (1 + phi @ P @ phi), rel=1e-5)


def test_torque_loop_closed_forms():
    assert torque_loop_rate(1.0, 0.5, 0.2, 10.0, 2.0, -np.inf, np.inf) == 10.0 * 0.8 + 0.25
    assert torque_loop_rate(1.0, 0.0, 0.2, 10.0, 2.0, -0.5, 0.5) == pytest.approx(3.0)
    assert nominal_slope(PAPER) == pytest.approx(1.0)          # sqrt(0.5 * 2)
    assert torque_loop_gain(PAPER) == pytest.approx(20 * 0.951 / 0.015 / 0.5)
    sampled = pc.design_for_sampling(None, 1e-3)
    assert torque_loop_gain(sampled) == pytest.approx(0.7 * 1.0 / (2.0 * 1e-3))


def _ratio(cfg, mode, ref, duration=20.0):
    lin = pc.simulate(cfg, "linear", ref, duration)
    pwl = pc.simulate(cfg, "pwl", ref, duration)
    run = pc.simulate(cfg, mode, ref, duration)
    return pc.metrics(run, lin)["rms_deviation"] / pc.metrics(pwl, lin)["rms_deviation"], run


@pytest.mark.parametrize("mode", ["torque_loop", "adaptive_inverse"])
@pytest.mark.parametrize("ref", ["sine", "square"])
def test_paper_loop_within_5_percent_of_pi_alone(mode, ref):
    """Measured: torque loop 0.08 % (sine), adaptive inverse 3.1 % / 3.3 %."""
    r, run = _ratio(PAPER, mode, ref)
    assert r <= 0.05 and run.bounded


@pytest.mark.parametrize("mode", ["torque_loop", "adaptive_inverse"])
def test_random_actuators(mode):
    """Bounded in every loop, at most 20 % of PI alone's deviation in at least 90 %."""
    ratios, unbounded = [], 0
    for cfg in random_configs(20):
        r, run = _ratio(cfg, mode, "sine")
        ratios.append(r)
        unbounded += not run.bounded
    assert unbounded == 0
    assert np.mean(np.array(ratios) <= 0.2) >= 0.9, np.sort(ratios)[-4:]


def test_slope_estimates_converge_on_an_exciting_reference():
    """A sine of amplitude 1.5 visits all four segments of the paper's actuator; every
    estimate starts at 1.4, away from every true slope."""
    cfg = dataclasses.replace(PAPER, adaptive_inverse=AdaptiveInverseParams(initial_slope=1.4))
    run = pc.simulate(cfg, "adaptive_inverse", pc.Sine(1.5, 1.0), 20.0)
    labels = list(run.state_labels)
    i = labels.index("adaptive_theta[0]")
    theta = np.asarray(run.states)[i:i + 4]
    true = np.array(PAPER.actuator.slopes)
    start = np.abs(theta[:, 0] - true)
    end = np.abs(theta[:, -1] - true)
    assert np.all(end <= 0.02 * true) and np.all(end < 0.1 * start)


def test_fixed_inverse_with_a_slope_error_loses_to_the_adaptive_one():
    wrong = PAPER.actuator.scaled(1.2)               # every slope 20 % too steep
    for ref in ("sine", "square"):
        lin = pc.simulate(PAPER, "linear", ref, 20.0)
        fixed = pc.simulate(PAPER, "inverse", ref, 20.0, inverse_model=wrong)
        adaptive = pc.simulate(PAPER, "adaptive_inverse", ref, 20.0)
        assert (pc.metrics(adaptive, lin)["rms_deviation"]
                < pc.metrics(fixed, lin)["rms_deviation"])


@pytest.mark.parametrize("make, exc, match", [
    (lambda: TorqueLoopParams(gain=0.0), ValueError, r"TorqueLoopParams\.gain must be > 0"),
    (lambda: TorqueLoopParams(gain=-1.0), ValueError, r"TorqueLoopParams\.gain must be > 0"),
    (lambda: TorqueLoopParams(nominal_slope=float("nan")), ValueError, "must be finite"),
    (lambda: TorqueLoopParams(bandwidth_factor=True), TypeError, "must be a real number"),
    (lambda: AdaptiveInverseParams(slope_min=2.0, slope_max=1.0), ValueError,
     r"slope_min must be < slope_max, got slope_min = 2\.0 >= slope_max = 1\.0"),
    (lambda: AdaptiveInverseParams(slope_min=1.0, slope_max=1.0), ValueError,
     "slope_min must be < slope_max"),
    (lambda: AdaptiveInverseParams(slope_min=0.0), ValueError, r"slope_min must be > 0"),
    (lambda: AdaptiveInverseParams(slope_min=-1.0), ValueError, r"slope_min must be > 0"),
    (lambda: AdaptiveInverseParams(gain=0.0), ValueError, r"AdaptiveInverseParams\.gain"),
    (lambda: AdaptiveInverseParams(slope_min=0.5, slope_max=2.0, initial_slope=3.0),
     ValueError, "initial_slope must lie in"),
    (lambda: adaptive_bounds(dataclasses.replace(PAPER, adaptive_inverse=AdaptiveInverseParams(
        slope_min=9.0))), ValueError, "0 < slope_min < slope_max"),
])
def test_bad_input(make, exc, match):
    with pytest.raises(exc, match=match):
        make()
