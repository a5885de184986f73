"""The sampled-data loop: semantics, both backends, the plant step, bad input.

Tolerances. The two backends call the same kernels in the same order, so they
agree to the last bit (asserted to 1e-9, the issue's criterion). The linear
loop is checked against python-control's own ZOH-sampled LTI loop, which does
the same arithmetic in another order: 1e-9 leaves room for rounding only.
The exact plant step is checked against scipy at rtol 1e-12 (1e-10 asserted).
"""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pwlcomp as pc
from pwlcomp._jit import size_type
from pwlcomp.blocks.servo import plant_step, plant_substeps
from pwlcomp.loops.discrete import controller_arrays, controller_step, quantize
from pwlcomp.nonlinearity.kernels import actuator_sample
from pwlcomp.params.sampling import SamplingParams
from pwlcomp.signals.faults import ActuatorChange, MeasurementNoise, StepDisturbance

TOL = 1e-9


def sampled(cfg=None, Ts=1e-3, **kw):
    cfg = pc.PaperConfig() if cfg is None else cfg
    return dataclasses.replace(cfg, sampling=SamplingParams(Ts, **kw))


def both(cfg, mode, ref, duration, **kw):
    f = pc.simulate(cfg, mode, ref, duration, backend="fused", on_unbounded="ignore", **kw)
    b = pc.simulate(cfg, mode, ref, duration, backend="blocks", on_unbounded="ignore", **kw)
    return f, b


# -- both backends ----------------------------------------------------------------
@pytest.mark.parametrize("mode", pc.MODES)
@pytest.mark.parametrize("ref, Ts, duration", [("sine", 1e-3, 1.0), ("square", 5e-3, 5.5)])
def test_backends_agree(mode, ref, Ts, duration):
    f, b = both(sampled(Ts=Ts), mode, ref, duration)
    assert f.time.shape == b.time.shape == (round(duration / Ts) + 1,)
    for name in ("w", "e", "T_des", "u", "T"):
        assert np.max(np.abs(f.outputs[name] - b.outputs[name])) <= TOL, name
    assert f.state_labels == b.state_labels
    assert np.max(np.abs(f.states - b.states)) <= TOL


@pytest.mark.parametrize("case", ["backlash", "friction", "faults", "delay0-quantised",
                                  "delay2-capped"])
def test_backends_agree_beyond_the_paper(case):
    cfg, kw, mode = sampled(), {}, "nn"
    if case == "backlash":
        cfg = dataclasses.replace(cfg, actuator=pc.Backlash(0.1))
    elif case == "friction":
        cfg = dataclasses.replace(cfg, plant=pc.PlantParams(friction=pc.Friction(0.05, 0.1)))
    elif case == "faults":
        kw = dict(disturbance=StepDisturbance(0.3, 0.2),
                  noise=MeasurementNoise(0.01, 0.01, seed=2),
                  actuator_change=ActuatorChange.scaled(cfg.actuator, 0.5, 0.6))
    elif case == "delay0-quantised":
        cfg = sampled(Ts=1e-3, delay=0, w_quantum=1e-3, T_quantum=1e-3)
    else:
        cfg = sampled(Ts=1e-3, delay=2, method="capped")
    f, b = both(cfg, mode, "sine", 0.8, **kw)
    assert np.max(np.abs(f.outputs["w"] - b.outputs["w"])) <= TOL
    assert np.max(np.abs(f.states - b.states)) <= TOL


def test_outputs_follow_the_semantics():
    """delay 1: u_0 acts on [Ts, 2Ts); T is what the plant gets next; e is measured."""
    cfg = sampled(Ts=1e-3, w_quantum=0.01)
    r = pc.simulate(cfg, "pwl", "sine", 0.01)
    T, u, w = r.outputs["T"], r.outputs["u"], r.outputs["w"]
    assert T[0] == 0.0                                     # u = 0 on the first interval
    np.testing.assert_array_equal(T[1:], cfg.actuator(u[:-1]))
    a = math.exp(-cfg.plant.B * 1e-3 / cfg.plant.M)
    np.testing.assert_allclose(w[1:], a * w[:-1] + (1 - a) / cfg.plant.B * T[:-1], rtol=0,
                               atol=1e-15)
    w_m = 0.01 * np.floor(w / 0.01 + 0.5)
    np.testing.assert_array_equal(r.outputs["e"], r.outputs["w_d"] - w_m)


