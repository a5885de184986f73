"""The linearised PI loop per actuator segment, and the Theorem 2 numbers."""

from __future__ import annotations

import dataclasses
import math
import re
import warnings

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.analysis.bounds import ideal_torque_bound
from pwlcomp.analysis.linear import analyze, analyze_segment, segment_loops
from pwlcomp.analysis.theorem import eq49_bound, eq50_bound, theorem2, theorem2_warnings
from pwlcomp.nonlinearity import DeadZone

OTHER = dataclasses.replace(
    pc.PaperConfig(),
    plant=pc.PlantParams(M=0.05, B=0.2),
    pi=pc.PIParams(Kp=2.0, Ki=30.0),
    actuator=pc.PiecewiseLinear((-0.2, 0.4), (0.25, 1.5, 4.0)),
)


def _char_roots(cfg, m):
    """Roots of M s² + (B + Kp m) s + Ki m: the PI loop closed around m / (M s + B)."""
    return np.roots([cfg.plant.M, cfg.plant.B + cfg.pi.Kp * m, cfg.pi.Ki * m])


def _sorted(z):
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((z.imag, z.real))]


@pytest.mark.parametrize("cfg", [pc.PaperConfig(), OTHER], ids=["paper", "other"])
def test_poles_are_the_roots_of_the_characteristic_polynomial(cfg):
    res = analyze(cfg)
    assert [s["slope"] for s in res["segments"]] == list(cfg.actuator.slopes)
    for seg in res["segments"]:
        got = _sorted([complex(re, im) for re, im in seg["poles"]])
        want = _sorted(_char_roots(cfg, seg["slope"]))
        np.testing.assert_allclose(got, want, rtol=1e-6)
        assert seg["stable"] is bool(np.all(want.real < 0))


def test_other_config_has_complex_poles_and_damping_matches_them():
    # Kp = 2, Ki = 30, m = 4: discriminant (0.2 + 8)² - 4·0.05·120 = 43 > 0, real;
    # m = 0.25: (0.7)² - 4·0.05·7.5 = -1.01 < 0, a complex pair
    seg = analyze_segment(OTHER, 0.25)
    p = np.array([complex(re, im) for re, im in seg["poles"]])
    assert np.all(p.imag != 0)
    # definitions: wn = |p|, zeta = -Re p / |p|
    np.testing.assert_allclose(seg["natural_frequency"], np.abs(p), rtol=1e-9)
    np.testing.assert_allclose(seg["damping"], -p.real / np.abs(p), rtol=1e-9)
    assert seg["step"]["Overshoot"] > 0  # an underdamped pair overshoots


def _loop_gain(cfg, m, w):
    s = 1j * w
    return m * (cfg.pi.Kp * s + cfg.pi.Ki) / (s * (cfg.plant.M * s + cfg.plant.B))


@pytest.mark.parametrize("m", [0.5, 0.7, 1.0, 2.0])
def test_margins_and_bandwidth_against_the_transfer_functions(m):
    cfg = pc.PaperConfig()
    seg = analyze_segment(cfg, m)
    # phase of L = atan(Kp w / Ki) - 90° - atan(M w / B) stays in (-180°, 0°):
    # no phase crossover, an infinite gain margin
    assert seg["gain_margin"] == math.inf and math.isnan(seg["phase_crossover"])
    wc = seg["gain_crossover"]
    L = _loop_gain(cfg, m, wc)
    assert abs(L) == pytest.approx(1.0, rel=1e-6)
    assert seg["phase_margin_deg"] == pytest.approx(180 + np.degrees(np.angle(L)), abs=1e-6)
    # -3 dB bandwidth of the closed loop T = L / (1 + L); its DC gain is 1
    wb = seg["bandwidth"]
    T = _loop_gain(cfg, m, wb) / (1 + _loop_gain(cfg, m, wb))
    assert 20 * np.log10(abs(T)) == pytest.approx(-3.0, abs=1e-3)
    assert seg["step"]["SteadyStateValue"] == pytest.approx(1.0, abs=1e-9)  # integral action


def test_step_rise_time_of_a_dominant_real_pole():
    """m = 0.5: poles -72.9 and -0.503; the slow pole dominates, so the 10-90 % rise
    time is close to ln(9)/0.503 = 4.37 s (the zero at -Ki/Kp shortens it a little)."""
    seg = analyze_segment(None, 0.5)
    slow = min(abs(re) for re, _ in seg["poles"])
    assert seg["step"]["RiseTime"] == pytest.approx(math.log(9) / slow, rel=0.05)


def test_segment_loops_are_linearised_block_diagrams():
    ol, cl = segment_loops(None, 2.0)
    assert ol.nstates == 2 and cl.nstates == 2  # pi_xi and plant_w
    assert cl.input_labels == ["w_d"] and cl.output_labels == ["w", "T_des"]
    # at DC the closed loop tracks (w = w_d) and T_des carries B w_d / m
    dc = cl.dcgain()
    assert dc[0] == pytest.approx(1.0) and dc[1] == pytest.approx(0.951 / 2.0)


