"""simulate() and metrics(): the core issue's acceptance figures."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

import pwlcomp as pc


def test_outputs_and_grid(paper_run):
    runs = [paper_run(m, "sine") for m in pc.MODES]
    for r in runs:
        assert r.output_labels == list(pc.LOOP_OUTPUTS)
        for name in pc.LOOP_OUTPUTS:
            assert r.outputs[name].shape == (2001,)
        np.testing.assert_array_equal(r.time, runs[0].time)  # one grid for every mode
    nn = paper_run("nn", "sine")
    assert "nn_W[3]" in nn.state_labels and nn.mode == "nn" and nn.reference == "sine"


def test_linear_matches_forced_response(paper_run):
    """Mode 'linear' against control.forced_response of the LTI PI loop.

    forced_response interpolates sin t linearly between samples 0.01 s apart
    (error <= dt²/8 ≈ 1.3e-5 in the input), and simulate's LSODA runs at
    rtol 1e-6: 1e-4 leaves margin on both and is 10x tighter than the issue's 1e-3.
    """
    cfg = pc.PaperConfig()
    M, B, Kp, Ki = cfg.plant.M, cfg.plant.B, cfg.pi.Kp, cfg.pi.Ki
    H = ct.tf([Kp, Ki], [M, B + Kp, Ki])
    r = paper_run("linear", "sine")
    lti = ct.forced_response(H, r.time, np.sin(r.time))
    assert np.max(np.abs(r.outputs["w"] - lti.outputs)) < 1e-4


@pytest.mark.parametrize("reference", ["sine", "square"])
def test_paper_claim_nn_restores_linear_loop(paper_run, reference):
    lin = paper_run("linear", reference)
    pwl = pc.metrics(paper_run("pwl", reference), lin)
    nn = pc.metrics(paper_run("nn", reference), lin)
    inv = pc.metrics(paper_run("inverse", reference), lin)
    assert pwl["rms_deviation"] > 0.05  # the nonlinearity visibly degrades tracking
    assert nn["rms_deviation"] <= 0.05 * pwl["rms_deviation"]
    assert inv["rms_deviation"] <= 0.01 * pwl["rms_deviation"]


def test_weights_learn(paper_run):
    nn = paper_run("nn", "square")
    W_end = np.array([nn.states[f"nn_W[{k}]"][-1] for k in range(9)])
    assert np.all(W_end != 0.0) and np.linalg.norm(W_end) > 1e-3
    V0 = pc.nn_initial_state(pc.CompensatorParams())[1:49]
    V_end = np.array([nn.states[f"nn_V[{i},{j}]"][-1] for i in range(6) for j in range(8)])
    assert np.max(np.abs(V_end - V0)) > 1e-4


def test_other_plant_more_segments():
    """Nothing assumes four segments: six segments on a heavier, less damped plant."""
    act = pc.PiecewiseLinear((-1.0, -0.4, -0.1, 0.3, 0.9), (0.4, 1.6, 0.6, 1.2, 2.5, 0.8))
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=act,
                              plant=pc.PlantParams(M=0.05, B=0.4))
    for ref in ("sine", "square"):
        lin = pc.simulate(cfg, "linear", ref, 20.0)
        pwl = pc.metrics(pc.simulate(cfg, "pwl", ref, 20.0), lin)["rms_deviation"]
        nn = pc.metrics(pc.simulate(cfg, "nn", ref, 20.0), lin)["rms_deviation"]
        assert nn <= 0.10 * pwl, (ref, nn, pwl)


def _fake_response(t, e, w=None, T=None):
    w = np.zeros_like(t) if w is None else w
    T = np.zeros_like(t) if T is None else T
    outputs = np.vstack([w, e + w, e, T, T, T])
    return ct.TimeResponseData(t, outputs, None, None, output_labels=list(pc.LOOP_OUTPUTS),
                               issiso=False)


def test_metrics_closed_form():
    t = np.linspace(0, 1, 10001)
    e = np.sin(2 * np.pi * t)
    m = pc.metrics(_fake_response(t, e))
    assert m == {"rms_error": pytest.approx(1 / np.sqrt(2), abs=1e-4),
                 "max_error": pytest.approx(1.0, abs=1e-6)}
    base = _fake_response(t, e)
    # the same reference w_d = e + w (metrics refuses a baseline that followed another)
    other = _fake_response(t, e - 0.5, w=0.5 * np.ones_like(t), T=-0.2 * np.ones_like(t))
    d = pc.metrics(other, base)
    assert d["rms_deviation"] == pytest.approx(0.5) and d["max_deviation"] == pytest.approx(0.5)
    assert d["rms_actuator_deviation"] == pytest.approx(0.2)
    half = pc.metrics(_fake_response(t, np.where(t >= 0.5, 2.0, 0.0)), t_min=0.5)
    assert half["rms_error"] == pytest.approx(2.0)


def test_metrics_errors():
    t = np.linspace(0, 1, 11)
    r = _fake_response(t, np.zeros_like(t))
    with pytest.raises(ValueError, match="same time grid"):
        pc.metrics(r, _fake_response(np.linspace(0, 2, 11), np.zeros(11)))
    with pytest.raises(ValueError, match="t_min = 5.0 leaves no sample"):
        pc.metrics(r, t_min=5.0)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"duration": 0.0}, ValueError, "duration must be > 0, got 0.0"),
        ({"duration": -1.0}, ValueError, "duration must be > 0"),
        ({"duration": float("nan")}, ValueError, "duration must be finite"),
        ({"duration": "10"}, TypeError, "duration must be a real number"),
        ({"mode": "ideal"}, ValueError, "unknown mode 'ideal'"),
        ({"reference": "triangle"}, ValueError, "unknown reference 'triangle'"),
        ({"reference": 3.0}, TypeError, "reference must be 'sine', 'square' or callable"),
        ({"rtol": 0.0}, ValueError, "rtol must be > 0"),
        ({"atol": -1.0}, ValueError, "atol must be > 0"),
        ({"dt": 0.0}, ValueError, "dt must be > 0"),
        ({"dt": 50.0}, ValueError, "dt must be <= duration"),
        ({"backend": "gpu"}, ValueError, "unknown backend 'gpu'"),
        ({"method": 45}, TypeError, "method must be a solve_ivp method name"),
        ({"config": "paper"}, TypeError, "config must be a PaperConfig"),
        ({"reference": lambda t: float("nan")}, ValueError, r"reference\(0.0\) must be finite"),
        ({"reference": lambda t: "x"}, TypeError, r"reference\(0.0\) must return a real number"),
        ({"spam": 1}, TypeError, "unexpected keyword argument 'spam'"),
    ],
)
def test_simulate_bad_input(kwargs, exc, match):
    args = {"mode": "linear", "reference": "sine", "duration": 1.0}
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        pc.simulate(**args)


def test_callable_reference():
    r = pc.simulate(mode="linear", reference=lambda t: 0.5, duration=2.0)
    np.testing.assert_allclose(r.outputs["w_d"], 0.5)
    # a step of 0.5 through the LTI loop: w(2) from the closed form via forced_response
    cfg = pc.PaperConfig()
    H = ct.tf([cfg.pi.Kp, cfg.pi.Ki], [cfg.plant.M, cfg.plant.B + cfg.pi.Kp, cfg.pi.Ki])
    lti = ct.forced_response(H, r.time, 0.5 * np.ones_like(r.time))
    assert np.max(np.abs(r.outputs["w"] - lti.outputs)) < 1e-4


def test_solver_failure_raises_simulation_error():
    def ref(t):
        if t > 0.5:
            raise ValueError("sensor lost")
        return 0.0
    with pytest.raises(pc.SimulationError, match="mode 'linear' failed"):
        pc.simulate(mode="linear", reference=ref, duration=1.0)


@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "sampled"])
@pytest.mark.parametrize("backend", ["fused", "blocks"])
def test_plot_with_no_arguments(backend, sampled, tmp_path):
    """The README's resp.plot(): python-control plots the outputs (the loop has no
    input: w_d is made inside it), one row each, with the run's data."""
    cfg = pc.PaperConfig(sampling=pc.SamplingParams(1e-3) if sampled else None)
    resp = pc.simulate(cfg, "nn", "square", 0.5, backend=backend)
    assert resp.plot_inputs is False and resp.ninputs == 0
    cplt = resp.plot()
    axes = cplt.axes.ravel()
    assert len(axes) == len(pc.LOOP_OUTPUTS) == 6
    for ax, name in zip(axes, pc.LOOP_OUTPUTS, strict=True):
        (line,) = ax.get_lines()
        assert ax.get_ylabel() == name
        np.testing.assert_array_equal(line.get_ydata(), resp.outputs[name])
    cplt.figure.savefig(tmp_path / "plot.png")
    assert (tmp_path / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.pyplot as plt

    plt.close(cplt.figure)
