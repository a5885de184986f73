"""Closed-form describing functions against numbers obtained another way.

The independent reference for every closed form is a numerical Fourier
integral of the map itself (evaluated by pwlcomp's ``pwl_map`` kernel, or by
the exact play operator) on ``NQ = 2**16`` equally spaced angles. That rule
is exact for trigonometric polynomials; the outputs here are continuous with
kinks (a jump of the derivative), where its error is ``O(h²)`` per kink,
``h = 2π/NQ``. Measured worst differences over the cases below: 4e-10
(static N1), 7e-10 (mean), 1.2e-9 (backlash) at ``2**16``; 1.6e-11, 1.9e-11,
7.6e-11 at ``2**18``; 1.5e-12, 1.7e-12, 4.8e-12 at ``2**20`` — the h² law,
so the difference is the quadrature's, not the closed forms'. The tolerance
``TOL = 1e-8`` (absolute, on gains of order 1) is the issue's.
python-control's own nonlinearities are the second reference where they
coincide (symmetric saturation, friction backlash).
"""

from __future__ import annotations

import cmath
import math

import control as ct
import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.nonlinearity.descfcn import (
    backlash_describing_function,
    incremental_dc_gain,
    pwl_biased_describing_function,
    pwl_describing_function,
    pwl_mean_output,
    zero_mean_bias,
)
from pwlcomp.nonlinearity.describing import (
    actuator_describing_function,
    actuator_mean_output,
    actuator_zero_mean_bias,
    biased_describing_function,
)
from pwlcomp.nonlinearity.kernels import (
    STATIC_MAP,
    ActuatorKernel,
    as_arrays,
    backlash_output,
    pwl_map,
)

NQ = 2**16
TH = 2.0 * np.pi * np.arange(NQ) / NQ
SIN, COS = np.sin(TH), np.cos(TH)
TOL = 1e-8

MAPS = {
    "paper": pc.PiecewiseLinear.from_paper(),
    "six_segments": pc.PiecewiseLinear((-1.0, -0.4, -0.1, 0.3, 0.9),
                                       (0.4, 1.6, 0.6, 1.2, 2.5, 0.8)),
    "linear": pc.PiecewiseLinear((), (1.7,)),
    "dead_zone": pc.DeadZone(-0.15, 0.2, slope_left=1.3, slope_right=0.8),
    "saturation_sym": pc.Saturation(-1.0, 1.0),
    "saturation_asym": pc.Saturation(-0.5, 0.8),
}


def _amplitudes(nl) -> list[float]:
    """Below, at and above every |knot|, plus tiny and huge amplitudes."""
    knots = [abs(c) for c in nl.kernel_arrays()[0] if c != 0.0]
    out = [1e-3, 0.37, 1.0, 5.0, 1e3]
    for c in knots:
        out += [0.5 * c, c * (1 - 1e-12), c, c * (1 + 1e-12), 1.5 * c]
    return sorted(set(out))


def _harmonics(y, A):
    """``mean, b1/A, a1/A`` of samples ``y(θ)`` over one period."""
    return float(y.mean()), float(2 * (y @ SIN) / NQ / A), float(2 * (y @ COS) / NQ / A)


def _numerical(nl, A, bias=0.0):
    k, v, s = nl.kernel_arrays()
    return _harmonics(pwl_map(bias + A * SIN, k, v, s), A)


@pytest.mark.parametrize("name", MAPS)
def test_first_harmonic_gain_matches_numerical_integral(name):
    nl = MAPS[name]
    amps = _amplitudes(nl)
    got = pwl_describing_function(*nl.kernel_arrays(), amps)
    worst = 0.0
    for A, n in zip(amps, got, strict=True):
        _, b1, a1 = _numerical(nl, A)
        assert abs(a1) < TOL  # a static single-valued map has no cosine harmonic
        worst = max(worst, abs(n - b1))
        assert n == pytest.approx(b1, abs=TOL), (name, A)
    assert worst < 2e-9  # measured 4e-10 at worst: the kinks' O(h²) quadrature term