def test_linear_loop_is_python_controls_zoh_loop():
    """The sampled linear loop = ZOH plant (control.sample_system), forward-Euler PI,
    one-sample delay, closed with control.feedback: forced_response on the same w_d."""
    cfg = sampled(Ts=2e-3)
    r = pc.simulate(cfg, "linear", "sine", 10.0)
    Ts, p, pi = 2e-3, cfg.plant, cfg.pi
    P = ct.sample_system(ct.tf([1.0], [p.M, p.B]), Ts, method="zoh")
    C = ct.ss([[1.0]], [[Ts]], [[pi.Ki]], [[pi.Kp]], Ts)       # xi+ = xi + Ts e; Kp e + Ki xi
    delay = ct.tf([1.0], [1.0, 0.0], Ts)
    loop = ct.feedback(P * delay * C, 1)
    ref = ct.forced_response(loop, r.time, r.outputs["w_d"])
    assert np.max(np.abs(ref.outputs - r.outputs["w"])) <= TOL


# -- the plant and actuator over one interval --------------------------------------
@pytest.mark.parametrize("friction", [None, pc.Friction(0.0, 0.2), pc.Friction(0.08, 0.1, 0.02)])
def test_plant_step_against_a_fine_continuous_run(friction):
    p = pc.PlantParams(friction=friction)
    fc, fv, vs = (0.0, 0.0, 1.0) if friction is None else (
        friction.coulomb, friction.viscous, friction.velocity_scale)
    Ts, T, Td = 2e-3, 0.7, 0.1
    n_sub = plant_substeps(Ts, p.M, p.B, fc, fv, vs)
    assert (n_sub == 0) == (fc == 0.0)

    def rhs(t, x):
        return [(T - p.B * x[0] - fc * math.tanh(x[0] / vs) - fv * x[0] - Td) / p.M]

    for w0 in (-0.5, 0.0, 0.003, 1.2):
        want = solve_ivp(rhs, (0, Ts), [w0], rtol=1e-12, atol=1e-14, method="DOP853").y[0, -1]
        got = plant_step(w0, T, Td, p.M, p.B, fc, fv, vs, Ts, n_sub)
        assert got == pytest.approx(want, rel=0, abs=1e-10)


def test_backlash_memory_step_is_exact():
    bl = pc.Backlash(0.2, slope=1.5, time_constant=2e-3)
    k = bl.kernel()
    for m0, u in ((0.0, 0.5), (0.3, -0.4), (0.1, 0.05)):
        T, m1 = actuator_sample(k.kind, m0, u, k.knots, k.values, k.slopes, k.params, 1e-3)
        sol = solve_ivp(lambda t, x, u=u: [bl.rate(x[0], u)], (0, 1e-3), [m0], rtol=1e-12,
                        atol=1e-14, method="DOP853")
        assert m1 == pytest.approx(sol.y[0, -1], abs=1e-12)
        assert T == bl.output(m0, u) == bl.output(m1, u)     # constant over the interval


def test_quantize():
    assert [quantize(v, 0.1) for v in (0.04, 0.05, -0.05, 0.26)] == pytest.approx(
        [0.0, 0.1, 0.0, 0.3])
    assert quantize(0.123456, 0.0) == 0.123456


# -- the design rule -------------------------------------------------------------------
def _ratio(cfg, ref, mode="nn"):
    lin = pc.simulate(cfg, "linear", ref, 20.0)
    pwl = pc.simulate(cfg, "pwl", ref, 20.0)
    run = pc.simulate(cfg, mode, ref, 20.0, on_unbounded="ignore")
    return pc.metrics(run, lin)["rms_deviation"] / pc.metrics(pwl, lin)["rms_deviation"]


@pytest.mark.parametrize("Ts, sine, square", [(1e-3, 0.01, 0.03), (2e-3, 0.03, 0.06)])
def test_designed_paper_loop_meets_the_targets(Ts, sine, square):
    cfg = pc.design_for_sampling(None, Ts)
    assert _ratio(cfg, "sine") <= sine
    assert _ratio(cfg, "square") <= square
    naive = sampled(Ts=Ts)                 # the paper's delta at the same sample time
    assert _ratio(naive, "sine") >= 10 * _ratio(cfg, "sine")


def test_capped_method_keeps_delta_and_meets_the_1ms_targets():
    cfg = pc.design_for_sampling(None, 1e-3, method="capped")
    assert cfg.compensator == pc.PaperConfig().compensator
    assert _ratio(cfg, "sine") <= 0.01 and _ratio(cfg, "square") <= 0.03


