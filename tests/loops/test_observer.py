"""Without a torque sensor: the speed-based torque observer in the sampled loop (issue 22).

What is checked, and against what:

* the kernel against the plant's own ZOH step (the estimate recovers the held
  torque, 1e-12 relative: rounding of one exp and a division) and the low-pass
  against its closed-form step response ``1 - c^(k+1)``;
* both sampled backends bit for bit (asserted 1e-9 as the other sampled
  tests; 0 in practice) and the state layout against the diagram, for every
  mode;
* ``τ = 0`` with the exact plant against the measured-``T`` loop, max |Δw| ≤
  1e-12 (the issue's bound; the estimate differs from the held torque by
  rounding only);
* the issue's numbers (paper's loop, 1 kHz, delay 1, 20 s; ratio = rms
  deviation from the sampled linear loop / PI alone's), each its own target.
  One target is missed and marked so (strict xfail): at τ = 2 ms the
  margin rule's gain (246 s⁻¹) does worse on the sine than the sensor's 350
  s⁻¹ (measured 0.89 % against 0.53 %).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.blocks.observer import observer_coefficients, observer_step
from pwlcomp.blocks.servo import plant_step
from pwlcomp.loops.layout import state_layout
from pwlcomp.loops.modes import MEASURES_T
from pwlcomp.loops.scenario import Scenario
from pwlcomp.params.toml import loads_config
from pwlcomp.signals.faults import MeasurementNoise, StepDisturbance

D, TS = 20.0, 1e-3
P = pc.PaperConfig().plant
NOISE = MeasurementNoise(w_std=1e-3, seed=0, sample_time=1e-3)
V2 = dataclasses.replace(pc.PaperConfig(), compensator=pc.CompensatorParams(use_nn=False))
LOOPS = {"nn": (pc.PaperConfig(), "nn"), "v2 alone": (V2, "nn"),
         "torque loop": (pc.PaperConfig(), "torque_loop"),
         "adaptive inverse": (pc.PaperConfig(), "adaptive_inverse")}


def observed(base=None, tau=2e-3, plant=None, **kw):
    return pc.design_for_sampling(base, TS, observer=pc.ObserverParams(tau, plant), **kw)


def ratio(cfg, mode, ref, linear_cfg=None, **kw):
    """rms deviation from the sampled linear loop / PI alone's (the observer does not enter
    the linear and PI-only loops: they read no T)."""
    lin = pc.simulate(cfg, "linear", ref, D, **kw)
    pwl = pc.simulate(cfg, "pwl", ref, D, **kw)
    run = pc.simulate(cfg, mode, ref, D, **kw)
    assert run.bounded
    dev_lin = lin if linear_cfg is None else pc.simulate(linear_cfg, "linear", ref, D, **kw)
    return pc.metrics(run, dev_lin)["rms_deviation"] / pc.metrics(pwl, lin)["rms_deviation"]


# -- the kernel -----------------------------------------------------------------------
def test_the_estimate_inverts_the_plant_step():
    rng = np.random.default_rng(1)
    a, gain, c = observer_coefficients(P.M, P.B, TS, 0.0)
    assert c == 0.0 and a == math.exp(-P.B * TS / P.M)
    for _ in range(200):
        w0, T = rng.normal(scale=2.0, size=2)
        w1 = plant_step(w0, T, 0.0, P.M, P.B, 0.0, 0.0, 1.0, TS, 0)
        assert observer_step(w1, w0, rng.normal(), a, gain, c) == pytest.approx(
            T, rel=1e-12, abs=1e-13)


def test_under_a_load_the_estimate_is_the_accelerating_torque():
    a, gain, c = observer_coefficients(P.M, P.B, TS, 0.0)
    w1 = plant_step(0.3, 1.0, 0.25, P.M, P.B, 0.0, 0.0, 1.0, TS, 0)
    assert observer_step(w1, 0.3, 0.0, a, gain, c) == pytest.approx(0.75, rel=1e-12)


def test_the_low_pass_step_response():
    tau = 3e-3
    a, gain, c = observer_coefficients(P.M, P.B, TS, tau)
    assert c == pytest.approx(math.exp(-TS / tau), rel=1e-15)
    w_prev, T_hat, w = 0.0, 0.0, 0.0
    for k in range(30):   # the plant under T = 1 from rest: raw estimate 1 at every sample
        w_next = plant_step(w, 1.0, 0.0, P.M, P.B, 0.0, 0.0, 1.0, TS, 0)
        w_prev, w = w, w_next
        T_hat = observer_step(w, w_prev, T_hat, a, gain, c)
        assert T_hat == pytest.approx(1.0 - c ** (k + 1), rel=1e-12)


# -- the loop: backends, layout, identity at tau = 0 -------------------------------------
@pytest.mark.parametrize("mode", pc.MODES)
def test_backends_agree_and_the_layout_is_the_diagram(mode):
    cfg = observed(tau=2e-3)
    kw = dict(noise=MeasurementNoise(2e-3, 0.05, seed=3), disturbance=StepDisturbance(0.4, 0.2))
    f = pc.simulate(cfg, mode, "sine", 0.8, backend="fused", on_unbounded="ignore", **kw)
    b = pc.simulate(cfg, mode, "sine", 0.8, backend="blocks", on_unbounded="ignore", **kw)
    assert f.state_labels == b.state_labels
    assert np.max(np.abs(f.states - b.states)) <= 1e-9
    assert np.max(np.abs(f.outputs["u"] - b.outputs["u"])) <= 1e-9
    lay = state_layout(Scenario(cfg, mode, "sine"))
    sys = pc.closed_loop(cfg, mode, "sine")
    assert lay.state_labels == list(sys.state_labels)
    np.testing.assert_array_equal(lay.x0, sys.x0)
    has = "observer_T_hat" in lay.state_labels
    assert has == (mode in MEASURES_T)


@pytest.mark.parametrize("case", ["delay 2, capped, quantised", "delay 0", "friction",
                                  "model plant"])
def test_backends_agree_beyond_the_paper(case):
    if case.startswith("delay 2"):
        cfg = observed(tau=5e-3, delay=2, method="capped", w_quantum=1e-3)
    elif case == "delay 0":
        cfg = observed(tau=0.0, delay=0)
    elif case == "friction":
        cfg = observed(dataclasses.replace(pc.PaperConfig(), plant=pc.PlantParams(
            friction=pc.Friction(0.05, 0.1))))
    else:
        cfg = observed(plant=pc.PlantParams(M=0.02, B=1.2))
    for mode in ("nn", "torque_loop"):
        f = pc.simulate(cfg, mode, "square", 0.6, backend="fused", on_unbounded="ignore")
        b = pc.simulate(cfg, mode, "square", 0.6, backend="blocks", on_unbounded="ignore")
        assert np.max(np.abs(f.states - b.states)) <= 1e-9


@pytest.mark.parametrize("name", list(LOOPS))
@pytest.mark.parametrize("ref", ["sine", "square"])
def test_tau_zero_with_the_exact_plant_is_the_measured_T_loop(name, ref):
    base, mode = LOOPS[name]
    sensor = pc.design_for_sampling(base, TS)
    obs = observed(base, tau=0.0)
    a = pc.simulate(sensor, mode, ref, D)
    b = pc.simulate(obs, mode, ref, D)
    assert np.max(np.abs(a.outputs["w"] - b.outputs["w"])) <= 1e-12


def test_modes_without_T_are_unchanged():
    sensor, obs = pc.design_for_sampling(None, TS), observed()
    for mode in ("linear", "pwl", "inverse"):
        a, b = pc.simulate(sensor, mode, "square", 5.0), pc.simulate(obs, mode, "square", 5.0)
        assert a.state_labels == b.state_labels
        np.testing.assert_array_equal(a.outputs["w"], b.outputs["w"])


def test_a_torque_sensor_noise_does_not_reach_the_observer_loop():
    cfg = observed()
    quiet = pc.simulate(cfg, "nn", "sine", 2.0)
    noisy = pc.simulate(cfg, "nn", "sine", 2.0, noise=MeasurementNoise(0.0, 0.05, seed=1))
    np.testing.assert_array_equal(quiet.outputs["w"], noisy.outputs["w"])


# -- the numbers ---------------------------------------------------------------------
@pytest.mark.parametrize("name, sine, square", [("nn", 0.010, 0.030), ("v2 alone", 0.009, 0.027),
                                               ("torque loop", 0.014, 0.043)])
def test_tau_2ms_with_the_rule_s_gain(name, sine, square):
    base, mode = LOOPS[name]
    cfg = observed(base)
    assert ratio(cfg, mode, "sine") <= sine
    assert ratio(cfg, mode, "square") <= square


def test_tau_2ms_with_speed_noise_on_every_loop():
    cfg = observed()
    assert ratio(cfg, "nn", "sine", noise=NOISE) <= 0.0105
    assert ratio(cfg, "nn", "square", noise=NOISE) <= 0.031


def _unredesigned(tau):
    """The sensor design's gains (350 s⁻¹), the observer in the loop."""
    cfg = pc.design_for_sampling(None, TS)
    return dataclasses.replace(cfg, sampling=dataclasses.replace(
        cfg.sampling, observer=pc.ObserverParams(tau)))