@pytest.mark.parametrize("name", MAPS)
@pytest.mark.parametrize("bias", [-1.3, -0.45, 0.0, 0.1, 0.65, 2.5])
def test_biased_describing_function_and_mean_match_numerical_integral(name, bias):
    nl = MAPS[name]
    kv = nl.kernel_arrays()
    for A in (0.05, 0.3, 0.8, 1.9, 40.0):
        mean, b1, _ = _numerical(nl, A, bias)
        n0, n1 = pwl_biased_describing_function(*kv, A, bias)
        assert n1 == pytest.approx(b1, abs=TOL), (A, bias)
        assert pwl_mean_output(*kv, A, bias) == pytest.approx(mean, abs=TOL * max(1, A))
        if bias != 0.0:
            assert n0 == pytest.approx(mean / bias, abs=TOL * max(1, A) / abs(bias))


@pytest.mark.parametrize("name", MAPS)
def test_n0_at_zero_bias_is_the_derivative_of_the_mean(name):
    kv = MAPS[name].kernel_arrays()
    h = 1e-5  # central difference: error ~ h² · (d³mean/db³) ~ 1e-10 here
    # amplitudes away from every |knot|: where A = |knot| the mean is only C¹ in
    # the bias and a central difference is off by O(sqrt h)
    for A in (0.13, 0.77, 3.1):
        n0, _ = pwl_biased_describing_function(*kv, A, 0.0)
        fd = (pwl_mean_output(*kv, A, h) - pwl_mean_output(*kv, A, -h)) / (2 * h)
        assert n0 == pytest.approx(fd, abs=1e-7)
        assert incremental_dc_gain(*kv, A, 0.0) == n0


def test_n0_is_continuous_at_zero_bias_for_an_odd_map():
    kv = MAPS["saturation_sym"].kernel_arrays()
    n0_zero, _ = pwl_biased_describing_function(*kv, 2.0, 0.0)
    n0_small, _ = pwl_biased_describing_function(*kv, 2.0, 1e-6)
    assert abs(pwl_mean_output(*kv, 2.0, 0.0)) < 1e-15
    assert n0_zero == pytest.approx(n0_small, abs=1e-9)
    assert n0_zero == pytest.approx(1 / 3, abs=1e-12)  # 1/3 of the time inside the limits


def test_paper_map_has_a_dc_offset_of_0_59_at_amplitude_2():
    # the number, confirmed by the numerical integral: 0.590110
    kv = MAPS["paper"].kernel_arrays()
    mean, _, _ = _numerical(MAPS["paper"], 2.0)
    assert pwl_mean_output(*kv, 2.0) == pytest.approx(mean, abs=TOL)
    assert round(mean, 2) == 0.59
    # below the outer knots the map is 0.7 u / 1.0 u: mean = A (1 - 0.7) / π
    assert pwl_mean_output(*kv, 0.5) == pytest.approx(0.5 * 0.3 / math.pi, abs=1e-15)


def test_symmetric_saturation_agrees_with_python_control():
    sat = ct.saturation_nonlinearity(1.0)
    kv = MAPS["saturation_sym"].kernel_arrays()
    for A in (0.5, 1.0, 1.01, 2.0, 7.0, 300.0):
        assert pwl_describing_function(*kv, A) == pytest.approx(
            sat.describing_function(A), abs=1e-14)


def test_asymmetric_saturation_differs_from_python_controls_formula_only_by_its_bias():
    # python-control warns that it ignores the bias of an asymmetric saturation;
    # its formula is still the first harmonic b1/A, so both agree
    with pytest.warns(UserWarning, match="asymmetric"):
        sat = ct.saturation_nonlinearity(0.8, -0.5)
    kv = MAPS["saturation_asym"].kernel_arrays()
    for A in (1.0, 2.0, 9.0):
        assert pwl_describing_function(*kv, A) == pytest.approx(
            sat.describing_function(A), abs=1e-14)


def test_zero_mean_bias_cancels_the_offset():
    kv = MAPS["paper"].kernel_arrays()
    for A in (0.3, 2.0, 10.0):
        b = zero_mean_bias(*kv, A)
        assert abs(pwl_mean_output(*kv, A, b)) < 1e-12
        assert b < 0  # the right side is steeper: the bias moves left
    # with a finite DC gain G(0) the balance is b + G(0) mean = 0
    b = zero_mean_bias(*kv, 2.0, dc_gain=3.0)
    assert b + 3.0 * pwl_mean_output(*kv, 2.0, b) == pytest.approx(0.0, abs=1e-12)


