"""identify_actuator on (u, T) data: closed forms, seeded noise at the issue's numbers, errors.

Tolerances are issue 21's ("Numbers it must reach"), or closed forms: a noise-free map is
recovered to rounding (1e-6), the BIC is its formula. Maps: "paper" is the default
actuator, "six" the one of examples/six_segments.toml, a dead zone [-0.15, 0.2] and a
saturation ±0.5 (the README's). N = 2000 samples, u uniform on [-2, 2], noise a share of
max |T|.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.identification import identify_actuator
from pwlcomp.identification.fit import bic, map_values, segment_basis
from pwlcomp.identification.result import weak_kink_warnings

ROOT = Path(__file__).resolve().parents[2]
SIX = pc.load_config(ROOT / "examples" / "six_segments.toml").actuator
MAPS = {"paper": pc.PiecewiseLinear.from_paper(), "six": SIX,
        "dead zone": pc.DeadZone(-0.15, 0.2), "saturation": pc.Saturation(-0.5, 0.5)}


def _data(P, seed, noise, n=2000):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-2.0, 2.0, n)
    T = np.asarray(P(u), dtype=float)
    return u, T + noise * np.max(np.abs(T)) * rng.standard_normal(n)


# --------------------------------------------------------------------------
# closed forms
# --------------------------------------------------------------------------
def test_the_basis_is_pwlcomps_map():
    """P = segment_basis @ slopes is pwlcomp's own PiecewiseLinear (a second implementation)."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        b = np.sort(rng.uniform(-2, 2, rng.integers(0, 6)))
        s = rng.uniform(0.1, 3.0, len(b) + 1)
        u = rng.uniform(-3, 3, 300)
        ref = pc.PiecewiseLinear(tuple(b), tuple(s))(u)
        assert np.allclose(map_values(u, b, s), ref, atol=1e-12)
        assert np.allclose(segment_basis([0.0], b), 0.0)  # P(0) = 0 whatever the slopes


def test_bic_is_its_formula():
    assert bic(3.0, 200, 6) == pytest.approx(200 * math.log(3.0 / 200) + 6 * math.log(200))


@pytest.mark.parametrize("seed", range(5))
def test_a_noise_free_map_is_recovered_exactly(seed):
    rng = np.random.default_rng(100 + seed)
    b = np.sort(rng.choice(np.linspace(-1.6, 1.6, 33), size=3, replace=False))
    s = rng.uniform(0.3, 3.0, 4)
    P = pc.PiecewiseLinear(tuple(b), tuple(s))
    u = rng.uniform(-2, 2, 1000)
    fit = identify_actuator(u, P(u))
    assert (fit.kind, fit.segments) == ("PiecewiseLinear", 4)
    assert np.allclose(fit.breakpoints, b, atol=1e-6)
    assert np.allclose(fit.slopes, s, rtol=1e-6)


# --------------------------------------------------------------------------
# the numbers on seeded noise
# --------------------------------------------------------------------------
@pytest.mark.parametrize("name, tol_b, tol_s", [("paper", 0.08, 0.03), ("six", 0.03, 0.08)])
@pytest.mark.parametrize("seed", range(3))
def test_given_count_at_1_percent(name, tol_b, tol_s, seed):
    P = MAPS[name]
    u, T = _data(P, seed, 0.01)
    fit = identify_actuator(u, T, segments=len(P.slopes), seed=seed)
    assert np.max(np.abs(np.array(fit.breakpoints) - P.breakpoints)) <= tol_b
    assert np.max(np.abs(np.array(fit.slopes) - P.slopes)) <= tol_s


# --------------------------------------------------------------------------
# what the result promises
# --------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(MAPS))
def test_every_result_is_an_actuator_through_the_origin(name):
    fit = identify_actuator(*_data(MAPS[name], 3, 0.01))
    assert float(fit.actuator(0.0)) == 0.0
    cfg = pc.PaperConfig(actuator=fit.actuator)
    assert cfg.actuator is fit.actuator
    assert len(fit.breakpoint_stderr) == len(fit.breakpoints) == fit.segments - 1
    assert len(fit.slope_stderr) == len(fit.slopes) == fit.segments
    assert sorted(fit.bic) == list(range(1, 9))