@pytest.mark.parametrize("tau, target", [
    pytest.param(2e-3, 0.010, marks=pytest.mark.xfail(strict=True, reason=(
        "target missed: at tau = 2 ms the rule's gain (246 1/s, PM 28.5 deg) gives 0.89 % "
        "on the sine, the unredesigned 350 1/s (PM 14.7 deg) 0.53 %"))),
    (5e-3, 0.013), (10e-3, 0.025), (20e-3, 0.056)])
def test_tau_sweep(tau, target):
    designed = ratio(observed(tau=tau), "nn", "sine")
    assert designed <= target
    assert designed <= ratio(_unredesigned(tau), "nn", "sine")


@pytest.mark.parametrize("tau, target", [(2e-3, 0.010), (5e-3, 0.013), (10e-3, 0.025),
                                         (20e-3, 0.056)])
def test_tau_sweep_bounded_and_within_target(tau, target):
    assert ratio(observed(tau=tau), "nn", "sine") <= target
    for ref in ("sine", "square"):
        assert pc.simulate(_unredesigned(tau), "nn", ref, D).bounded


def test_a_wrong_B_follows_the_model_plant_s_linear_loop():
    """B̂ = 1.1 B: within 1 % of the *model* plant's sampled linear loop, far from the true
    one (measured 38 %, the README's figure: 30-45 % asserted)."""
    model = pc.PlantParams(M=P.M, B=1.1 * P.B)
    cfg = observed(plant=model)
    model_linear = dataclasses.replace(cfg, plant=model)
    assert ratio(cfg, "nn", "sine", linear_cfg=model_linear) <= 0.010
    assert 0.30 <= ratio(cfg, "nn", "sine") <= 0.45