def test_zero_mean_bias_on_a_flat_stretch_is_its_middle():
    # dead zone [-0.15, 0.2], A = 0.05: zero output for b in [-0.1, 0.15]
    kv = MAPS["dead_zone"].kernel_arrays()
    assert zero_mean_bias(*kv, 0.05) == pytest.approx(0.025, abs=1e-12)


# ---------------------------------------------------------------- backlash
def _play_steady_state(h, m, A):
    """The exact play operator's periodic output for u = A sin θ (after a warm-up).

    Rising from θ = -π/2 the output holds m(-A + h) until u - h reaches it;
    falling from θ = π/2 it holds m(A - h) until u + h reaches it.
    """
    u = A * SIN
    rising = (TH < 0.5 * np.pi) | (TH >= 1.5 * np.pi)
    return np.where(rising, np.maximum(m * (-A + h), m * (u - h)),
                    np.minimum(m * (A - h), m * (u + h)))


def test_play_branches_are_what_the_sequential_play_operator_produces():
    h, m, A = 0.3, 1.4, 1.1
    y, out = 0.0, []
    u = A * SIN[::64]
    for _ in range(2):  # first period: warm-up
        out = []
        for x in u:
            y = backlash_output(y, x, h, m)
            out.append(y)
    np.testing.assert_allclose(out, _play_steady_state(h, m, A)[::64], atol=1e-15)


@pytest.mark.parametrize("h, m", [(0.5, 1.0), (0.1, 2.5), (1.3, 0.4)])
def test_backlash_closed_form_matches_numerical_integral(h, m):
    amps = [h * (1 + 1e-9), 1.01 * h, 1.5 * h, 2 * h, 3.7 * h, 50 * h]
    got = backlash_describing_function(h, m, amps)
    for A, n in zip(amps, got, strict=True):
        _, b1, a1 = _harmonics(_play_steady_state(h, m, A), A)
        assert n.real == pytest.approx(b1, abs=TOL)
        assert n.imag == pytest.approx(a1, abs=TOL)
    # no contact: the output stands still, no first harmonic
    assert backlash_describing_function(h, m, [0.5 * h, h]).tolist() == [0j, 0j]


def test_backlash_agrees_with_python_controls_friction_backlash():
    # python-control's b is the TOTAL play (its doc: "backlash of +/- 1" for b = 2)
    b = 0.8
    F = ct.friction_backlash_nonlinearity(b)
    for A in (0.41, 0.5, 1.0, 3.0, 40.0):
        assert backlash_describing_function(b / 2, 1.0, A) == pytest.approx(
            complex(F.describing_function(A)), abs=1e-14)
    # and its numerical integral over its own (memoryful) play operator. One
    # amplitude per call: python-control warms a memoryful F up only once, at
    # the smallest amplitude of the array, so for the next amplitudes the first
    # quarter period is a transient (error 0.014 at A = 1 after A = 0.5)
    # (a scalar A comes back as a 1-element array on python-control's numerical path)
    for A in (0.5, 1.0, 3.0):
        numeric = ct.describing_function(F, A, num_points=4000, try_method=False)
        # 4000-point rule on a continuous, kinked output: O(h²) ~ 1e-6
        assert numeric.item() == pytest.approx(backlash_describing_function(b / 2, 1, A),
                                                 abs=1e-5)


def test_backlash_slope_scales_the_describing_function():
    assert backlash_describing_function(0.2, 3.0, 1.0) == pytest.approx(
        3.0 * backlash_describing_function(0.2, 1.0, 1.0), abs=1e-15)
    assert backlash_describing_function(0.0, 2.0, 1.0) == pytest.approx(2.0 + 0j)


# ------------------------------- python-control's interface on every actuator
PLAYS = {
    "backlash": pc.Backlash(1.0),
    "backlash_steep": pc.Backlash(0.4, slope=2.5, initial_output=0.3),
}
ACTUATORS = {**MAPS, **PLAYS}


