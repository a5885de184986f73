"""Reliability: the simulator never returns garbage silently, faults stay bounded,
random actuators on random plants are compensated, and the weak spot is caught.

* Failures *during* a run (a Python callable that raises or returns garbage,
  a state that goes non-finite, a solver that gives up, a run that exhausts its
  step budget) are :class:`pwlcomp.SimulationError` naming the mode, the time
  and the cause, on both backends.
* ``linear_bound`` / ``l1_norm`` against closed forms and adaptive quadrature,
  and the bounded-ness check of every run against the runaway of the weak spot.
* Faults (20 s, fused backend): bounded, and the compensator removes at least
  80 % of PI-alone's deviation from the same-fault linear loop.
* 20 seeded random actuators on random plants (the issue's acceptance test).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import control as ct
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import expm

import pwlcomp as pc
from pwlcomp.analysis import bounds as bounds
from pwlcomp.errors import SimulationError, UnboundedRunWarning  # noqa: E402
from pwlcomp.nonlinearity import Nonlinearity
from pwlcomp.nonlinearity.kernels import STATIC_MAP, ActuatorKernel
from pwlcomp.params.toml import load_config
from pwlcomp.reproduction import fault_scenarios
from pwlcomp.signals.faults import MeasurementNoise
from pwlcomp.simulation import guard as solver
from pwlcomp.studies.sweeps import random_configs

BACKENDS = ("fused", "blocks")
USER_LOOP = Path(__file__).resolve().parents[1] / "examples" / "six_segments.toml"


# ---------------------------------------------------------------------------
# failures inside a run: SimulationError with mode, time and cause
# ---------------------------------------------------------------------------
def _late(value):
    """A reference that is 0 until t = 0.5 s, then ``value`` (or raises it)."""
    def ref(t):
        if t <= 0.5:
            return 0.0
        if isinstance(value, Exception):
            raise value
        return value
    return ref


MID_RUN = [
    ("reference nan", {"reference": _late(math.nan)}, r"reference\(0\.5\d*\) must be finite"),
    ("reference str", {"reference": _late("x")},
     r"reference\(0\.5\d*\) must return a real number, got 'x'"),
    ("reference huge", {"reference": _late(1e15)}, r"reference\(0\.5\d*\) w_d must be within"),
    ("reference ZeroDivisionError", {"reference": _late(ZeroDivisionError("division by zero"))},
     r"reference\(0\.5\d*\) raised ZeroDivisionError: division by zero"),
    ("reference KeyError", {"reference": _late(KeyError("sensor"))},
     r"reference\(0\.5\d*\) raised KeyError: 'sensor'"),
    ("disturbance nan", {"disturbance": _late(math.nan)},
     r"disturbance\(0\.5\d*\) must be finite, got nan"),
    ("disturbance list", {"disturbance": _late([0.1, 0.2])},
     r"disturbance\(0\.5\d*\) must be a real number, got \[0\.1, 0\.2\]"),
    ("disturbance raises", {"disturbance": _late(RuntimeError("load cell"))},
     r"disturbance\(0\.5\d*\) raised RuntimeError: load cell"),
]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name, kwargs, match", MID_RUN, ids=[c[0] for c in MID_RUN])
def test_callable_failing_mid_run(backend, name, kwargs, match):
    args = {"mode": "pwl", "reference": "sine", "duration": 1.0, "backend": backend}
    args.update(kwargs)
    with pytest.raises(SimulationError, match=match) as info:
        pc.simulate(**args)
    err = info.value
    assert err.mode == "pwl"
    # the time is that of the first bad evaluation: after 0.5 s, before the next grid
    # step the solver could have taken (max_step 0.05 s)
    assert 0.5 < err.t <= 0.55
    assert str(err).startswith(f"simulation of mode 'pwl' failed at t = {err.t:.6g} s: ")


def test_callable_failing_mid_run_in_the_nn_loop():
    """The same through the 61-state compensated loop (fused only: blocks is slow)."""
    with pytest.raises(SimulationError, match=r"mode 'nn' failed at t = 0\.5.*raised") as info:
        pc.simulate(mode="nn", reference=_late(ArithmeticError("overflow")), duration=1.0)
    assert 0.5 < info.value.t <= 0.55


class _Broken(Nonlinearity):
    """A user's actuator whose map is NaN beyond u = 0.5 (not a validated model)."""

    def kernel(self):
        return ActuatorKernel(STATIC_MAP, np.array([0.5]), np.array([0.5]),
                              np.array([1.0, math.nan]), np.zeros(0))