def test_B_matters_M_hardly():
    """The README's sensitivity: about 4 percentage points of deviation per 1 % error in B̂
    (asserted 3-5 at +5 %), almost nothing for M̂ (±10 %: under 0.6 points)."""
    exact = ratio(observed(), "nn", "sine")
    b5 = ratio(observed(plant=pc.PlantParams(M=P.M, B=1.05 * P.B)), "nn", "sine")
    assert 3.0 <= 100 * (b5 - exact) / 5 <= 5.0
    for f in (0.9, 1.1):
        m = ratio(observed(plant=pc.PlantParams(M=f * P.M, B=P.B)), "nn", "sine")
        assert abs(m - exact) <= 0.006


def test_a_load_step_is_rejected_by_the_inner_loop():
    dist = StepDisturbance(8.0, 0.3)
    sensor, obs = pc.design_for_sampling(None, TS), observed()
    no_load = pc.simulate(sensor, "linear", "sine", D)
    with_obs = pc.simulate(obs, "nn", "sine", D, disturbance=dist)
    with_T = pc.simulate(sensor, "nn", "sine", D, disturbance=dist)
    assert pc.metrics(with_obs, no_load)["rms_deviation"] <= 0.002
    assert 0.03 <= pc.metrics(with_T, no_load)["rms_deviation"] <= 0.05   # ≈ 0.04


