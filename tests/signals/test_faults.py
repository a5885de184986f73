"""Fault scenarios: each signal is a pure function of time, and each enters the right block."""

from __future__ import annotations

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.nonlinearity import Backlash, DeadZone
from pwlcomp.signals.faults import (
    ActuatorChange,
    MeasurementNoise,
    StepDisturbance,
    signal_values,
)


def test_step_disturbance():
    d = StepDisturbance(time=2.0, magnitude=0.3)
    assert (d(1.999), d(2.0), d(5.0)) == (0.0, 0.3, 0.3)
    assert d.breaks(10.0) == [2.0] and d.breaks(1.0) == []


def test_noise_is_a_pure_seeded_function_of_time():
    n = MeasurementNoise(w_std=0.01, T_std=0.02, seed=4)
    times = np.linspace(0, 30, 3001)
    forward = [n(t) for t in times]
    fresh = MeasurementNoise(w_std=0.01, T_std=0.02, seed=4)
    backward = [fresh(t) for t in times[::-1]][::-1]  # asked in another order
    assert forward == backward
    other = MeasurementNoise(w_std=0.01, T_std=0.02, seed=5)
    assert forward != [other(t) for t in times]
    # linear between samples: the midpoint is the mean of its neighbours
    a, b, m = n(1.00), n(1.01), n(1.005)
    assert m[0] == pytest.approx(0.5 * (a[0] + b[0]), abs=1e-15)
    # the sample standard deviation of 30 000 samples is within 3 % of the nominal
    arr = np.array([n(k * 0.01) for k in range(30000)])
    np.testing.assert_allclose(arr.std(axis=0), [0.01, 0.02], rtol=0.03)


def test_actuator_change_scaled():
    act = pc.PiecewiseLinear.from_paper()
    chg = ActuatorChange.scaled(act, time=5.0, scale=0.5)
    assert chg.actuator.slopes == (0.25, 0.35, 0.5, 1.0)
    block = pc.actuator(act, change=chg)
    assert block.output(4.999, [], [1.0])[0] == pytest.approx(1.3)
    assert block.output(5.0, [], [1.0])[0] == pytest.approx(0.65)
    bl = ActuatorChange.scaled(Backlash(0.1), 1.0, 2.0)
    assert bl.actuator.slope == 2.0


@pytest.mark.parametrize(
    "factory, exc, match",
    [
        (lambda: StepDisturbance(time=-1.0), ValueError, "StepDisturbance.time must be >= 0"),
        (lambda: StepDisturbance(magnitude=float("nan")), ValueError, "magnitude must be finite"),
        (lambda: MeasurementNoise(w_std=-0.1), ValueError, "MeasurementNoise.w_std must be >= 0"),
        (lambda: MeasurementNoise(seed=1.5), TypeError, "MeasurementNoise.seed must be an int"),
        (lambda: MeasurementNoise(sample_time=0), ValueError, "sample_time must be > 0"),
        (lambda: ActuatorChange(1.0, "worn"), TypeError, "ActuatorChange.actuator must be a Non"),
        (lambda: ActuatorChange.scaled(DeadZone(-0.1, 0.1), 1.0, 0.5), TypeError,
         "DeadZone cannot be scaled"),
        (lambda: ActuatorChange.scaled(pc.PiecewiseLinear.from_paper(), 1.0, 0.0), ValueError,
         "scale must be > 0"),
    ],
)
def test_fault_bad_input(factory, exc, match):
    with pytest.raises(exc, match=match):
        factory()


def test_change_must_keep_the_kind():
    chg = ActuatorChange(1.0, Backlash(0.1))
    with pytest.raises(ValueError, match="same kind"):
        pc.actuator(pc.PiecewiseLinear.from_paper(), change=chg)


def test_closed_loop_fault_arguments():
    cfg = pc.PaperConfig()
    with pytest.raises(TypeError, match="noise must be a MeasurementNoise"):
        pc.closed_loop(cfg, "nn", noise=0.01)
    with pytest.raises(TypeError, match="actuator_change must be an ActuatorChange"):
        pc.closed_loop(cfg, "nn", actuator_change=0.5)


def test_noise_enters_error_and_compensator():
    cfg = pc.PaperConfig()
    n = MeasurementNoise(w_std=0.1, T_std=0.2, seed=0)
    loop = pc.closed_loop(cfg, "nn", reference=lambda t: 0.0, noise=n)
    x = loop.x0.copy()
    nw, nT = n(0.3)
    y = loop.output(0.3, x, [])
    assert y[2] == pytest.approx(-nw)  # e = w_d - (w + n_w) at rest
    # the compensator's T̃ uses T + n_T: compare with the block fed that measurement
    nn = pc.nn_compensator(cfg.compensator)
    Tdes = cfg.pi.Kp * (-nw)
    expect = nn.dynamics(0.3, x[3:], [-nw, 0.0, Tdes, cfg.filter.gain * Tdes, 0.0 + nT])
    np.testing.assert_allclose(loop.dynamics(0.3, x, [])[3:], expect, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("backend", ["blocks"])
def test_faults_stay_bounded_and_nn_recovers(backend):
    """Each fault, 8 s of the sine: bounded, and nn beats PI alone against the linear loop."""
    cfg = pc.PaperConfig()
    cases = {
        "step": {"disturbance": StepDisturbance(3.0, 0.3)},
        "wear": {"actuator_change": ActuatorChange.scaled(cfg.actuator, 4.0, 0.6)},
    }
    for name, kw in cases.items():
        lin = pc.simulate(cfg, "linear", "sine", 8.0, backend=backend, **kw)
        pwl = pc.metrics(pc.simulate(cfg, "pwl", "sine", 8.0, backend=backend, **kw), lin)
        nn_run = pc.simulate(cfg, "nn", "sine", 8.0, backend=backend, **kw)
        nn = pc.metrics(nn_run, lin)
        assert np.max(np.abs(nn_run.states)) < 1e3, name
        assert nn["rms_deviation"] < 0.1 * pwl["rms_deviation"], name


@pytest.mark.parametrize("sample_time", [0.01, 1e-3, 0.37])
def test_noise_values_are_its_calls_bit_for_bit(sample_time):
    """The sampled loop and the bound check read the noise through ``values`` (one
    array call instead of 20 000 Python calls per run): it must be ``__call__``
    exactly, at sample instants, between them, before 0 and across chunk edges."""
    noise = MeasurementNoise(w_std=0.01, T_std=0.003, seed=5, sample_time=sample_time)
    t = np.concatenate([[-1.0, 0.0], np.linspace(0.0, 2000 * sample_time, 4001),
                        np.random.default_rng(0).uniform(0, 2100 * sample_time, 500)])
    got = noise.values(t)
    want = np.array([noise(s) for s in t]).T
    assert got.shape == (2, t.size) and np.array_equal(got, want)


def test_step_values_and_signal_values_are_the_calls():
    d = StepDisturbance(time=0.5, magnitude=-0.2)
    t = np.array([0.0, 0.4999999, 0.5, 3.0])
    assert np.array_equal(d.values(t), [d(s) for s in t])
    assert np.array_equal(signal_values(d, t), [d(s) for s in t])
    assert np.array_equal(signal_values(lambda s: (s, 2 * s), t), np.array([t, 2 * t]))