def _numerical_any(act, A, bias=0.0):
    """``mean, b1/A, a1/A`` by the 2**16-angle rule: the map itself, or the exact play."""
    k = act.kernel()
    if k.kind == STATIC_MAP:
        return _harmonics(pwl_map(bias + A * SIN, k.knots, k.values, k.slopes), A)
    h, m = k.params[0], k.params[1]
    if A <= h:  # never in contact after the first touch: the output holds (at the centre)
        return _harmonics(np.full(NQ, m * bias), A)
    u = bias + A * SIN  # the play is shift-equivariant: its band moves with the bias
    rising = (TH < 0.5 * np.pi) | (TH >= 1.5 * np.pi)
    return _harmonics(np.where(rising, np.maximum(m * (bias - A + h), m * (u - h)),
                               np.minimum(m * (bias + A - h), m * (u + h))), A)


def _act_amplitudes(act):
    k = act.kernel()
    if k.kind == STATIC_MAP:
        return _amplitudes(act)
    h = k.params[0]
    return [0.5 * h, h * (1 + 1e-9), 1.01 * h, 1.5 * h, 3.7 * h, 50 * h]


@pytest.mark.parametrize("name", ACTUATORS)
def test_ct_describing_function_is_the_closed_form_within_1e8_of_the_integral(name):
    act = ACTUATORS[name]
    amps = _act_amplitudes(act)
    got = ct.describing_function(act, amps)  # python-control asks act.describing_function
    np.testing.assert_array_equal(got, actuator_describing_function(act, amps))
    np.testing.assert_array_equal(got, act.describing_function(np.asarray(amps)))
    worst = 0.0
    for A, n in zip(amps, got, strict=True):
        _, b1, a1 = _numerical_any(act, A)
        worst = max(worst, abs(n - complex(b1, a1)))
    assert worst < TOL  # measured: 4e-10 (maps), 1.2e-9 (plays) at 2**16 angles


@pytest.mark.parametrize("name", ACTUATORS)
def test_isstatic_is_the_kernel_kind(name):
    act = ACTUATORS[name]
    assert act._isstatic() is (act.kernel().kind == STATIC_MAP) is (act.nstates == 0)


@pytest.mark.parametrize("name", MAPS)
def test_python_controls_numerical_path_calls_a_static_actuator(name):
    # try_method=False: python-control integrates act(u) itself (4000 points,
    # O(h²) ~ 1e-6 on the kinks)
    act = MAPS[name]
    amps = [0.2, 0.7, 2.0]
    numeric = ct.describing_function(act, amps, num_points=4000, try_method=False)
    np.testing.assert_allclose(numeric, act.describing_function(np.asarray(amps)), atol=1e-5)


def test_python_controls_numerical_path_refuses_a_backlash_and_friction_backlash_is_its_play():
    bl = pc.Backlash(1.0, slope=2.0)
    with pytest.raises(TypeError, match=r"Backlash has memory"):
        ct.describing_function(bl, 1.0, try_method=False)
    # python-control's memoryful play (b = total width), times the slope
    F = ct.friction_backlash_nonlinearity(1.0)
    for A in (0.6, 1.0, 2.5):  # one amplitude per call (see the test above)
        numeric = 2.0 * ct.describing_function(F, A, num_points=4000, try_method=False)
        assert numeric.item() == pytest.approx(bl.describing_function(A), abs=1e-5)


@pytest.mark.parametrize("name", ACTUATORS)
@pytest.mark.parametrize("bias", [-1.3, 0.0, 0.65])
def test_mean_output_and_biased_df_of_every_actuator(name, bias):
    act = ACTUATORS[name]
    for A in (0.3, 1.9):
        mean, b1, a1 = _numerical_any(act, A, bias)
        n0, n1 = biased_describing_function(act, bias, A)  # the order
        assert (n0, n1) == act.biased_describing_function(A, bias)  # the method's
        assert complex(n1) == pytest.approx(complex(b1, a1), abs=TOL)
        assert act.mean_output(A, bias) == actuator_mean_output(act, A, bias)
        assert act.mean_output(A, bias) == pytest.approx(mean, abs=TOL * max(1, A))
        if bias != 0.0:
            assert n0 == pytest.approx(mean / bias, abs=TOL / abs(bias))