# -- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("make, exc, match", [
    (lambda: pc.ObserverParams(-1e-3), ValueError,
     r"ObserverParams\.tau must be >= 0, got -0\.001"),
    (lambda: pc.ObserverParams(math.nan), ValueError, r"ObserverParams\.tau must be finite"),
    (lambda: pc.ObserverParams("2ms"), TypeError, r"ObserverParams\.tau must be a real"),
    (lambda: pc.SamplingParams(1e-3, observer=pc.ObserverParams(5e-6)), ValueError,
     r"SamplingParams\.observer\.tau must be 0 \(no filter\) or at least Ts/100 = 1e-05.*"
     r"got 5e-06"),
    (lambda: pc.ObserverParams(plant=pc.PlantParams(M=0.0)), ValueError,
     r"PlantParams\.M must be > 0"),
    (lambda: pc.ObserverParams(plant=pc.PlantParams(B=0.0)), ValueError,
     r"ObserverParams\.plant\.B must be > 0 .*got 0\.0"),
    (lambda: pc.ObserverParams(plant=(0.015, 0.951)), TypeError,
     r"ObserverParams\.plant must be a PlantParams"),
    (lambda: pc.SamplingParams(1e-3, observer=2e-3), TypeError,
     r"SamplingParams\.observer must be a ObserverParams, got 0\.002"),
    (lambda: pc.PaperConfig(plant=pc.PlantParams(B=0.0),
                            sampling=pc.SamplingParams(1e-3, observer=pc.ObserverParams())),
     ValueError, r"PaperConfig\.sampling\.observer: .*whose B = 0\.0"),
    (lambda: loads_config("[sampling.observer]\ntau = 0.002\n"), ValueError,
     r"sampling\.Ts: missing; .*a torque observer, \[sampling\.observer\], runs only on a "
     r"sampled loop"),
    (lambda: loads_config("[sampling]\nTs = 1e-3\n[sampling.observer]\ntau = -1\n"),
     ValueError, r"sampling\.observer\.tau: must be >= 0, got -1"),
    (lambda: loads_config("[sampling]\nTs = 1e-3\n[sampling.observer]\ntau = nan\n"),
     ValueError, r"sampling\.observer\.tau: must be finite"),
    (lambda: loads_config("[sampling]\nTs = 1e-3\n[sampling.observer]\ntau = 1e-6\n"),
     ValueError, r"sampling\.observer\.tau: must be 0 \(no filter\) or at least Ts/100"),
    (lambda: loads_config("[sampling]\nTs = 1e-3\n[sampling.observer.plant]\nB = 0.0\n"),
     ValueError, r"sampling\.observer\.plant\.B: must be > 0"),
    (lambda: loads_config("[sampling]\nTs = 1e-3\n[sampling.observer.plant]\nM = -1.0\n"),
     ValueError, r"sampling\.observer\.plant\.M: must be > 0, got -1\.0"),
    (lambda: loads_config("[sampling]\nTs = 1e-3\nobserver = 0.002\n"), ValueError,
     r"sampling\.observer: must be a table \[sampling\.observer\], got 0\.002"),
    (lambda: loads_config("[sampling]\nTs = 1e-3\n[sampling.observer]\nT = 1\n"), ValueError,
     r"sampling\.observer\.T: unknown key; allowed: plant, tau"),
])
def test_bad_input(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


def test_the_example_file():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "no_torque_sensor.toml"
    cfg = pc.load_config(path)
    assert cfg.sampling.observer == pc.ObserverParams(2e-3) and cfg.sampling.Ts == TS
    assert pc.design_for_sampling(cfg, TS).compensator == observed().compensator


def test_toml_round_trip():
    for obs in (pc.ObserverParams(), pc.ObserverParams(0.0),
                pc.ObserverParams(5e-3, pc.PlantParams(M=0.02, B=1.1))):
        cfg = observed(tau=obs.tau, plant=obs.plant)
        text = pc.dumps_config(cfg)
        assert "[sampling.observer]" in text
        assert loads_config(text) == cfg
    assert "observer" not in pc.dumps_config(pc.design_for_sampling(None, TS))