@pytest.mark.parametrize("actuator", [
    pc.PiecewiseLinear([-1.0, -0.4, -0.1, 0.3, 0.9], [0.4, 1.6, 0.6, 1.2, 2.5, 0.8]),
    pc.DeadZone(-0.15, 0.2)], ids=["six-segment", "dead zone"])
def test_design_rule_on_other_loops(actuator):
    """Measured 1.4 % (six-segment servo on M = 0.05, B = 0.4) and 1.0 % (dead zone)
    at 1 ms on the sine, against 19.5 % / 14.9 % with the paper's delta."""
    base = dataclasses.replace(pc.PaperConfig(), actuator=actuator)
    if actuator.segment_slopes()[0] == 0.4:
        base = dataclasses.replace(base, plant=pc.PlantParams(M=0.05, B=0.4))
    cfg = pc.design_for_sampling(base, 1e-3)
    designed, naive = _ratio(cfg, "sine"), _ratio(sampled(base), "sine")
    assert designed <= 0.02 and naive >= 5 * designed


def test_critical_gain_is_where_a_root_reaches_the_unit_circle():
    from pwlcomp.compensators.inner_loop import critical_gain

    for d in (0, 1, 2, 3):
        a = critical_gain(d)
        poly = np.r_[1.0, -1.0, np.zeros(d)]
        inside = np.max(np.abs(np.roots(poly + np.r_[np.zeros(d + 1), 0.99 * a])))
        outside = np.max(np.abs(np.roots(poly + np.r_[np.zeros(d + 1), 1.01 * a])))
        assert inside < 1.0 < outside


def test_inner_loop_gain_is_the_issues_figure():
    from pwlcomp.compensators.design import inner_loop_gain

    assert inner_loop_gain(pc.PaperConfig()) == pytest.approx(1.45e4, rel=0.01)