def test_a_play_is_shift_equivariant():
    bl = PLAYS["backlash_steep"]
    n0, n1 = biased_describing_function(bl, 0.7, 1.0)
    assert n0 == 2.5 and n1 == bl.describing_function(1.0)
    assert bl.mean_output(0.1, 0.7) == pytest.approx(2.5 * 0.7)  # A below the half width
    assert actuator_zero_mean_bias(bl, 1.0) == 0.0


def test_describing_function_response_and_plot_take_pwlcomp_actuators():
    import matplotlib

    matplotlib.use("Agg")
    # python-control's own example loop: H = 8 / (s³ + 2s² + 2s + 1) with a unit
    # saturation; the pwlcomp Saturation must give python-control's intersection
    H = ct.tf([8], [1, 2, 2, 1])
    amps = np.linspace(1, 5, 30)
    omega = np.linspace(0.5, 3, 400)
    ours = ct.describing_function_response(H, MAPS["saturation_sym"], amps, omega)
    ref = ct.describing_function_response(H, ct.saturation_nonlinearity(1.0), amps, omega)
    assert len(ours.intersections) == len(ref.intersections) == 1
    np.testing.assert_allclose(ours.intersections, ref.intersections, rtol=1e-6)
    # by hand: Im H(jw) = 0 at w = sqrt 2 where H = -8/3, so N(A) = 3/8
    a, w = ours.intersections[0]
    assert w == pytest.approx(math.sqrt(2), rel=1e-4)
    assert MAPS["saturation_sym"].describing_function(a).real == pytest.approx(3 / 8, abs=1e-4)
    cplt = ct.describing_function_plot(ours)
    assert len(cplt.lines) == 2
    # and the four-argument form with a backlash, python-control's own plot path
    bl = pc.Backlash(0.2)
    cplt = ct.describing_function_plot(H, bl, 0.1 * (1 + np.logspace(-3, 2, 100)),
                                       np.logspace(-1, 1, 400))
    ref = ct.describing_function_response(H, ct.friction_backlash_nonlinearity(0.2),
                                          0.1 * (1 + np.logspace(-3, 2, 100)),
                                          np.logspace(-1, 1, 400))
    assert len(cplt.lines) == 2 and len(ref.intersections) >= 1


class _ZeroMap(pc.Nonlinearity):
    """A new actuator kind: only a kernel (zero slope everywhere)."""

    def kernel(self):
        return ActuatorKernel(STATIC_MAP, *as_arrays((), (), (0.0,), ()))


class _Ramp(pc.Nonlinearity):
    """A new actuator kind: only a kernel (P = max(u, 0) + 0.5 u)."""

    def kernel(self):
        return ActuatorKernel(STATIC_MAP, *as_arrays((0.0,), (0.0,), (0.5, 1.5), ()))


class _Unknown(_Ramp):
    """A kernel kind without a closed form."""

    def kernel(self):
        return super().kernel()._replace(kind=7)


def test_a_new_actuator_kind_gets_the_interface_from_the_base_class():
    r = _Ramp()
    A = 1.3
    _, b1, _ = _numerical_any(r, A)
    assert r.describing_function(A) == pytest.approx(b1, abs=TOL)  # (0.5 + 1.5) / 2 = 1
    assert r.sector() == (0.5, 1.5)
    assert r.mean_output(A) == pytest.approx(A / math.pi, abs=1e-15)  # 1·A·g0(0)
    # an unknown kind: NotImplementedError, on which python-control integrates
    with pytest.raises(NotImplementedError, match=r"no closed-form describing function "
                                                  r"for kernel kind 7"):
        _Unknown().describing_function(1.0)
    numeric = ct.describing_function(_Unknown(), [A], num_points=4000)
    assert numeric[0] == pytest.approx(r.describing_function(A), abs=1e-5)


def test_actuator_functions_ask_the_kernel():
    assert actuator_describing_function(MAPS["dead_zone"], 0.1) == 0j
    assert actuator_describing_function(pc.Backlash(0.4, slope=2.0), 1.0) == \
        backlash_describing_function(0.2, 2.0, 1.0)
    for f in (actuator_describing_function, actuator_mean_output, actuator_zero_mean_bias):
        with pytest.raises(TypeError, match=r"actuator must be a pwlcomp Nonlinearity "
                                            r"\(an object with kernel\(\)\), got <object"):
            f(object(), 1.0)
    with pytest.raises(TypeError, match=r"actuator must be a pwlcomp Nonlinearity"):
        biased_describing_function(lambda x: x, 0.0, 1.0)