@pytest.mark.parametrize("backend", BACKENDS)
def test_state_going_non_finite(backend):
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=_Broken())
    with pytest.raises(SimulationError, match="non-finite|not finite") as info:
        pc.simulate(cfg, "pwl", "sine", 2.0, backend=backend)
    # T_des = Kp e + Ki ∫e first exceeds 0.5 a little after 1 s for w_d = sin t
    assert 1.0 < info.value.t < 1.3


@pytest.mark.parametrize("backend", BACKENDS)
def test_solver_giving_up(backend):
    cfg = dataclasses.replace(pc.PaperConfig(), pi=pc.PIParams(Kp=1e200))
    with pytest.raises(SimulationError, match="mode 'pwl' failed at t = 0 s"):
        pc.simulate(cfg, "pwl", "sine", 1.0, backend=backend)


@pytest.mark.parametrize(("method", "words"), [("LSODA", "LSODA"),
                                                ("auto", "not finite")])
def test_solver_failure_before_the_first_step_names_the_solver(method, words):
    """fused used to crash on solve_ivp's empty ``y`` (a TypeError about list indices);
    the compiled BDF (method auto) says what it met: Kp e overflows to inf."""
    cfg = dataclasses.replace(pc.PaperConfig(), pi=pc.PIParams(Kp=1e200))
    with pytest.raises(SimulationError, match=words) as info:
        pc.simulate(cfg, "nn", "sine", 1.0, method=method)
    assert "list indices" not in str(info.value)


@pytest.mark.parametrize(("backend", "method"), [("blocks", "auto"), ("fused", "LSODA")])
def test_step_budget(backend, method):
    """An exact sign (delta = 0) makes v2 chatter: without a budget LSODA runs for hours."""
    comp = dataclasses.replace(pc.CompensatorParams(), delta=0.0)
    cfg = dataclasses.replace(pc.PaperConfig(), compensator=comp)
    with pytest.raises(SimulationError, match="gave up after 300 solver steps") as info:
        pc.simulate(cfg, "nn", "square", 2.0, backend=backend, method=method, max_steps=300)
    assert 0 < info.value.t < 2.0
    # the budget belongs to the run: the next one is not affected
    assert pc.simulate(mode="pwl", duration=1.0, backend=backend, method=method).bounded


def test_exact_sign_stops_the_compiled_bdf_at_once():
    """The compiled BDF's Newton cannot converge across the exact sign's jump: it cuts
    the step to nothing within milliseconds of simulated time and says why."""
    comp = dataclasses.replace(pc.CompensatorParams(), delta=0.0)
    cfg = dataclasses.replace(pc.PaperConfig(), compensator=comp)
    with pytest.raises(SimulationError, match=r"step size became too small .*delta = 0"):
        pc.simulate(cfg, "nn", "square", 2.0)


def test_step_budget_of_the_compiled_bdf():
    """The compiled integrator keeps the run's budget too: step 51 of 50 stops it."""
    with pytest.raises(SimulationError, match="gave up after 50 solver steps") as info:
        pc.simulate(mode="nn", reference="square", duration=2.0, max_steps=50)
    assert 0 < info.value.t < 2.0
    assert pc.simulate(mode="nn", duration=1.0).bounded


def test_default_step_budget_is_ample():
    """The paper's nn loop needs ~70 steps per second: 20 000/s leaves a wide margin."""
    assert solver.STEPS_PER_SECOND >= 100 * 70
    resp = pc.simulate(mode="nn", reference="square", duration=2.0, max_steps=1000)
    assert resp.outputs["w"].shape == (201,)


# ---------------------------------------------------------------------------
# the linear bound
# ---------------------------------------------------------------------------
def _l1_by_quadrature(num, den):
    """∫|C e^{At} B| dt by adaptive quadrature on the state-space realisation."""
    ss = ct.ss(ct.tf(list(num), list(den)))
    A, B, C = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C))
    poles = np.linalg.eigvals(A)
    horizon = 40.0 / min(abs(p.real) for p in poles)   # e^-40: nothing left after it
    om = max(abs(p.imag) for p in poles)
    step = horizon if om == 0 else 0.5 * np.pi / om    # quarter periods when it rings
    edges = np.append(np.arange(0.0, horizon, step), horizon)
    lam, V = np.linalg.eig(A)            # e^{At} = V e^{Λt} V⁻¹ (distinct poles here)
    left, right = (C @ V).ravel(), (np.linalg.solve(V, B)).ravel()

    def h(t):
        return abs(float(np.real(np.sum(left * np.exp(lam * t) * right))))

    assert abs(h(0.3) - abs((C @ expm(A * 0.3) @ B).item())) < 1e-9   # the two agree
    return sum(quad(h, a, b, limit=200)[0] for a, b in zip(edges[:-1], edges[1:], strict=True))