# -- bad input ---------------------------------------------------------------------------
@pytest.mark.parametrize("make, exc, match", [
    (lambda: SamplingParams(0.0), ValueError, r"SamplingParams\.Ts must be > 0, got 0\.0"),
    (lambda: SamplingParams(math.nan), ValueError, r"SamplingParams\.Ts must be finite"),
    (lambda: SamplingParams(1e-3, delay=1.0), TypeError, r"SamplingParams\.delay must be an int"),
    (lambda: SamplingParams(1e-3, delay=-1), ValueError, r"SamplingParams\.delay must be >= 0"),
    (lambda: SamplingParams(1e-3, w_quantum=-1e-3), ValueError, r"w_quantum must be >= 0"),
    (lambda: SamplingParams(1e-3, T_quantum=math.inf), ValueError, r"T_quantum must be finite"),
    (lambda: SamplingParams(1e-3, method="rk4"), ValueError, r"unknown SamplingParams\.method"),
    (lambda: sampled(Ts=0.05), ValueError, r"sampling\.Ts = 0\.05 is too long for the "),
    (lambda: sampled(dataclasses.replace(pc.PaperConfig(), pi=pc.PIParams(feedforward=True))),
     ValueError, r"feedforward"),
    (lambda: pc.simulate(sampled(), "nn", "sine", 0.0005), ValueError,
     r"sampling\.Ts = 0\.001 must be <= duration = 0\.0005"),
    (lambda: pc.simulate(sampled(), "nn", "sine", 0.0105), ValueError,
     r"duration = 0\.0105 is not a whole number of samples of Ts = 0\.001"),
    (lambda: pc.simulate(sampled(), "nn", "sine", 1.0, dt=0.01), ValueError,
     r"dt must be None or sampling\.Ts = 0\.001"),
    (lambda: pc.design_for_sampling(None, -1e-3), ValueError, r"SamplingParams\.Ts must be > 0"),
    (lambda: pc.design_for_sampling(None, 1e-3, delay=0.5), TypeError, r"delay must be an int"),
])
def test_bad_input(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


@pytest.mark.parametrize("mode, change", [
    ("nn", {"compensator": dataclasses.replace(pc.CompensatorParams(), Kb=1e4)}),  # K_b m Ts = 40
    # pwl: the delayed command u is the first state to leave the limits (the delay buffer,
    # which the compiled loop's guard once skipped, stopping one sample later)
    ("pwl", {"pi": pc.PIParams(Kp=1000.0)}),
    ("pwl", {"pi": pc.PIParams(Kp=20.0)}),
])
def test_diverging_sampled_run_is_an_error_on_both_backends(mode, change):
    cfg = dataclasses.replace(sampled(Ts=5e-3 if mode == "pwl" else 2e-3), **change)
    messages = []
    for backend in ("fused", "blocks"):
        with pytest.raises(pc.SimulationError, match="diverged") as info:
            pc.simulate(cfg, mode, "sine", 2.0, backend=backend)
        messages.append(str(info.value))
    assert messages[0] == messages[1]


def test_the_compiled_loop_stops_at_a_non_finite_output(monkeypatch):
    # the public inputs are checked before a run, so inject a NaN reference past them: the
    # compiled loop checks its outputs as it runs (as check_sampled_response does after the
    # blocks' run) and stops at the first bad sample, 0.5 s
    from pwlcomp.simulation.fused import sampled as fused_sampled

    external = fused_sampled._external

    def poisoned(ref, disturbance, noise, t, compiled):
        ext = external(ref, disturbance, noise, t, None)
        ext[t >= 0.5, 0] = math.nan
        return ext

    monkeypatch.setattr(fused_sampled, "compiled_kernel", lambda ref: None)
    monkeypatch.setattr(fused_sampled, "_external", poisoned)
    with pytest.raises(pc.SimulationError, match="non-finite") as info:
        pc.simulate(sampled(), "pwl", "sine", 1.0, backend="fused")
    assert "t = 0.5 s" in str(info.value)


def test_a_run_owns_its_arrays():
    # the compiled loop writes into a workspace it reuses: a response must not see the next run
    first = pc.simulate(sampled(), "nn", "sine", 1.0)
    states, outputs = first.states.copy(), first.outputs.copy()
    pc.simulate(sampled(), "nn", "square", 2.0)
    assert np.array_equal(first.states, states)
    assert np.array_equal(first.outputs, outputs)


@pytest.mark.parametrize("actuator, model", [
    (None, pc.Backlash(0.1)),             # the model's inverse needs dT_des, the actuator not
    (pc.Backlash(0.1), "paper"),          # and the other way round
])
def test_backends_agree_with_an_inverse_model_of_another_kind(actuator, model):
    cfg = sampled() if actuator is None else dataclasses.replace(sampled(), actuator=actuator)
    model = pc.PiecewiseLinear.from_paper() if model == "paper" else model
    f, b = both(cfg, "inverse", "sine", 0.5, inverse_model=model)
    assert f.state_labels == b.state_labels
    assert ("filter_z" in b.state_labels) == model.inverse_needs_rate
    assert np.max(np.abs(f.states - b.states)) <= TOL
    assert np.max(np.abs(f.outputs["u"] - b.outputs["u"])) <= TOL


def _steps():
    """The controller step compiled twice: the hidden size read from ``layout`` (an int,
    as the blocks backend and the C tests run it) and given as a type (as the fused
    loop runs it, with the size compiled in)."""
    from numba import njit

    @njit
    def generic(x, w_d, w, T, cp, layout, gains, ik, iv, isl, ip):
        xn = np.empty_like(x)
        u, T_des = controller_step(x, xn, w_d, w, T, cp, layout, gains, ik, iv, isl, ip,
                                   np.empty(x.shape[0]))
        return u, T_des, xn

    @njit
    def sized(x, w_d, w, T, cp, layout, gains, ik, iv, isl, ip, hidden):
        xn = np.empty_like(x)
        u, T_des = controller_step(x, xn, w_d, w, T, cp, layout, gains, ik, iv, isl, ip,
                                   np.empty(x.shape[0]), hidden)
        return u, T_des, xn

    return generic, sized


@pytest.mark.parametrize("hidden", [3, 8])
@pytest.mark.parametrize("method", ["euler", "capped"])
def test_the_step_compiled_for_its_hidden_size_is_the_generic_step_bit_for_bit(hidden,
                                                                               method):
    """Compiling the size in unrolls the network's loops and must change no operation:
    the same bits at random states and inputs (states of the order of the trained
    weights, inputs where v2 and the cap both act)."""
    generic, sized = _steps()
    cfg = pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), compensator=pc.CompensatorParams(hidden=hidden)), 1e-3,
        method=method)
    cp, layout, gains, inv, x0, _ = controller_arrays(cfg, "nn")
    rng = np.random.default_rng(5)
    for _ in range(200):
        x = x0 + rng.normal(0.0, 0.5, x0.shape)
        w_d, w, T = rng.uniform(-1.5, 1.5, 3)
        a = generic(x, w_d, w, T, cp, layout, gains, *inv)
        b = sized(x, w_d, w, T, cp, layout, gains, *inv, size_type(hidden))
        assert a[0] == b[0] and a[1] == b[1]
        np.testing.assert_array_equal(a[2], b[2])