def test_a_dead_zone_never_comes_back_as_a_negative_slope():
    u, T = _data(MAPS["dead zone"], 0, 0.01)
    fit = identify_actuator(u, T, kinds=("PiecewiseLinear",), segments=3)
    assert fit.kind == "PiecewiseLinear" and min(fit.slopes) > 0
    assert fit.slopes[1] <= 1e-5 * max(fit.slopes)  # flat, as the data say
    assert any("segment 1 is flat" in w for w in fit.warnings)
    dz = identify_actuator(u, T)
    assert dz.kind == "DeadZone" and dz.slopes[1] == 0.0


def test_no_breakpoint_is_invented_beyond_the_data():
    """u only on [-0.5, 0.5]: the kinks at -0.6 and 0.7 are outside; only the one at 0."""
    P = MAPS["paper"]
    rng = np.random.default_rng(2)
    u = rng.uniform(-0.5, 0.5, 2000)
    T = P(u) + 0.002 * rng.standard_normal(2000)
    fit = identify_actuator(u, T)
    assert fit.segments == 2 and abs(fit.breakpoints[0]) < 0.02
    lo, hi = fit.covered
    assert all(lo < b < hi for b in fit.breakpoints)
    for k in range(2, 6):  # a fixed count cannot push one out either
        assert all(lo < b < hi for b in identify_actuator(u, T, segments=k).breakpoints)
    assert any(w.startswith(f"u below {lo:.3g} is not identified") for w in fit.warnings)
    assert any(w.startswith(f"u above {hi:.3g} is not identified") for w in fit.warnings)


@pytest.mark.parametrize("segments", [2, 3])
def test_a_kink_without_a_change_of_slope_is_not_identified(segments):
    """A noise-free line fitted with more segments: its kinks change no slope, so their
    standard errors are infinite and each is flagged weak."""
    u = np.linspace(-2, 2, 500)
    fit = identify_actuator(u, 0.8 * u, segments=segments, kinds=("PiecewiseLinear",))
    assert fit.breakpoint_stderr == (math.inf,) * (segments - 1)
    assert sum("is weak" in w for w in fit.warnings) == segments - 1


def test_a_strong_kink_is_not_weak_and_a_line_has_none():
    """1.0 to 1.5 at u = 1 under 1 % noise: placed to within a few standard errors, not
    flagged; auto fits a noisy straight line with one segment (the BIC keeps spurious
    kinks out; the issue's weak-kink rule alone is lenient with them)."""
    rng = np.random.default_rng(0)
    u = rng.uniform(-2, 2, 2000)
    P = pc.PiecewiseLinear((1.0,), (1.0, 1.5))
    fit = identify_actuator(u, P(u) + 0.02 * rng.standard_normal(2000), segments=2)
    assert abs(fit.breakpoints[0] - 1.0) <= 4 * fit.breakpoint_stderr[0] < 0.05
    assert not any("is weak" in w for w in fit.warnings)
    assert identify_actuator(u, 0.8 * u + 0.02 * rng.standard_normal(2000)).segments == 1


@pytest.mark.parametrize("b, se, expected", [
    ([0.0, 0.5], [0.01, 0.3], ["breakpoint 1"]),   # 0.3 > 0.1 to the data's end at 0.6
    ([0.0, 0.5], [0.01, 0.05], []),
    ([-0.2, 0.0, 0.1], [0.01, 0.2, 0.01], ["breakpoint 1"]),  # 0.2 > 0.1 to its neighbour
])
def test_weak_kinks_by_their_rule(b, se, expected):
    got = weak_kink_warnings(b, se, (-1.0, 0.6))
    assert [w.split(" at ")[0] for w in got] == expected