@pytest.mark.parametrize("num, den", [
    ((0.3, 1.1), (0.015, 1.251, 1.1)),     # the paper's loop w_d -> w (real poles)
    ((1.0, 0.0), (0.015, 1.251, 1.1)),     # torque -> w: h changes sign once
    ((1.0, 1.0), (1.0, 0.2, 4.0)),         # lightly damped: zeta = 0.05
    ((-2.0, 3.0), (1.0, 1.5, 9.0)),        # complex poles, a zero in the right half
    ((1.0, 2.0), (1.0, 2.0000001, 1.0)),   # nearly a double pole
])
def test_l1_norm_against_quadrature(num, den):
    # quad's error estimate is below 1e-9 here; 1e-6 covers the double-pole branch
    assert bounds.l1_norm(num, den) == pytest.approx(_l1_by_quadrature(num, den), rel=1e-6)


@pytest.mark.parametrize("num, den, want", [
    ((0.0, 1.0), (1.0, 2.0, 1.0), 1.0),          # 1/(s+1)^2 >= 0: the DC gain
    ((2.0, 0.0), (1.0, 3.0, 0.0), 2.0 / 3.0),    # 2/(s+3), after cancelling s
    ((1.0, 1.0), (1.0, 1.0, 0.0), math.inf),     # an integrator
    ((1.0, 0.0), (1.0, 0.0, 4.0), math.inf),     # undamped
    ((1.0, 1.0), (1.0, -1.0, 2.0), math.inf),    # unstable
    ((0.0, 1.0), (1.0, 1.0, 1e-17), 1e17),       # poles -1 and -1e-17 (a slope ~ 1e-16)
])
def test_l1_norm_closed_forms(num, den, want):
    assert bounds.l1_norm(num, den) == pytest.approx(want, rel=1e-12)


def _l1_damped_pair(a2, a1, a0):
    """‖h‖₁ of a0 / (a2 s² + a1 s + a0) with complex poles -α ± jω: h = (a0/(a2 ω))
    e^{-αt} sin ωt and ∫ e^{-αt}|sin ωt| dt = ω/(α² + ω²) coth(πα/(2ω)), so
    ‖h‖₁ = coth(πα/(2ω)) (a2 (α² + ω²) = a0)."""
    alpha = a1 / (2 * a2)
    omega = math.sqrt(a0 / a2 - alpha * alpha)
    x = math.pi * alpha / (2 * omega)
    return 1 / math.tanh(x) if x > 1e-8 else 1 / x  # coth x = 1/x + x/3 - ...


@pytest.mark.parametrize("den", [
    (1.0, 0.04, 1.0004),     # zeta = 0.02
    (1.0, 2e-9, 1.0),        # zeta = 1e-9: 1 - q = 3e-9, exact only with expm1
    (1e300, 1.0, 1.0),       # M = 1e300: q rounds to 1, used to divide by zero
])
def test_l1_norm_nearly_undamped_against_closed_form(den):
    assert bounds.l1_norm((0.0, den[2]), den) == pytest.approx(_l1_damped_pair(*den),
                                                               rel=1e-9)


def test_l1_norm_beyond_the_float_range_is_inf():
    """No finite bound is claimed when the closed form overflows."""
    assert bounds.l1_norm((1e300, 1e300), (1e-300, 1.0, 1e-300)) == math.inf


def test_l1_norm_bad_denominator():
    with pytest.raises(ValueError, match=r"den\[0\] must be > 0, got 0\.0"):
        bounds.l1_norm((1.0, 1.0), (0.0, 1.0, 1.0))


@pytest.mark.parametrize("reference", ["sine", "square"])
def test_linear_loop_never_exceeds_its_bound(paper_run, reference):
    """Young's inequality: |w| <= ‖h‖₁ max|w_d| for the LTI loop, at every t (the
    integration error, ~1e-5, is the only slack)."""
    lin = paper_run("linear", reference)
    bound = bounds.linear_bound(pc.PaperConfig(), 1.0, ideal_only=True)
    assert np.max(np.abs(lin.outputs["w"])) <= bound + 1e-4
    assert lin.w_bound == pytest.approx(bound) and lin.bounded