# -- a run without its states -------------------------------------------------------
@pytest.mark.parametrize("mode", pc.MODES)
@pytest.mark.parametrize("case", ["paper", "faults", "delay2-capped-backlash"])
@pytest.mark.parametrize("pieces", ["of 6", "as the workspace holds", "one"])
def test_a_run_without_states_has_the_same_outputs_bit_for_bit(monkeypatch, mode, case,
                                                                pieces):
    # states=False runs the compiled loop in pieces, each from the state the last one
    # reached: the same arithmetic on the same values as one call, so the outputs are equal
    # to the last bit (array_equal, no tolerance). Pieces of 6 samples: 1001 samples are
    # 166 whole pieces and a short one, so every hand-over and the short end are in the run;
    # a workspace kept of 5 000 values: pieces as long as it holds (the default's rule);
    # the default: this short run is one piece.
    from pwlcomp.simulation.fused import sampled as fused_sampled

    if pieces == "of 6":
        monkeypatch.setattr(fused_sampled, "PIECE", 6)
    elif pieces == "as the workspace holds":
        monkeypatch.setattr(fused_sampled, "WORKSPACE_KEPT", 5000)
    cfg, kw = sampled(), {}
    if case == "faults":
        kw = dict(disturbance=StepDisturbance(0.3, 0.2),
                  noise=MeasurementNoise(0.01, 0.01, seed=2),
                  actuator_change=ActuatorChange.scaled(cfg.actuator, 0.5, 0.6))
    elif case != "paper":
        cfg = dataclasses.replace(sampled(delay=2, method="capped"), actuator=pc.Backlash(0.1))
    whole = pc.simulate(cfg, mode, "square", 1.0, on_unbounded="ignore", **kw)
    parts = pc.simulate(cfg, mode, "square", 1.0, on_unbounded="ignore", states=False, **kw)
    assert np.array_equal(parts.outputs, whole.outputs)
    assert parts.states.shape == (0, 1001) and parts.nstates == 0
    assert (parts.bounded, parts.max_abs_w) == (whole.bounded, whole.max_abs_w)


@pytest.mark.parametrize("backend, sampled_loop", [("blocks", True), ("fused", False),
                                                   ("blocks", False)])
def test_the_other_runners_drop_their_states_too(backend, sampled_loop):
    cfg = sampled() if sampled_loop else pc.PaperConfig()
    duration = 0.05 if backend == "blocks" and sampled_loop else 1.0
    whole = pc.simulate(cfg, "nn", "sine", duration, backend=backend)
    bare = pc.simulate(cfg, "nn", "sine", duration, backend=backend, states=False)
    assert whole.states.shape[0] > 0
    assert np.array_equal(bare.outputs, whole.outputs)  # the same run: the same outputs
    assert bare.states.shape == (0, whole.time.size) and bare.nstates == 0


@pytest.mark.parametrize("mode, change, piece", [
    ("nn", {"compensator": dataclasses.replace(pc.CompensatorParams(), Kb=1e4)}, 5),
    ("pwl", {"pi": pc.PIParams(Kp=1000.0)}, 1),
    ("pwl", {"pi": pc.PIParams(Kp=20.0)}, 7),
])
def test_a_run_without_states_diverges_where_the_whole_run_does(monkeypatch, mode, change,
                                                                piece):
    from pwlcomp.simulation.fused import sampled as fused_sampled

    monkeypatch.setattr(fused_sampled, "PIECE", piece)
    cfg = dataclasses.replace(sampled(Ts=5e-3 if mode == "pwl" else 2e-3), **change)
    messages = []
    for states in (True, False):
        with pytest.raises(pc.SimulationError, match="diverged") as info:
            pc.simulate(cfg, mode, "sine", 2.0, states=states)
        messages.append(str(info.value))
    assert messages[0] == messages[1]


def test_states_must_be_a_bool():
    with pytest.raises(TypeError, match="states"):
        pc.simulate(sampled(), "nn", "sine", 0.1, states="no")
