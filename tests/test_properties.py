"""Property-based tests (hypothesis) on random invertible actuators and friends.

A continuous piecewise-linear map with positive slopes is characterised by
three facts that do not use its implementation: ``P(0) = 0``, it is
continuous, and its derivative on each segment is that segment's slope. The
properties below check those, and the inverse, on maps drawn at random.

Tolerances: the maps are evaluated as ``value[a] + slope * (u - knot)`` in
double precision, so a round trip ``P⁻¹(P(u))`` loses at most a few ulps of the
magnitudes involved times the ratio of the steepest to the flattest slope
(<= 1e4 here): ``1e-9 * (1 + |u| + max|breakpoint|)`` leaves a margin of about
100 over that.

Hypothesis runs derandomized (the same examples on every machine and in CI).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import pwlcomp as pc
from pwlcomp.analysis.bounds import l1_norm
from pwlcomp.nonlinearity import DeadZone
from pwlcomp.nonlinearity.kernels import inverse_map, pwl_map
from pwlcomp.signals.faults import MeasurementNoise

PROFILE = settings(max_examples=150, deadline=None, derandomize=True,
                   suppress_health_check=[HealthCheck.too_slow])


@st.composite
def actuators(draw, min_breaks=0, max_breaks=6, slopes=(0.3, 3.0), span=5.0):
    """A strictly increasing continuous PWL map: sorted breakpoints >= 1e-3 apart."""
    k = draw(st.integers(min_breaks, max_breaks))
    pts = draw(st.lists(st.floats(-span, span, allow_nan=False), min_size=k, max_size=k,
                        unique=True))
    pts = sorted(pts)
    assume(all(b - a >= 1e-3 for a, b in zip(pts, pts[1:], strict=False)))
    lo, hi = slopes
    m = draw(st.lists(st.floats(lo, hi, allow_nan=False), min_size=k + 1, max_size=k + 1))
    return pc.PiecewiseLinear(tuple(pts), tuple(m))


def _tol(act, u):
    return 1e-9 * (1.0 + abs(u) + max((abs(b) for b in act.breakpoints), default=0.0))


inputs = st.floats(-20.0, 20.0, allow_nan=False)


@PROFILE
@given(actuators(), inputs)
def test_inverse_undoes_the_map(act, u):
    assert abs(act.inverse(act(u)) - u) <= _tol(act, u)


@PROFILE
@given(actuators(slopes=(0.01, 100.0)), inputs)
def test_inverse_undoes_the_map_wide_slopes(act, u):
    """Slopes over four decades: the same round trip, the same tolerance."""
    assert abs(act.inverse(act(u)) - u) <= _tol(act, u)


@PROFILE
@given(actuators(), st.floats(-30.0, 30.0, allow_nan=False))
def test_map_undoes_the_inverse(act, T):
    assert abs(act(act.inverse(T)) - T) <= 1e-9 * (1.0 + abs(T) + 3.0 * 5.0)


@PROFILE
@given(actuators(), inputs, st.floats(1e-6, 10.0))
def test_strictly_increasing(act, u, du):
    # the smallest slope is 0.3: P grows by >= 3e-7 over du >= 1e-6, far above rounding
    assert act(u + du) > act(u)
    assert act(u + du) - act(u) >= 0.3 * du * (1 - 1e-6)
    assert act(u + du) - act(u) <= 3.0 * du * (1 + 1e-6)


@PROFILE
@given(actuators(min_breaks=1))
def test_continuous_at_every_breakpoint(act):
    """Both one-sided limits at each breakpoint meet P(b) (to the width h times a slope)."""
    h = 1e-7
    for i, b in enumerate(act.breakpoints):
        left, right = act.slopes[i], act.slopes[i + 1]
        assert act(b - h) == pytest.approx(act(b) - left * h, abs=1e-12 * (1 + abs(b)))
        assert act(b + h) == pytest.approx(act(b) + right * h, abs=1e-12 * (1 + abs(b)))


@PROFILE
@given(actuators())
def test_zero_maps_to_zero_and_slope_is_the_derivative(act):
    """P(0) = 0 and a central difference inside each segment equals its slope."""
    assert act(0.0) == 0.0
    edges = [-8.0, *act.breakpoints, 8.0]
    for j, m in enumerate(act.slopes):
        a, b = edges[j], edges[j + 1]
        if not b - a > 4e-3:
            continue
        mid, h = 0.5 * (a + b), 1e-3
        fd = (act(mid + h) - act(mid - h)) / (2 * h)  # exact on a line, up to rounding
        assert fd == pytest.approx(m, rel=1e-7)
        assert act.slope(mid) == m


@PROFILE
@given(actuators(), st.lists(inputs, min_size=1, max_size=20))
def test_array_and_kernel_agree_with_scalars(act, us):
    u = np.array(us)
    np.testing.assert_array_equal(act(u), [act(x) for x in us])
    knots, values, slopes = act.kernel_arrays()
    np.testing.assert_array_equal(pwl_map(u, knots, values, slopes), act(u))
    ik = act.inverse_kernel()
    np.testing.assert_array_equal(inverse_map(act(u), ik.knots, ik.values, ik.slopes, *ik.params),
                                  act.inverse(act(u)))


@PROFILE
@given(st.floats(-2.0, -1e-3), st.floats(1e-3, 2.0), st.floats(0.3, 3.0), st.floats(0.3, 3.0),
       st.floats(-10.0, 10.0, allow_nan=False))
def test_dead_zone_right_inverse(left, right, sl, sr, T):
    """A dead zone is not invertible, but P(P⁺(T)) = T for every T."""
    dz = DeadZone(left, right, slope_left=sl, slope_right=sr)
    assert dz(dz.inverse(T)) == pytest.approx(T, abs=1e-9 * (1 + abs(T)))


# --- beyond the actuator: the other pure functions of the reliability work ---
@PROFILE
@given(st.floats(1e-3, 1.0), st.floats(0.05, 20.0), st.floats(0.05, 20.0),
       st.floats(-5.0, 5.0), st.floats(0.1, 5.0))
def test_l1_norm_bounds_the_dc_gain(a2, a1, a0, b1, b0):
    """‖h‖₁ >= |∫h| = |H(0)| for any stable second-order H (equality when h >= 0)."""
    n = l1_norm((b1, b0), (a2, a1, a0))
    assert math.isfinite(n)
    assert n >= abs(b0 / a0) * (1 - 1e-9)


@PROFILE
@given(st.integers(0, 2**32 - 1), st.lists(st.floats(0.0, 1e4), min_size=2, max_size=30))
def test_noise_is_a_function_of_time_only(seed, times):
    """Asked in any order, from a fresh or a used generator: the same values."""
    a = MeasurementNoise(w_std=0.1, T_std=0.2, seed=seed, sample_time=0.01)
    b = MeasurementNoise(w_std=0.1, T_std=0.2, seed=seed, sample_time=0.01)
    forward = [a(t) for t in times]
    backward = [b(t) for t in reversed(times)][::-1]
    assert forward == backward
    assert len(a._cache) <= 8  # only the last few chunks are kept
