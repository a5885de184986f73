"""identify_actuator on closed-loop data of pwlcomp.simulate, and the round trip through
the fixed inverse (the issue's closed-loop and round-trip numbers)."""

from __future__ import annotations

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.identification import identify_actuator


@pytest.mark.parametrize("seed", range(10))
def test_closed_loop_data_identify_what_they_cover(paper_run, seed):
    """simulate(mode="nn", reference="sine", duration=20), 1 % noise: 3 segments on every
    seed, breakpoints within 0.01 of (-0.6, 0), and a warning that u above 0.705 (the data's
    largest) is not identified. u does pass the kink at 0.7, by 0.005 (36 of the 2001
    samples): on seed 5 a fourth segment there lowers the BIC by 2.1, which is not strong
    evidence (BIC_EVIDENCE = 6; the kinks the data cover lower it by hundreds, see
    test_auto_count.py)."""
    resp = paper_run("nn", "sine")
    u, T = resp.outputs["u"], resp.outputs["T"]
    rng = np.random.default_rng(seed)
    fit = identify_actuator(u, T + 0.01 * np.max(np.abs(T)) * rng.standard_normal(len(T)))
    assert fit.covered == (float(u.min()), float(u.max()))
    assert fit.segments == 3 and fit.kind == "PiecewiseLinear"
    assert np.max(np.abs(np.array(fit.breakpoints) - (-0.6, 0.0))) <= 0.01
    assert any(w.startswith("u above 0.705 is not identified") for w in fit.warnings)


def test_round_trip_the_inverse_of_the_identified_map(paper_run):
    """The closed-loop fit at 5 % noise as inverse_model in mode "inverse": an rms deviation
    from the linear loop at most 5 % of uncompensated ("pwl")."""
    resp = paper_run("nn", "sine")
    u, T = resp.outputs["u"], resp.outputs["T"]
    rng = np.random.default_rng(5)
    fit = identify_actuator(u, T + 0.05 * np.max(np.abs(T)) * rng.standard_normal(len(T)))
    lin, pwl = paper_run("linear", "sine"), paper_run("pwl", "sine")
    inv = pc.simulate(pc.PaperConfig(), "inverse", "sine", 20.0, inverse_model=fit.actuator)
    ratio = (pc.metrics(inv, lin)["rms_deviation"] / pc.metrics(pwl, lin)["rms_deviation"])
    assert ratio <= 0.05
