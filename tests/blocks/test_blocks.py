"""Each block factory fed known inputs and compared with a closed form."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.nonlinearity import Backlash


def test_plant_dynamics_closed_form():
    p = pc.PlantParams(M=0.02, B=0.5, friction=pc.Friction(coulomb=0.1, viscous=0.2,
                                                           velocity_scale=0.05))
    sys = pc.plant(p)
    assert sys.input_labels == ["T", "T_d"] and sys.output_labels == ["w"]
    assert sys.state_labels == ["w"]
    w, T, Td = 0.3, 1.0, 0.05
    Tf = 0.1 * np.tanh(w / 0.05) + 0.2 * w
    assert sys.dynamics(0, [w], [T, Td])[0] == pytest.approx((T - 0.5 * w - Tf - Td) / 0.02)
    assert sys.output(0, [w], [T, Td])[0] == w


def test_plant_step_response_matches_first_order():
    # frictionless plant: w(t) = (T/B)(1 - exp(-B t / M)) for a step T
    sys = pc.plant()
    t = np.linspace(0, 0.1, 201)
    resp = ct.input_output_response(sys, t, [np.ones_like(t), np.zeros_like(t)], 0,
                                    solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-12})
    expect = (1 / 0.951) * (1 - np.exp(-0.951 * t / 0.015))
    np.testing.assert_allclose(resp.outputs["w"], expect, atol=1e-8)


def test_pi_controller():
    sys = pc.pi_controller(pc.PIParams(Kp=0.3, Ki=1.1))
    assert sys.input_labels == ["e"] and sys.output_labels == ["T_des"]
    assert sys.output(0, [2.0], [0.5])[0] == pytest.approx(0.3 * 0.5 + 1.1 * 2.0)
    assert sys.dynamics(0, [2.0], [0.5])[0] == 0.5  # xi integrates e


def test_pi_controller_feedforward_and_robust_term():
    plant = pc.PlantParams(M=0.015, B=0.951)
    sys = pc.pi_controller(pc.PIParams(feedforward=True, robust_gain=0.2, delta=0.0), plant)
    assert sys.input_labels == ["e", "w_d", "dw_d"]
    e, wd, dwd, xi = -0.1, 0.5, 2.0, 1.0
    # Eq. (10) with f̂ = M ẇ_d + B w_d (Eq. 9) and v1 = -(f_M + τ_M) sgn(e) (Eq. 11)
    expect = 0.3 * e + 1.1 * xi + 0.015 * dwd + 0.951 * wd - 0.2
    assert sys.output(0, [xi], [e, wd, dwd])[0] == pytest.approx(expect)
    with pytest.raises(ValueError, match="plant_model is required"):
        pc.pi_controller(pc.PIParams(feedforward=True))


@pytest.mark.parametrize("pole, gain", [(100.0, 1.0), (100.0, 100.0), (20.0, 3.0)])
def test_derivative_filter_frequency_response(pole, gain):
    sys = pc.derivative_filter(pc.FilterParams(pole=pole, gain=gain))
    lin = ct.linearize(sys, [0.0], [0.0])
    omega = np.array([0.1, 1.0, 10.0, 100.0, 1000.0])
    got = np.array([complex(lin(1j * w)) for w in omega])
    expect = gain * 1j * omega / (1j * omega + pole)
    np.testing.assert_allclose(got, expect, rtol=1e-6)


def test_derivative_filter_unit_slope_on_ramp():
    # gain = pole: the output settles to d/dt of a ramp (slope 2) within a few 1/pole
    sys = pc.derivative_filter(pc.FilterParams(pole=100.0, gain=100.0))
    t = np.linspace(0, 0.2, 401)
    resp = ct.input_output_response(sys, t, 2.0 * t, 0,
                                    solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-14})
    np.testing.assert_allclose(resp.outputs[t > 0.1], 2.0, atol=1e-4)  # exp(-10) ~ 5e-5


def test_actuator_blocks():
    p = pc.PiecewiseLinear.from_paper()
    sys = pc.actuator(p)
    assert sys.input_labels == ["u"] and sys.output_labels == ["T"] and sys.nstates == 0
    for u in (-1.0, -0.3, 0.5, 1.0):
        assert sys.output(0, [], [u])[0] == pytest.approx(p(u))
    ideal = pc.actuator(None)
    assert ideal.output(0, [], [0.77])[0] == 0.77
    inv = pc.inverse_actuator(p)
    assert inv.input_labels == ["T_des"] and inv.output_labels == ["u"]
    assert inv.output(0, [], [1.3])[0] == pytest.approx(1.0)


def test_backlash_block_state():
    sys = pc.actuator(Backlash(0.2, initial_output=0.05))
    assert sys.state_labels == ["m"] and list(sys.x0) == [0.05]
    # band at u = 0.5 is [0.4, 0.6]: memory 0.05 is pushed up to 0.4
    assert sys.output(0, [0.05], [0.5])[0] == pytest.approx(0.4)
    assert sys.dynamics(0, [0.05], [0.5])[0] == pytest.approx((0.4 - 0.05) / 1e-3)
    inv = pc.inverse_actuator(Backlash(0.2, slope=2.0), filter=pc.FilterParams(pole=100.0))
    assert inv.input_labels == ["T_des", "dT_des"]
    # rising demand: contact on the upper side of the play, u = T/m + width/2
    assert inv.output(0, [], [0.5, 1.0])[0] == pytest.approx(0.25 + 0.1)
    assert inv.output(0, [], [0.5, -1.0])[0] == pytest.approx(0.25 - 0.1)


def test_signal_source():
    src = pc.signal_source(lambda t: [np.sin(t), np.cos(t)], ["w_d", "dw_d"], "ref")
    assert src.ninputs == 0 and src.output_labels == ["w_d", "dw_d"]
    np.testing.assert_allclose(src.output(1.0, [], []), [np.sin(1.0), np.cos(1.0)])


@pytest.mark.parametrize(
    "factory, arg, match",
    [
        (pc.plant, pc.PIParams(), "params must be a PlantParams"),
        (pc.pi_controller, pc.PlantParams(), "params must be a PIParams"),
        (pc.derivative_filter, 100.0, "params must be a FilterParams"),
        (pc.actuator, lambda u: u, "nonlinearity must be a Nonlinearity or None"),
        (pc.inverse_actuator, None, "model must be a Nonlinearity"),
        (pc.nn_compensator, pc.PIParams(), "params must be a CompensatorParams"),
    ],
)
def test_factory_type_errors(factory, arg, match):
    with pytest.raises(TypeError, match=match):
        factory(arg)


def test_hand_built_loop_with_initial_state_equals_closed_loop():
    """A user's own control.interconnect of the factories (blocks in another order,
    the reference a block inside), simulated by python-control from
    X0 = pwlcomp.initial_state(sys), is closed_loop + simulate(backend="blocks");
    python-control's default X0 = 0 silently zeroes the NN's random weights."""
    cfg = pc.PaperConfig()
    error = ct.summing_junction(inputs=["w_d", "-w"], output="e", name="error")
    mine = ct.interconnect(
        [pc.nn_compensator(cfg.compensator), pc.plant(cfg.plant), pc.pi_controller(cfg.pi),
         error, pc.signal_source(pc.Sine(), ["w_d", "dw_d"], "reference"),
         pc.derivative_filter(cfg.filter), pc.actuator(cfg.actuator)],
        inputs=[], outlist=["w", "T", "u"], outputs=["w", "T", "u"],
        ignore_inputs=["T_d"], ignore_outputs=["dw_d"])
    ref = pc.simulate(cfg, "nn", "sine", 3.0, backend="blocks")
    kwargs = {"solve_ivp_method": "LSODA",
              "solve_ivp_kwargs": {"rtol": 1e-6, "atol": 1e-8, "max_step": 0.05}}
    x0 = pc.initial_state(mine)
    resp = ct.input_output_response(mine, ref.time, 0, X0=x0, **kwargs)
    for name in ("w", "T", "u"):  # measured: 9e-10
        assert np.max(np.abs(resp.outputs[name] - ref.outputs[name])) <= 1e-6, name
    for label in ref.state_labels:  # nn_V[i,j] included: the same weights, by name
        mine_x = resp.states[resp.state_labels.index(label)]
        assert np.max(np.abs(mine_x - ref.states[ref.state_labels.index(label)])) <= 1e-6
    zeros = ct.input_output_response(mine, ref.time, 0, **kwargs)  # python-control's X0 = 0
    assert np.max(np.abs(zeros.outputs["w"] - ref.outputs["w"])) > 1e-4
    assert np.count_nonzero(x0) == 6 * cfg.compensator.hidden  # V ~ U[-1, 1], the rest 0
