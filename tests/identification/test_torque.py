"""The torque reconstructed from a speed log: closed forms, then the issue's numbers.

The staircase logs are stepped here in closed form (``w(t) = T/B + (w0 - T/B) e^{-Bt/M}``
for a held torque), independently of the reconstruction; the smooth ones are
``pwlcomp.simulate`` runs of the paper's nn loop on a 1 kHz output grid. Tolerances are
issue 21's; the closed forms are held to rounding.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.identification import identify_actuator
from pwlcomp.identification.torque import (
    is_staircase,
    smooth_torque,
    smoothing_window,
    torque_from_speed,
    zoh_torque,
)

ROOT = Path(__file__).resolve().parents[2]
SIX = pc.load_config(ROOT / "examples" / "six_segments.toml")


def _staircase(P, plant, seed, levels, hold=50, dt=1e-3, noise=1e-3):
    """``u`` held ``hold`` samples per level, and ``w`` stepped in closed form, plus noise."""
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.uniform(-2.0, 2.0, levels), hold)
    T = np.asarray(P(u), dtype=float)
    w = np.zeros(len(u))
    decay = math.exp(-plant.B * dt / plant.M)
    for k in range(len(u) - 1):
        w[k + 1] = T[k] / plant.B + (w[k] - T[k] / plant.B) * decay
    return u, T, w + noise * rng.standard_normal(len(u))


# --------------------------------------------------------------------------
# closed forms
# --------------------------------------------------------------------------
def test_zoh_inverts_the_sampled_plant_exactly():
    plant = pc.PlantParams(M=0.015, B=0.951)
    u, T, w = _staircase(pc.PiecewiseLinear.from_paper(), plant, 0, 20, noise=0.0)
    assert np.max(np.abs(zoh_torque(w, 1e-3, plant) - T[:-1])) < 1e-9


def test_zoh_without_damping_is_the_difference_quotient():
    w = np.array([0.0, 0.1, 0.3, 0.2])
    T = zoh_torque(w, 0.01, pc.PlantParams(M=0.5, B=0.0))
    assert np.allclose(T, 0.5 * np.diff(w) / 0.01)


def test_zoh_subtracts_viscous_friction_exactly():
    """Viscous friction Fv adds to B: the plant M w' + (B + Fv) w = T, stepped in closed form."""
    plant = pc.PlantParams(M=0.05, B=0.3, friction=pc.Friction(viscous=0.1))
    damped = pc.PlantParams(M=0.05, B=0.4)
    _, T, w = _staircase(SIX.actuator, damped, 1, 10, noise=0.0)
    assert np.max(np.abs(zoh_torque(w, 1e-3, plant) - T[:-1])) < 1e-9


def test_the_smoothing_derivative_of_a_sine():
    """w = sin t: T = M cos t + B sin t; a quadratic Savitzky-Golay fit of half-width h has
    a bias of order w''' h² / 6 in w' (here 1e-5) and none at a straight stretch of u."""
    plant = pc.PlantParams(M=0.015, B=0.951)
    t = np.arange(0, 6, 1e-3)
    u_s, T, W = smooth_torque(t, np.sin(t), 1e-3, plant)
    exact = 0.015 * np.cos(t) + 0.951 * np.sin(t)
    inner = slice(W, len(t) - W)
    assert W == smoothing_window(1e-3, plant, len(t)) == 15
    assert np.max(np.abs(T[inner] - exact[inner])) < 1e-5
    assert np.allclose(u_s, t, atol=1e-12)


@pytest.mark.parametrize("u, expected", [
    (np.repeat([0.1, -0.3, 0.7], 5), True),
    (np.sin(np.arange(100) * 0.01), False),
    (np.r_[np.zeros(3), np.arange(7.0)], False),   # 2 repeats in 9 steps
])
def test_is_staircase(u, expected):
    assert is_staircase(u) is expected


def test_auto_chooses_by_the_command():
    plant = pc.PlantParams()
    u = np.repeat(np.linspace(-1, 1, 20), 10)
    assert torque_from_speed(u, np.zeros(200), 1e-3, plant).method == "zoh"
    smooth = torque_from_speed(np.sin(np.arange(200) * 0.01), np.zeros(200), 1e-3, plant)
    assert smooth.method == "derivative" and smooth.window == 15
    assert len(smooth.u) == len(smooth.T) == 200 - 14  # the filter's ends left out