@pytest.mark.parametrize("act, exc, match", [
    (pc.Backlash(0.2), TypeError, r"Backlash has memory: .* lies in no sector"),
    (_ZeroMap(), ValueError, r"identically zero \(slope 0 everywhere\)"),
])
def test_no_sector(act, exc, match):
    with pytest.raises(exc, match=match):
        act.sector()


# ------------------------------------------------------------- bad input
PAPER_KV = MAPS["paper"].kernel_arrays()


@pytest.mark.parametrize("amp, exc, match", [
    (0.0, ValueError, r"amplitude must be > 0, got 0\.0"),
    (-1.0, ValueError, r"amplitude must be > 0, got -1\.0"),
    (math.nan, ValueError, r"amplitude must be finite, got nan"),
    (math.inf, ValueError, r"amplitude must be finite, got inf"),
    ([1.0, 0.0], ValueError, r"amplitude\[1\] must be finite and > 0, got 0\.0"),
    ([[1.0], [math.nan]], ValueError, r"amplitude\[1, 0\] must be finite and > 0, got nan"),
    (True, TypeError, r"amplitude must be a real number or an array of reals, got True"),
    ("2", TypeError, r"amplitude must be a real number or an array of reals, got '2'"),
])
def test_bad_amplitude(amp, exc, match):
    with pytest.raises(exc, match=match):
        pwl_describing_function(*PAPER_KV, amp)
    with pytest.raises(exc, match=match):
        backlash_describing_function(0.1, 1.0, amp)
    with pytest.raises(exc, match=match):
        pwl_biased_describing_function(*PAPER_KV, amp, 0.0)


@pytest.mark.parametrize("bias, match", [
    (math.nan, r"bias must be finite, got nan"),
    (math.inf, r"bias must be finite, got inf"),
    ([0.0, -math.inf], r"bias\[1\] must be finite, got -inf"),
])
def test_bad_bias(bias, match):
    with pytest.raises(ValueError, match=match):
        pwl_biased_describing_function(*PAPER_KV, 1.0, bias)
    with pytest.raises(ValueError, match=match):
        pwl_mean_output(*PAPER_KV, 1.0, bias)


def test_any_finite_bias_is_inside_the_domain():
    # the maps are defined on all of R: a huge bias is just the outer segment
    n0, n1 = pwl_biased_describing_function(*PAPER_KV, 1.0, 1e6)
    assert n1 == pytest.approx(2.0) and n0 == pytest.approx(2.0, rel=1e-5)


@pytest.mark.parametrize("kv, match", [
    (((0.0, -1.0), (0.0, -1.0), (1, 1, 1)), r"knots must be strictly increasing"),
    (((0.0,), (0.0,), (1.0,)), r"slopes must have len\(knots\) \+ 1 = 2"),
    (((0.0,), (), (1.0, 2.0)), r"values must have len\(knots\) = 1"),
    (((0.0, 1.0), (0.0, 5.0), (1.0, 1.0, 1.0)), r"values must make the map continuous"),
    (((math.nan,), (0.0,), (1.0, 1.0)), r"knots\[0\] must be finite, got nan"),
    (("ab", (0.0,), (1.0, 1.0)), r"knots must be a sequence of numbers"),
])
def test_bad_kernel_arrays(kv, match):
    with pytest.raises((TypeError, ValueError), match=match):
        pwl_describing_function(*kv, 1.0)


@pytest.mark.parametrize("h, m, match", [
    (-0.1, 1.0, r"half_width must be >= 0, got -0\.1"),
    (0.1, 0.0, r"slope must be > 0, got 0\.0"),
    (math.nan, 1.0, r"half_width must be finite, got nan"),
])
def test_bad_backlash_parameters(h, m, match):
    with pytest.raises(ValueError, match=match):
        backlash_describing_function(h, m, 1.0)