def test_a_kink_at_the_origin_has_the_same_errors_wherever_rounding_put_it():
    """The polish stops at xtol 1e-12: tutorial 05's kink at 0 came out at -1.0e-13 with
    OpenBLAS's Haswell kernels and -1.8e-12 with its SkylakeX ones, and the slope beside
    it had a standard error of 0.00033 in one and 0.00015 in the other (the one-sided
    rule was for |b| <= 1e-12 of the range). Within AT_ZERO of the range it is one kink
    at the origin: the same errors (to 1e-6: the fit at b moves them that little)."""
    from pwlcomp.identification.fit import AT_ZERO, _candidate, _Data

    u, T = _data(MAPS["paper"], seed=3, noise=0.01)
    d = _Data(u, T)
    width = d.hi - d.lo
    errors = []
    for b0 in (-1e-13, 1e-13, -1e-11 * width, 1e-11 * width, 0.9 * AT_ZERO * width):
        c = _candidate(d, np.array([-0.6, b0, 0.7]))
        errors.append(np.array(c.breakpoint_stderr + c.slope_stderr))
    for e in errors[1:]:
        np.testing.assert_allclose(e, errors[0], rtol=1e-6)
    # and off the origin the one side counts: a kink at 1e-3 is not at it
    far = _candidate(d, np.array([-0.6, 1e-3, 0.7]))
    assert not np.allclose(far.slope_stderr, errors[0][3:], rtol=1e-3)


def test_deterministic_for_a_seed():
    u, T = _data(MAPS["six"], 0, 0.05)
    a, b = identify_actuator(u, T, seed=3), identify_actuator(u, T, seed=3)
    assert a == b


def test_blas_runs_on_one_thread_during_the_fit(monkeypatch):
    from threadpoolctl import threadpool_info

    import pwlcomp.identification.identify as ident

    seen = []
    real = ident.fit_piecewise

    def spy(*args, **kwargs):
        seen.extend(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
        return real(*args, **kwargs)

    monkeypatch.setattr(ident, "fit_piecewise", spy)
    identify_actuator(*_data(MAPS["paper"], 0, 0.01), max_segments=2)
    assert seen and set(seen) == {1}


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------
U = np.linspace(-2, 2, 100)


@pytest.mark.parametrize("args, kwargs, exc, match", [
    ((U,), {}, ValueError, "exactly one of T .* got neither"),
    ((U, U), {"w": U}, ValueError, "exactly one of T .* got both"),
    ((U[:40], U[:40]), {}, ValueError, r"len\(u\) must be >= 50, got 40"),
    ((U, U[:99]), {}, ValueError, r"T must have as many samples as u \(100\), got 99"),
    ((np.where(U > 1, np.nan, U), U), {}, ValueError, r"u\[75\] must be finite, got nan"),
    ((U.reshape(10, 10), U), {}, ValueError, r"u must be 1-d, got shape \(10, 10\)"),
    (("abc", U), {}, TypeError, "u must be a 1-d array of numbers"),
    ((U, U), {"segments": "many"}, ValueError, "segments must be 'auto' or an integer"),
    ((U, U), {"segments": 0}, ValueError, "segments must be >= 1, got 0"),
    ((U, U), {"segments": 2.0}, TypeError, "segments must be an integer, got 2.0"),
    ((U, U), {"max_segments": 17}, ValueError, "max_segments must be <= 16, got 17"),
    ((U, U), {"kinds": ("Backlash",)}, ValueError, "unknown kind 'Backlash'"),
    ((U, U), {"kinds": ()}, ValueError, "kinds must name each"),
    ((U, U), {"kinds": "DeadZone"}, TypeError, "kinds must be a sequence of kind names"),
    ((U, U), {"seed": -1}, ValueError, "seed must be >= 0, got -1"),
    ((U, U), {"dt": 0.01}, ValueError, "dt and plant are for a speed log"),
    ((U,), {"w": U}, ValueError, "dt is required with a speed log"),
    ((U,), {"w": U, "dt": 0.01}, ValueError, "plant is required with a speed log"),
    ((U,), {"w": U, "dt": -1.0, "plant": pc.PlantParams()}, ValueError, "dt must be > 0"),
    ((U,), {"w": U, "dt": 0.01, "plant": 0.95}, TypeError, "plant must be a PlantParams"),
    ((U,), {"w": U, "dt": 0.01, "plant": pc.PlantParams(), "reconstruct": "fft"},
     ValueError, "unknown reconstruct 'fft'"),
    ((U[:60], U[:60]), {"segments": 16}, ValueError, "segments = 16: the data cannot hold 15"),
])
def test_bad_arguments(args, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        identify_actuator(*args, **kwargs)