# --------------------------------------------------------------------------
# the numbers
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run_1khz():
    """The paper's nn loop on sin t, 20 s, reported every 1 ms (a continuous loop: u smooth)."""
    return pc.simulate(pc.PaperConfig(), "nn", "sine", 20.0, dt=1e-3)


def test_speed_only_matches_the_torque_log(run_1khz):
    """1 kHz, 1e-3 rad/s noise on w, the exact plant: breakpoints within 0.005 and slopes
    within 1 % of the fit to the (noise-free) torque of the same run; with B 5 % high the
    same breakpoints and slopes 5 ± 1 % high. Three segments: the data's count (u reaches
    0.705, only 0.005 past the kink at 0.7; see the issue's closed-loop case)."""
    u, T, w = (run_1khz.outputs[k] for k in ("u", "T", "w"))
    ref = identify_actuator(u, T, segments=3)
    wn = w + 1e-3 * np.random.default_rng(0).standard_normal(len(w))
    plant = pc.PaperConfig().plant
    fit = identify_actuator(u, w=wn, dt=1e-3, plant=plant, segments=3)
    assert fit.reconstruction == "derivative (Savitzky-Golay, 15 samples)"
    assert np.max(np.abs(np.array(fit.breakpoints) - ref.breakpoints)) <= 0.005
    assert np.max(np.abs(np.array(fit.slopes) / ref.slopes - 1)) <= 0.01
    assert any(w.startswith("only P/B is identifiable") for w in fit.warnings)
    high = identify_actuator(u, w=wn, dt=1e-3, plant=pc.PlantParams(M=plant.M, B=1.05 * plant.B),
                             segments=3)
    assert np.max(np.abs(np.array(high.breakpoints) - ref.breakpoints)) <= 0.005
    assert np.max(np.abs(np.array(high.slopes) / ref.slopes - 1.05)) <= 0.01


def test_speed_only_auto_finds_the_kink_the_log_barely_passes(run_1khz):
    """With segments="auto" the 20 001 samples find the kink at 0.7 as well (u passes it by
    0.005, 360 samples; noise-free, the torque log's fit has it too). The slopes the data
    span are within the issue's 1 % of the torque log's; the fourth, fitted over 0.005 of u,
    has a relative standard error of 1.8 % (its fit's Jacobian; the slope of a line over
    a span h from n samples of noise sigma has sigma sqrt(12 / n) / h), so 1 % is below
    its own uncertainty: it is held to three standard errors instead."""
    u, T, w = (run_1khz.outputs[k] for k in ("u", "T", "w"))
    ref = identify_actuator(u, T)
    wn = w + 1e-3 * np.random.default_rng(0).standard_normal(len(w))
    fit = identify_actuator(u, w=wn, dt=1e-3, plant=pc.PaperConfig().plant)
    assert ref.segments == fit.segments == 4
    assert np.max(np.abs(np.array(fit.breakpoints) - ref.breakpoints)) <= 0.005
    err = np.abs(np.array(fit.slopes) / ref.slopes - 1)
    assert np.max(err[:3]) <= 0.01
    rel_se = fit.slope_stderr[3] / fit.slopes[3]
    assert 0.005 < rel_se < 0.05 and err[3] <= 3 * rel_se


@pytest.mark.parametrize("name, P, plant, tol_b", [
    ("paper", pc.PiecewiseLinear.from_paper(), pc.PlantParams(), 0.05),
    ("six", SIX.actuator, SIX.plant, 0.02),
])
def test_a_staircase_log(name, P, plant, tol_b):
    """A 50 ms staircase of random u on [-2, 2] at 1 kHz, 1e-3 rad/s noise on w, 400 levels
    (20 s, as the smooth 1 kHz log): the exact zero-order-hold inverse; breakpoints within
    0.05 (paper) / 0.02 (six), slopes within 5 %, and the count found by the BIC, on three
    seeds (10 of 10 in the closing note of issue 21). A 2 s log (40 levels) is not enough
    for the six-segment map (6 seeds of 10 miss the count or the tolerances): its 0.3- and
    0.4-wide middle segments then hold one to three levels each on most seeds."""
    for seed in range(3):
        u, _, w = _staircase(P, plant, seed, 400)
        fit = identify_actuator(u, w=w, dt=1e-3, plant=plant)
        assert fit.reconstruction == "zoh" and fit.segments == len(P.slopes)
        assert np.max(np.abs(np.array(fit.breakpoints) - P.breakpoints)) <= tol_b
        assert np.max(np.abs(np.array(fit.slopes) / P.slopes - 1)) <= 0.05