@pytest.mark.parametrize("mode", pc.MODES)
@pytest.mark.parametrize("reference", ["sine", "square"])
def test_paper_runs_are_bounded(paper_run, mode, reference):
    resp = paper_run(mode, reference)
    assert resp.bounded and resp.max_abs_w <= resp.w_limit


def test_bound_grows_with_the_inputs():
    cfg = pc.PaperConfig()
    base = bounds.linear_bound(cfg, 1.0)
    assert bounds.linear_bound(cfg, 2.0) == pytest.approx(2 * base)
    assert bounds.linear_bound(cfg, 1.0, torque_max=0.3) > base
    # a dead-zone slope of 0 leaves the plant open: 1/B per unit torque
    dz = dataclasses.replace(cfg, actuator=pc.DeadZone(-0.1, 0.1))
    assert bounds.linear_bound(dz, 0.0, torque_max=1.0) >= 1.0 / cfg.plant.B - 1e-12
    no_damping = dataclasses.replace(dz, plant=pc.PlantParams(B=0.0))
    assert bounds.linear_bound(no_damping, 1.0, torque_max=1.0) == math.inf


# ---------------------------------------------------------------------------
# the weak spot: the compensator without v2
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def runaway_config():
    """Tutorial 03's loop without v2 at the paper's K_b = 0.4 (benchmarks/weak_spot_map.py)."""
    cfg = load_config(USER_LOOP)
    return dataclasses.replace(cfg, compensator=dataclasses.replace(cfg.compensator,
                                                                    use_robust=False))


def test_runaway_is_flagged(runaway_config):
    with pytest.warns(UnboundedRunWarning, match=r"mode 'nn': unbounded run: max \|w\| = .*"
                      r"\(use_robust=False, K_b = 0\.4\) is known to run away"):
        resp = pc.simulate(runaway_config, "nn", "sine", 20.0)
    # the observation: far beyond the linear loop, far below the 1e6 stop
    assert not resp.bounded and 30.0 < resp.max_abs_w < 1e4
    assert np.max(np.abs(resp.states)) < 0.5 * solver.DIVERGENCE_LIMIT


def test_runaway_refused_or_ignored(runaway_config):
    with pytest.raises(SimulationError, match="mode 'nn' failed at .* unbounded run"):
        pc.simulate(runaway_config, "nn", "sine", 10.0, on_unbounded="raise")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnboundedRunWarning)
        resp = pc.simulate(runaway_config, "nn", "sine", 10.0, on_unbounded="ignore")
    assert not resp.bounded and resp.max_abs_w > resp.w_limit


def test_runaway_flagged_by_the_blocks_backend_too(runaway_config):
    """8 s is enough to cross 3 x the bound (about 3.9 rad/s against 3.0)."""
    with pytest.warns(UnboundedRunWarning, match="unbounded run"):
        resp = pc.simulate(runaway_config, "nn", "sine", 8.0, backend="blocks")
    assert not resp.bounded


def test_the_full_design_on_the_same_loop_is_bounded():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnboundedRunWarning)
        resp = pc.simulate(load_config(USER_LOOP), "nn", "sine", 20.0)
    assert resp.bounded and resp.max_abs_w <= 1.0 * resp.w_bound


# ---------------------------------------------------------------------------
# faults: bounded, and the compensator still does its job
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("reference", ["sine", "square"])
def test_faults_bounded_and_recovered(reference):
    """Deviation from the linear loop under the same fault, after the fault starts:
    the compensated one is at most 20 % of PI-alone's (the report's criterion)."""
    cfg = pc.PaperConfig()
    for sc in fault_scenarios(cfg, 20.0):
        with warnings.catch_warnings():
            warnings.simplefilter("error", UnboundedRunWarning)
            runs = {m: pc.simulate(cfg, m, reference, 20.0, **sc["kwargs"])
                    for m in ("linear", "pwl", "nn")}
        t = runs["linear"].time
        after = t >= sc["t_fault"]
        dev = {m: np.sqrt(np.mean((runs[m].outputs["w"] - runs["linear"].outputs["w"])[after]
                                  ** 2)) for m in ("pwl", "nn")}
        assert runs["nn"].bounded, sc["fault"]
        assert np.max(np.abs(runs["nn"].states)) < 10.0, sc["fault"]  # weights stay O(1)
        assert dev["pwl"] > 0.01, sc["fault"]  # the fault leaves PI alone visibly off
        assert dev["nn"] <= 0.2 * dev["pwl"], (sc["fault"], dev)


