"""PiecewiseLinear, DeadZone, Saturation and Backlash against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pwlcomp import PiecewiseLinear
from pwlcomp.nonlinearity import Backlash, DeadZone, Saturation
from pwlcomp.nonlinearity.kernels import inverse_map, pwl_map

MR1, MR2, ML1, ML2, UR, UL = 1.0, 2.0, 0.7, 0.5, 0.7, -0.6


def eq5(u: float) -> float:
    """The paper's Eq. (5), case by case, written independently of the package."""
    if 0 < u <= UR:
        return MR1 * u
    if u > UR:
        return MR2 * (u - UR) + MR1 * UR
    if UL <= u < 0:
        return ML1 * u
    if u < UL:
        return ML2 * (u - UL) + ML1 * UL
    return 0.0


@pytest.fixture
def paper():
    return PiecewiseLinear.from_paper(MR1, MR2, ML1, ML2, UR, UL)


def test_paper_values(paper):
    # P(1.0) = 0.7 + 2.0 * 0.3 and P(-1.0) = 0.7 * (-0.6) + 0.5 * (-0.4): stated in the issue
    assert paper(1.0) == pytest.approx(1.3, abs=1e-15)
    assert paper(-1.0) == pytest.approx(-0.62, abs=1e-15)
    assert paper.breakpoints == (UL, 0.0, UR)
    assert paper.slopes == (ML2, ML1, MR1, MR2)


@pytest.mark.parametrize("u", [-3.0, -1.0, -0.6, -0.3, -1e-9, 0.0, 1e-9, 0.35, 0.7, 0.71, 5.0])
def test_matches_eq5(paper, u):
    assert paper(u) == pytest.approx(eq5(u), abs=1e-12)


def test_scalar_and_array(paper):
    assert isinstance(paper(0.3), float)
    u = np.linspace(-2, 2, 41)
    out = paper(u)
    assert isinstance(out, np.ndarray) and out.shape == u.shape
    np.testing.assert_allclose(out, [eq5(x) for x in u], atol=1e-12)
    assert isinstance(paper.inverse(0.3), float)
    assert paper.inverse(u).shape == u.shape


def test_inverse_exact(paper):
    u = np.linspace(-3, 3, 601)
    np.testing.assert_allclose(paper.inverse(paper(u)), u, atol=1e-12)
    T = np.linspace(-2, 3, 501)
    np.testing.assert_allclose(paper(paper.inverse(T)), T, atol=1e-12)


def test_slope_right_continuous(paper):
    # at a breakpoint the slope is the right segment's (documented)
    np.testing.assert_array_equal(
        paper.slope([-1.0, -0.6, -0.1, 0.0, 0.7, 1.0]), [0.5, 0.7, 0.7, 1.0, 2.0, 2.0]
    )
    assert isinstance(paper.slope(0.2), float)


def test_many_segments_continuity():
    p = PiecewiseLinear((-2.0, -1.0, 0.5, 1.0, 3.0), (0.3, 1.5, 0.8, 2.5, 0.4, 3.0))
    assert p(0.0) == 0.0
    for b in p.breakpoints:  # continuous at every breakpoint
        assert p(b - 1e-9) == pytest.approx(p(b + 1e-9), abs=1e-8)
    u = np.linspace(-5, 5, 1001)
    assert np.all(np.diff(p(u)) > 0)
    # numerical derivative equals the segment slope away from the kinks
    mid = 0.75
    assert (p(mid + 1e-6) - p(mid - 1e-6)) / 2e-6 == pytest.approx(2.5, rel=1e-6)


def test_no_breakpoint_is_linear():
    p = PiecewiseLinear((), (2.0,))
    assert p(3.0) == 6.0 and p.inverse(6.0) == 3.0


def test_breakpoints_away_from_zero():
    # zero need not be a breakpoint; P(0) = 0 all the same
    p = PiecewiseLinear((0.5, 1.0), (1.0, 2.0, 3.0))
    assert p(0.0) == 0.0 and p(0.5) == 0.5 and p(1.0) == pytest.approx(1.5)
    assert p(-1.0) == -1.0 and p(2.0) == pytest.approx(4.5)


def test_equality_and_hash(paper):
    same = PiecewiseLinear([-0.6, 0, 0.7], [0.5, 0.7, 1, 2])
    assert same == paper and hash(same) == hash(paper)