def test_friction_adds_its_slope_at_zero_to_the_damping():
    f = pc.Friction(coulomb=0.02, viscous=0.1, velocity_scale=0.05)
    cfg = dataclasses.replace(pc.PaperConfig(), plant=pc.PlantParams(friction=f))
    seg = analyze_segment(cfg, 1.0)
    B_eff = 0.951 + 0.1 + 0.02 / 0.05  # d/dw [Fc tanh(w/vs) + Fv w] at w = 0
    want = np.roots([0.015, B_eff + 0.3, 1.1])
    got = [complex(re, im) for re, im in seg["poles"]]
    np.testing.assert_allclose(_sorted(got), _sorted(want), rtol=1e-5)


def test_flat_segment_is_an_open_loop():
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=DeadZone(-0.1, 0.2))
    segs = analyze(cfg)["segments"]
    assert [s["slope"] for s in segs] == [1.0, 0.0, 1.0]
    flat = segs[1]
    # T = 0: the integrator (pole 0) and the plant (pole -B/M) are disconnected
    poles = sorted(re for re, _ in flat["poles"])
    assert poles == pytest.approx([-0.951 / 0.015, 0.0], abs=1e-9)
    assert flat["stable"] is False and "open" in flat["note"]


def test_origin_linearisation_sees_one_side_only():
    res = analyze()
    # slopes 0.7 left of 0, 1.0 right of it: a one-sided difference returns one of them
    assert res["origin_linearization"]["slope"] in (pytest.approx(0.7), pytest.approx(1.0))


def test_bad_slope_and_config():
    with pytest.raises(ValueError, match="slope must be >= 0"):
        segment_loops(None, -1.0)
    with pytest.raises(TypeError, match="slope must be a real number"):
        analyze_segment(None, "1")
    with pytest.raises(TypeError, match="config must be a PaperConfig"):
        analyze({"pi": {}})


# ---------------------------------------------------------------------------
# Theorem 2
# ---------------------------------------------------------------------------
def test_theorem2_conditions_with_the_papers_gains():
    res = theorem2()
    sqrtL = math.sqrt(8)
    by = {c["gain"]: c for c in res["conditions"]}
    assert by["KZ1"]["threshold"] == pytest.approx(sqrtL)
    assert by["KZ2"]["threshold"] == 1.0
    assert by["KZ3"]["threshold"] == pytest.approx(sqrtL)  # c1 = 1
    assert all(c["holds"] for c in res["conditions"])  # 5.2, 3.5, 5.8 > 2.83, 1, 2.83
    assert theorem2_warnings(res) == []


@pytest.mark.parametrize(
    ("change", "match"),
    [({"KZ1": 2.0}, r"K_Z1 > sqrt\(L\) is violated: KZ1 = 2"),
     ({"KZ2": 1.0}, r"K_Z2 > 1 is violated: KZ2 = 1 <= 1"),
     ({"KZ3": 1.0, "hidden": 4}, r"K_Z3 > c1 sqrt\(L\) is violated: KZ3 = 1 <= 2"),
     ({"use_robust": False}, "assumes the robustifying term v2")],
)
def test_theorem2_warns_for_each_violated_condition(change, match):
    base = pc.PaperConfig()
    cfg = dataclasses.replace(base, compensator=dataclasses.replace(base.compensator, **change))
    warnings = theorem2_warnings(theorem2(cfg))
    assert len(warnings) == 1 and re.search(match, warnings[0])


def test_eq49_and_eq50_by_hand():
    # paper's numbers with T_M = 1: c0 = 1 + 1 + 1 = 3, C1 = sqrt(8)·(3 + 1),
    # C0 = 2·1·sqrt(8); a = (k + C1)/(2k)
    k, ZM, Kb = 0.002, 1.0, 0.4
    C0, C1 = 2 * math.sqrt(8), math.sqrt(8) * 4
    a = (ZM * k + C1) / (2 * k)
    res = theorem2(T_max=1.0)
    assert res["constants"]["c0"] == pytest.approx(3.0)
    assert res["bound_T_tilde"] == pytest.approx((k * a * a + C0) / Kb, rel=1e-12)
    assert res["bound_Z_tilde"] == pytest.approx(a + math.sqrt(a * a + C0 / k), rel=1e-12)
    # Eq. 49 scales as 1/K_b
    b1 = eq49_bound(1.0, k=k, ZM=ZM, C0=C0, C1=C1)
    assert eq49_bound(10.0, k=k, ZM=ZM, C0=C0, C1=C1) == pytest.approx(b1 / 10)
    assert eq50_bound(k=1.0, ZM=0.0, C0=3.0, C1=2.0) == pytest.approx(1 + 2)  # a=1, sqrt(1+3)


def test_eps_N_only_raises_the_bounds():
    lo, hi = theorem2(eps_N=0.0), theorem2(eps_N=0.5)
    assert hi["bound_T_tilde"] > lo["bound_T_tilde"]
    assert hi["bound_Z_tilde"] > lo["bound_Z_tilde"]
    assert any("eps_N = 0.5" in a for a in hi["assumptions"])