def test_bad_zero_mean_bias_arguments():
    with pytest.raises(ValueError, match=r"dc_gain must be >= 0, got -1\.0"):
        zero_mean_bias(*PAPER_KV, 1.0, dc_gain=-1.0)
    with pytest.raises(ValueError, match=r"amplitude must be > 0, got 0"):
        zero_mean_bias(*PAPER_KV, 0)
    with pytest.raises(ValueError, match=r"never changes sign"):
        zero_mean_bias((0.0,), (1.0,), (0.0, 1.0), 1.0)  # P >= 1 everywhere


def test_zero_mean_bias_on_a_half_line_of_zeros_is_its_finite_end():
    # P = max(u, 0): every b <= -A balances; the finite end -A is returned
    assert zero_mean_bias((0.0,), (0.0,), (0.0, 1.0), 0.5) == -0.5


# ------------------------------------ bad input through the actuator interface
_ENTRY = {
    "method": lambda act, a, b: act.describing_function(a),
    "ct": lambda act, a, b: ct.describing_function(act, a),
    "mean_output": lambda act, a, b: act.mean_output(a, b),
    "biased_method": lambda act, a, b: act.biased_describing_function(a, b),
    "biased_module": lambda act, a, b: biased_describing_function(act, b, a),
}


@pytest.mark.parametrize("entry", _ENTRY)
@pytest.mark.parametrize("name", ["paper", "dead_zone", "backlash"])
@pytest.mark.parametrize("amp, bias, match", [
    (0.0, 0.0, r"amplitude must be > 0, got 0\.0"),
    (-2.0, 0.0, r"amplitude must be > 0, got -2\.0"),
    (math.nan, 0.0, r"amplitude must be finite, got nan"),
    (math.inf, 0.0, r"amplitude must be finite, got inf"),
    # (python-control hands the method one amplitude at a time: no index there)
    ([1.0, -1.0], 0.0, r"amplitude(\[1\])? must be (finite and )?> 0, got -1\.0"),
])
def test_bad_amplitude_everywhere(entry, name, amp, bias, match):
    if entry in ("method", "ct") and isinstance(amp, float) and math.isnan(amp):
        # the describing function of a NaN amplitude is NaN, as python-control's own
        # nonlinearities give (its describing_function_response refines crossings at a
        # NaN amplitude: issue 20, item 18); test_nan_amplitude_is_nan checks the value
        pytest.skip("a NaN amplitude gives NaN here, by design")
    with pytest.raises(ValueError, match=match):
        _ENTRY[entry](ACTUATORS[name], amp, bias)


@pytest.mark.parametrize("name", ["paper", "dead_zone", "backlash"])
def test_nan_amplitude_is_nan(name):
    act = ACTUATORS[name]
    assert cmath.isnan(act.describing_function(math.nan))
    assert cmath.isnan(complex(ct.describing_function(act, math.nan)))
    got = act.describing_function(np.array([1.0, math.nan]))
    assert cmath.isnan(got[1]) and got[0] == act.describing_function(1.0)


@pytest.mark.parametrize("entry", ["mean_output", "biased_method", "biased_module"])
@pytest.mark.parametrize("name", ["paper", "saturation_asym", "backlash"])
@pytest.mark.parametrize("bias, match", [
    (math.nan, r"bias must be finite, got nan"),
    (-math.inf, r"bias must be finite, got -inf"),
    ([0.0, math.inf], r"bias\[1\] must be finite, got inf"),
])
def test_bad_bias_everywhere(entry, name, bias, match):
    with pytest.raises(ValueError, match=match):
        _ENTRY[entry](ACTUATORS[name], 1.0, bias)


@pytest.mark.parametrize("name", ACTUATORS)
def test_a_bias_beyond_the_knots_is_in_the_domain(name):
    # the documented answer: the outer segments extend linearly (a play moves
    # its band), so a bias of 1e6 sees the outer slope (the play's slope)
    act = ACTUATORS[name]
    k = act.kernel()
    outer = k.slopes[-1] if k.kind == STATIC_MAP else k.params[1]
    n0, n1 = act.biased_describing_function(1.0, 1e6)
    assert n0 == pytest.approx(outer, rel=1e-5, abs=1e-5)  # a flat end: P(b)/b -> 0
    assert complex(n1) == pytest.approx(outer if k.kind == STATIC_MAP
                                        else act.describing_function(1.0), abs=1e-12)