def test_compiled_kernel_matches_python(paper):
    numba = pytest.importorskip("numba")
    f = numba.njit(lambda u, k, v, s: pwl_map(u, k, v, s))
    for u in (-1.5, -0.2, 0.0, 0.4, 2.0):
        assert f(u, *paper.kernel_arrays()) == paper(u)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"breakpoints": (0.5, 0.2), "slopes": (1, 1, 1)}, ValueError, "strictly increasing"),
        ({"breakpoints": (0.5, 0.5), "slopes": (1, 1, 1)}, ValueError, "strictly increasing"),
        ({"breakpoints": (0.5,), "slopes": (1, 0)}, ValueError, r"slopes\[1\] must be > 0"),
        ({"breakpoints": (0.5,), "slopes": (-1, 1)}, ValueError, r"slopes\[0\] must be > 0"),
        ({"breakpoints": (0.5,), "slopes": (1, 1, 1)}, ValueError, "len\\(breakpoints\\) \\+ 1"),
        ({"breakpoints": (0.5,), "slopes": (1,)}, ValueError, "len\\(breakpoints\\) \\+ 1"),
        ({"breakpoints": (math.nan,), "slopes": (1, 1)}, ValueError,
         r"breakpoints\[0\] must be finite"),
        ({"breakpoints": (0.1,), "slopes": (1, math.inf)}, ValueError,
         r"slopes\[1\] must be finite"),
        ({"breakpoints": "0.5", "slopes": (1, 1)}, TypeError, "breakpoints must be a sequence"),
        ({"breakpoints": (0.5,), "slopes": 2.0}, TypeError, "slopes must be a sequence"),
        ({"breakpoints": (True,), "slopes": (1, 1)}, TypeError, r"breakpoints\[0\] must be a real"),
        ({"breakpoints": (0.5,), "slopes": ("a", 1)}, TypeError, r"slopes\[0\] must be a real"),
        ({"breakpoints": (), "slopes": ()}, ValueError, "at least 1"),
    ],
)
def test_bad_input(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        PiecewiseLinear(**kwargs)


@pytest.mark.parametrize(
    "args, match",
    [((1, 2, 0.7, 0.5, -0.1, -0.6), "ur must be > 0"),
     ((1, 2, 0.7, 0.5, 0.7, 0.2), "ul must be < 0"),
     ((0, 2, 0.7, 0.5, 0.7, -0.6), r"slopes\[2\] must be > 0")],
)
def test_from_paper_bad(args, match):
    with pytest.raises(ValueError, match=match):
        PiecewiseLinear.from_paper(*args)


# --- beyond the paper -----------------------------------------------------
def test_dead_zone_closed_form():
    dz = DeadZone(-0.15, 0.2, slope_left=0.5, slope_right=2.0)
    u = np.array([-1.0, -0.15, -0.1, 0.0, 0.1, 0.2, 0.7])
    expect = [0.5 * (-1.0 + 0.15), 0.0, 0.0, 0.0, 0.0, 0.0, 2.0 * (0.7 - 0.2)]
    np.testing.assert_allclose(dz(u), expect, atol=1e-15)
    # right-inverse: P(P^+(T)) = T, and the jump across T = 0 lands on the zone's edges
    T = np.linspace(-1, 1, 201)
    np.testing.assert_allclose(dz(dz.inverse(T)), T, atol=1e-12)
    assert dz.inverse(1e-12) == pytest.approx(0.2) and dz.inverse(-1e-12) == pytest.approx(-0.15)
    assert dz.inverse(0.0) == 0.0


def test_saturation_closed_form():
    s = Saturation(-0.5, 0.8)
    np.testing.assert_allclose(s(np.array([-2.0, -0.5, 0.3, 0.8, 3.0])),
                               [-0.5, -0.5, 0.3, 0.8, 0.8])
    # no inverse beyond the limits: the demand is clipped (documented)
    np.testing.assert_allclose(s.inverse(np.array([-1.0, 0.2, 1.0])), [-0.5, 0.2, 0.8])


def test_backlash_play_operator():
    bl = Backlash(0.2, slope=2.0)
    # band at u = 1: [2 (1 - 0.1), 2 (1 + 0.1)] = [1.8, 2.2]
    assert bl.output(0.0, 1.0) == pytest.approx(1.8)   # pushed up
    assert bl.output(2.0, 1.0) == pytest.approx(2.0)   # inside the play: holds
    assert bl.output(3.0, 1.0) == pytest.approx(2.2)   # pushed down
    assert bl.rate(2.0, 1.0) == 0.0
    assert bl.rate(0.0, 1.0) == pytest.approx(1.8 / 1e-3)


def test_backlash_memory_across_reversals():
    """Integrate the memory ODE along u(t) = sin t: T follows the play operator."""
    bl = Backlash(0.4, time_constant=1e-4)
    t = np.linspace(0, 2 * np.pi, 200_001)
    u = np.sin(t)
    m, out = 0.0, np.empty_like(t)
    for i, ui in enumerate(u):
        out[i] = bl.output(m, ui)
        dt = t[1] - t[0]
        m = out[i] + (m - out[i]) * math.exp(-dt / bl.time_constant)
    # exact play operator from m = 0 at u = 0: rises at u - 0.2 once u > 0.2,
    # holds at 0.8 for a reversal until u < 0.6, follows u + 0.2 down to -0.8,
    # and holds again until u > -0.6
    i_peak = np.argmin(abs(t - np.pi / 2))
    assert out[i_peak] == pytest.approx(0.8, abs=1e-3)
    i_hold = np.argmin(abs(t - (np.pi - np.arcsin(0.7))))  # u = 0.7 on the way down
    assert out[i_hold] == pytest.approx(0.8, abs=1e-3)
    i_down = np.argmin(abs(t - (np.pi + np.arcsin(0.5))))  # u = -0.5, moving down
    assert out[i_down] == pytest.approx(-0.3, abs=1e-3)
    i_low = np.argmin(abs(t - 3 * np.pi / 2))
    assert out[i_low] == pytest.approx(-0.8, abs=1e-3)
    i_back = np.argmin(abs(t - (2 * np.pi - np.arcsin(0.7))))  # u = -0.7, rising: still held
    assert out[i_back] == pytest.approx(-0.8, abs=1e-3)


@pytest.mark.parametrize(
    "factory, match",
    [
        (lambda: DeadZone(0.1, 0.2), "DeadZone.left must be < 0"),
        (lambda: DeadZone(-0.1, -0.05), "DeadZone.right must be > 0"),
        (lambda: DeadZone(-0.1, 0.2, slope_left=0.0), "DeadZone.slope_left must be > 0"),
        (lambda: DeadZone(-0.1, math.inf), "DeadZone.right must be finite"),
        (lambda: Saturation(0.0, 1.0), "Saturation.lower must be < 0"),
        (lambda: Saturation(-1.0, -0.5), "Saturation.upper must be > 0"),
        (lambda: Backlash(0.0), "Backlash.width must be > 0"),
        (lambda: Backlash(0.1, slope=-1.0), "Backlash.slope must be > 0"),
        (lambda: Backlash(0.1, initial_output=0.2), "initial_output must lie in the play"),
        (lambda: Backlash(0.1, time_constant=0.0), "Backlash.time_constant must be > 0"),
    ],
)
def test_beyond_bad_input(factory, match):
    with pytest.raises(ValueError, match=match):
        factory()


def test_backlash_has_no_static_map():
    with pytest.raises(TypeError, match="memory"):
        Backlash(0.1)(0.3)


def test_inverse_map_kernel_gap():
    # the generic right-inverse kernel: a continuous part plus the jump across 0
    z = np.zeros(1)
    out = inverse_map(np.array([-1.0, 0.0, 1.0]), z, z, np.array([1.0, 1.0]), -0.1, 0.2)
    np.testing.assert_allclose(out, [-1.1, 0.0, 1.2])


def test_overflowing_map_is_refused():
    # each number is finite, but P(1e300) = 1e10 * 1e300 is not
    with pytest.raises(ValueError, match="overflows"):
        PiecewiseLinear((-1e300, 1e300), (1.0, 1e10, 1.0))


@pytest.mark.parametrize("seed", range(20))
def test_breakpoint_values_against_the_integral(seed):
    """P(b_i), accumulated outward from 0 in O(K), against the integral from 0 (the
    definition), for random maps with and without a breakpoint at 0."""
    def _integral_from_zero(x, breakpoints, slopes):
        """∫_0^x slope(s) ds, segment by segment (the definition, written here)."""
        edges = (-math.inf, *breakpoints, math.inf)
        lo, hi = min(0.0, x), max(0.0, x)
        total = sum(m * (min(hi, edges[j + 1]) - max(lo, edges[j]))
                    for j, m in enumerate(slopes) if min(hi, edges[j + 1]) > max(lo, edges[j]))
        return total if x >= 0 else -total

    rng = np.random.default_rng(seed)
    b = np.unique(np.sort(rng.uniform(-3.0, 3.0, rng.integers(1, 9))))
    if seed % 3 == 0:
        b = np.unique(np.append(b, 0.0))
    s = rng.uniform(0.1, 3.0, len(b) + 1)
    p = PiecewiseLinear(tuple(b), tuple(s))
    want = [_integral_from_zero(x, tuple(b), tuple(s)) for x in b]
    np.testing.assert_allclose(p.kernel().values, want, rtol=1e-14, atol=0)
    right = b >= 0  # right of zero the sums are the same term for term
    np.testing.assert_array_equal(p.kernel().values[right], np.array(want)[right])