def test_theorem2_refuses_zero_k_or_Kb():
    base = pc.PaperConfig()
    cfg = dataclasses.replace(base, compensator=dataclasses.replace(base.compensator, Kb=0.0))
    with pytest.raises(ValueError, match="needs k > 0 and Kb > 0"):
        theorem2(cfg)
    with pytest.raises(ValueError, match="eps_N must be >= 0"):
        theorem2(eps_N=-1.0)


@pytest.mark.parametrize("reference", ["sine", "square"])
def test_ideal_torque_bound_bounds_the_linear_loops_T(paper_run, reference):
    bound = ideal_torque_bound()
    T = paper_run("linear", reference).outputs["T"]
    assert np.max(np.abs(T)) <= bound
    # any bound on |T| for |w_d| <= 1 is at least the steady state T = B w_d of w_d = 1
    assert bound >= 0.951


# ------------------------------------------------ beyond linearisation
@pytest.mark.parametrize("actuator", [
    pc.PiecewiseLinear.from_paper(), DeadZone(-0.15, 0.2), pc.Saturation(-0.5, 0.8),
    pc.Backlash(0.2), OTHER.actuator,
], ids=["paper", "dead_zone", "saturation", "backlash", "other"])
def test_analyze_has_json_ready_sector_and_limit_cycles(actuator):
    import json

    from pwlcomp._io import to_jsonable

    res = analyze(dataclasses.replace(pc.PaperConfig(), actuator=actuator))
    s, lc = res["sector"], res["limit_cycles"]
    assert {"m_min", "m_max", "circle", "popov", "guaranteed_sector"} <= set(s)
    assert {"predicted", "phase_crossovers", "phase_range_deg", "note"} <= set(lc)
    assert to_jsonable(s) == s  # already plain data: floats, None for unbounded
    json.dumps(to_jsonable(res), allow_nan=False)
    # the paper's plant and gains: G stays in (-90°, 0°], no actuator gives a cycle
    assert lc["predicted"] == [] and lc["note"].startswith("none:")
    if actuator.nstates:
        assert s["m_min"] is None and s["popov"]["holds"] is None
    else:
        assert (s["m_min"], s["m_max"]) == actuator.sector()


def test_the_sector_verdicts_are_absolute_stabilitys():
    from pwlcomp.analysis import absolute_stability

    r = absolute_stability(OTHER)
    s = analyze(OTHER)["sector"]
    assert s["circle"] == r["circle"] and s["popov"] == r["popov"]
    assert s["guaranteed_sector"] == r["guaranteed_sector"]


@pytest.mark.parametrize("m", [0.5, 1.0, 2.0])
def test_p_only_loop_is_first_order(m):
    """Ki = 0: M w' + (B + m Kp) w = m Kp w_d. Its pole, margins and step response in
    closed form (used to be a pole at 0 from the unused integrator, RuntimeWarnings
    and python-control's 'time values must be equally spaced')."""
    cfg = dataclasses.replace(pc.PaperConfig(), pi=pc.PIParams(Kp=0.3, Ki=0.0))
    M, B, Kp = cfg.plant.M, cfg.plant.B, cfg.pi.Kp
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = analyze_segment(cfg, m)
    tau, dc = M / (B + m * Kp), m * Kp / (B + m * Kp)
    assert d["poles"] == [[pytest.approx(-1 / tau), 0.0]] and d["stable"]
    assert d["damping"] == [pytest.approx(1.0)]
    assert d["gain_margin"] == math.inf and d["phase_margin_deg"] == math.inf  # |L| < 1
    # step_info samples the response: its times are within 2 % of the closed form
    assert d["step"]["SteadyStateValue"] == pytest.approx(dc, rel=1e-9)
    assert d["step"]["RiseTime"] == pytest.approx(tau * math.log(9), rel=0.02)
    assert d["step"]["SettlingTime"] == pytest.approx(tau * math.log(50), rel=0.02)
    assert d["step"]["Overshoot"] == 0.0
    assert d["bandwidth"] == pytest.approx(1 / tau, rel=0.01)
    assert "P-only (Ki = 0)" in d["note"] and f"{dc:.3g}" in d["note"]


def test_equal_slopes_are_analysed_once(monkeypatch):
    """3 000 segments of two slopes: two linearisations, every segment reported."""
    from pwlcomp.analysis import linear as analysis

    b = tuple(np.linspace(-1.0, 1.0, 2999))
    act = pc.PiecewiseLinear(b, tuple(2.0 if k % 2 else 1.0 for k in range(3000)))
    cfg = pc.PaperConfig(actuator=act)
    calls, real = [], analysis.analyze_segment
    monkeypatch.setattr(analysis, "analyze_segment",
                        lambda c, m: calls.append(m) or real(c, m))
    res = analysis.analyze(cfg)
    assert calls == [1.0, 2.0] and len(res["segments"]) == 3000
    want = {m: real(cfg, m) for m in (1.0, 2.0)}
    for i, seg in enumerate(res["segments"]):
        assert seg["index"] == i and seg["poles"] == want[seg["slope"]]["poles"]
    res["segments"][0]["step"]["RiseTime"] = -1.0  # each segment's dict is its own
    assert res["segments"][2]["step"]["RiseTime"] > 0