def test_noise_late_first_query_and_bounded_memory():
    """A first sample at a late time used to recurse once per chunk (RecursionError)."""
    n = MeasurementNoise(w_std=1.0, T_std=1.0, seed=3, sample_time=1e-5)
    late = n(50.0)  # sample 5e6, chunk ~4900
    fresh = MeasurementNoise(w_std=1.0, T_std=1.0, seed=3, sample_time=1e-5)
    for s in np.linspace(0.0, 50.0, 200):
        fresh(s)
    assert fresh(50.0) == late and len(fresh._cache) <= 8


# ---------------------------------------------------------------------------
# the acceptance test: 20 seeded random actuators on random plants
# ---------------------------------------------------------------------------
def test_random_actuators_on_random_plants():
    """All bounded; at least 95 % cut the deviation from the linear loop by 80 % or more.

    Bounded: the run finishes, passes simulate's check and max |w_nn - w_linear| <= 1
    (the reference amplitude: monte_carlo's criterion). Both references per loop.
    """
    ratios, failures = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnboundedRunWarning)  # a flagged run fails the test
        for i, cfg in enumerate(random_configs(20)):
            for ref in ("sine", "square"):
                lin = pc.simulate(cfg, "linear", ref, 20.0)
                pwl = pc.metrics(pc.simulate(cfg, "pwl", ref, 20.0), lin)
                run = pc.simulate(cfg, "nn", ref, 20.0)
                nn = pc.metrics(run, lin)
                if not (run.bounded and nn["max_deviation"] <= 1.0):
                    failures.append((i, ref, nn["max_deviation"]))
                ratios.append(nn["rms_deviation"] / pwl["rms_deviation"])
    assert failures == []
    ratios = np.array(ratios)
    assert np.mean(ratios <= 0.2) >= 0.95, np.sort(ratios)[-5:]


# ---------------------------------------------------------------------------
# issue 20, items 1 and 11: a bound is computed, infinite or unknown; never 0
# ---------------------------------------------------------------------------
_UNDAMPED = pc.PaperConfig(plant=pc.PlantParams(B=0.0), pi=pc.PIParams(Kp=0.0))


@pytest.mark.parametrize(("cfg", "want"), [
    # M s² + m Ki: poles ±6.06j, undamped: ‖h‖₁ = inf, and no torque input (inf · 0)
    (_UNDAMPED, math.inf),
    # 100 samples of delay at 19 ms: the sampled loop is unstable (a pole outside |z| = 1)
    (pc.PaperConfig(sampling=pc.SamplingParams(0.019, delay=100)), math.inf),
], ids=["B 0, Kp 0", "Ts 0.019, delay 100"])
def test_linear_bound_is_infinite_not_zero(cfg, want):
    """Both used to be 0: h·1 + g·0 = inf + nan, and max(0, nan) kept the 0."""
    assert bounds.linear_bound(cfg, 1.0) == want
    assert bounds.linear_bound(cfg, 1.0, ideal_only=True) == want


def test_linear_bound_unknown_at_a_tiny_sample_time():
    """Ts = 2e-6: the slow pole (-0.889 rad/s) decays over 30 / (0.889 · 2e-6) = 1.7e7
    samples, beyond the 5e6 computed: the bound is unknown (nan), not 0."""
    cfg = pc.PaperConfig(sampling=pc.SamplingParams(2e-6))
    assert 30.0 / (0.889 * 2e-6) > bounds.MAX_IMPULSE_SAMPLES
    assert math.isnan(bounds.linear_bound(cfg, 1.0, ideal_only=True))
    # a zero input contributes nothing, whatever its norm: with no input the bound is 0
    assert bounds.linear_bound(cfg, 0.0, ideal_only=True) == 0.0
    # 1e-5 s: 3.4e6 samples, computed; the sampled loop is then close to the continuous
    near = bounds.linear_bound(pc.PaperConfig(sampling=pc.SamplingParams(1e-5)), 1.0,
                               ideal_only=True)
    assert near == pytest.approx(bounds.linear_bound(pc.PaperConfig(), 1.0, ideal_only=True),
                                 rel=1e-3)


