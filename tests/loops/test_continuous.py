"""Closed loops: wiring per mode, external inputs, bad arguments."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import pwlcomp as pc


@pytest.mark.parametrize("mode, nstates", [("linear", 2), ("pwl", 2), ("inverse", 2), ("nn", 61)])
def test_modes_build(mode, nstates):
    loop = pc.closed_loop(pc.PaperConfig(), mode)
    assert loop.input_labels == ["w_d"]
    assert loop.output_labels == list(pc.LOOP_OUTPUTS)
    assert loop.nstates == nstates == len(loop.x0)


def test_reference_inside_has_no_input():
    loop = pc.closed_loop(pc.PaperConfig(), "nn", reference="square")
    assert loop.ninputs == 0
    # the output w_d is the square wave itself, sharp at t = 5 s
    y_before = loop.output(5.0 - 1e-9, loop.x0, [])
    y_after = loop.output(5.0, loop.x0, [])
    assert y_before[1] == 1.0 and y_after[1] == -1.0


def test_feedforward_adds_dw_d_input():
    cfg = pc.PaperConfig(pi=pc.PIParams(feedforward=True))
    assert pc.closed_loop(cfg, "pwl").input_labels == ["w_d", "dw_d"]


def test_linear_loop_is_the_lti_pi_loop():
    """Mode 'linear' linearised at the origin equals C G / (1 + C G)."""
    cfg = pc.PaperConfig()
    M, B, Kp, Ki = cfg.plant.M, cfg.plant.B, cfg.pi.Kp, cfg.pi.Ki
    lin = ct.linearize(pc.closed_loop(cfg, "linear"), np.zeros(2), [0.0])
    H = ct.tf([Kp, Ki], [M, B + Kp, Ki])  # w / w_d
    for w in (0.01, 0.5, 3.0, 40.0):
        assert complex(lin[0, 0](1j * w)) == pytest.approx(complex(H(1j * w)), rel=1e-6)


@pytest.mark.parametrize("mode, slope", [("pwl", 0.7), ("pwl", 1.0), ("inverse", 1.0)])
def test_pwl_loop_gain_near_origin(mode, slope):
    """Linearising at a small positive/negative input picks the segment's slope."""
    cfg = pc.PaperConfig()
    M, B, Kp, Ki = cfg.plant.M, cfg.plant.B, cfg.pi.Kp, cfg.pi.Ki
    loop = pc.closed_loop(cfg, mode)
    # an operating point inside one segment: T_des = Ki xi = +-0.1 in steady state
    sign = 1.0 if slope == 1.0 else -1.0
    xi = sign * 0.1 / Ki
    w = cfg.actuator(sign * 0.1) / B if mode == "pwl" else sign * 0.1 / B
    lin = ct.linearize(loop, [w, xi], [w])
    m = slope
    H = ct.tf([Kp * m, Ki * m], [M, B + Kp * m, Ki * m])
    assert complex(lin[0, 0](1j * 1.0)) == pytest.approx(complex(H(1j * 1.0)), rel=1e-5)


def test_unknown_mode():
    with pytest.raises(ValueError, match="unknown mode 'fuzzy'; use one of linear, pwl"):
        pc.closed_loop(pc.PaperConfig(), "fuzzy")


def test_unknown_reference():
    with pytest.raises(ValueError, match="unknown reference 'cosine'"):
        pc.closed_loop(pc.PaperConfig(), "pwl", reference="cosine")


def test_bad_config_and_disturbance():
    with pytest.raises(TypeError, match="config must be a PaperConfig"):
        pc.closed_loop({"plant": None}, "pwl")
    with pytest.raises(TypeError, match="disturbance must be callable"):
        pc.closed_loop(pc.PaperConfig(), "pwl", disturbance=0.1)


def test_disturbance_block_enters_plant():
    loop = pc.closed_loop(pc.PaperConfig(), "linear", disturbance=lambda t: 0.5)
    dx = loop.dynamics(0.0, np.zeros(2), [0.0])
    assert dx[0] == pytest.approx(-0.5 / 0.015)  # M dw/dt = -T_d at rest


def test_connection_table_names_every_signal(capsys):
    pc.closed_loop(pc.PaperConfig(), "nn", reference="sine").connection_table(show_names=True)
    table = capsys.readouterr().out
    for sig in ("w_d", "e", "T_des", "dT_des", "u", "T", "w"):
        assert f"\n{sig} " in table