def test_tiny_sample_time_run_is_unchecked_not_unbounded():
    """`simulate --mode linear` at Ts = 2e-6 warned "more than 3 x 0 rad/s"."""
    cfg = pc.PaperConfig(sampling=pc.SamplingParams(2e-6))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnboundedRunWarning)
        with pytest.warns(pc.UncheckedRunWarning, match=r"mode 'linear': run not checked for "
                          r"bounded-ness: the linear bound is unknown: .* sampling\.Ts = "
                          r"2e-06 s decays over more than 5e\+06 samples"):
            resp = pc.simulate(cfg, "linear", "sine", 0.1)
    assert resp.bounded is None and math.isnan(resp.w_bound) and math.isnan(resp.w_limit)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pc.simulate(cfg, "linear", "sine", 0.1, on_unbounded="ignore").bounded is None


def test_undamped_pi_only_loop_is_not_flagged():
    """B = 0, Kp = 0: no finite bound exists, so none is claimed (it was 0: flagged)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnboundedRunWarning)
        resp = pc.simulate(_UNDAMPED, "pwl", "sine", 2.0)
    assert resp.bounded is True and resp.w_bound == math.inf


def test_sine_above_nyquist_is_bounded_by_its_amplitude():
    """sin(200π t) on the 0.01 s grid is sin(2πk) = 0 (to rounding) at every sample: the
    bound was taken from those values (3 x 6e-14) and the run flagged. The continuous loop
    sees the whole sine, so its bound is the amplitude's: 1 x ‖h‖₁."""
    with pytest.warns(pc.OutputGridWarning):
        resp = pc.simulate(mode="linear", reference=pc.Sine(1.0, 200 * math.pi), duration=1.0)
    assert np.max(np.abs(resp.outputs["w_d"])) < 1e-12
    assert resp.w_bound == pytest.approx(bounds.linear_bound(pc.PaperConfig(), 1.0,
                                                             ideal_only=True))
    assert resp.bounded


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_a_flat_segment_leaves_the_sampled_bound_finite(delay):
    """A dead zone's slope 0 opens the loop: no w_d reaches w, and a torque reaches it
    through the plant alone, whose L1 norm is 1/B (ZOH: b/(1 - a) = 1/B). The loop's
    polynomial (z - a)(z - 1) z^d keeps the PI's pole at 1 there, which read as an infinite
    bound and so never flagged a sampled dead-zone run (the leaderboard's NN without v2 on
    the dead zone at 1 kHz, max |w| 11 rad/s, was 'bounded')."""
    s = pc.SamplingParams(1e-3, delay)
    dz = pc.PaperConfig(actuator=pc.DeadZone(-0.15, 0.2), sampling=s)
    ideal = pc.PaperConfig(sampling=s)
    # slope 0 adds nothing for a reference alone: the bound is the ideal slope's
    assert bounds.linear_bound(dz, 1.0) == bounds.linear_bound(ideal, 1.0, ideal_only=True)
    # a torque alone: at least the open plant's 1/B (rtol: the slope-1 norm's 30-time-
    # constant truncation, 1e-13)
    got = bounds.linear_bound(dz, 0.0, torque_max=1.0)
    assert math.isfinite(got) and got >= 1.0 / dz.plant.B * (1 - 1e-12)
    assert bounds.linear_bound(dz, 0.0, torque_max=1.0, actuators=()) == max(
        1.0 / dz.plant.B, bounds.linear_bound(ideal, 0.0, torque_max=1.0, ideal_only=True))


def test_discrete_l1_norm_is_lfilter_s_impulse_response_summed():
    """The compiled recurrence against scipy.signal.lfilter (a second implementation of
    the same recurrence) on random stable systems of orders 1 to 5: the same sum up to
    rounding (rtol 1e-12: the summation orders differ, the responses are < 1e6 samples)."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(4)
    for order in range(1, 6):
        for _ in range(5):
            poles = rng.uniform(-0.99, 0.99, order)
            den = np.poly(poles)
            num = rng.normal(size=rng.integers(1, order + 2))
            r = np.max(np.abs(poles))
            n = 2 + int(np.ceil(30.0 / -np.log(r)))
            b = np.concatenate((np.zeros(len(den) - len(num)), num))
            impulse = np.zeros(n)
            impulse[0] = 1.0
            want = np.sum(np.abs(lfilter(b, den, impulse)))
            assert bounds.discrete_l1_norm(num, den) == pytest.approx(want, rel=1e-12)
