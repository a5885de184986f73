"""identify_actuator on closed-loop data of pwlcomp.simulate, and the round trip through
the fixed inverse (the issue's closed-loop and round-trip numbers)."""

from __future__ import annotations

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.identification import identify_actuator


@pytest.mark.parametrize("seed", range(10))
def test_closed_loop_data_identify_what_they_cover(paper_run, seed):
    """simulate(mode="nn", reference="sine", duration=20), 1 % noise: breakpoints within
    0.01 of (-0.6, 0), and a warning that u above 0.705 (the data's largest) is not
    identified. The issue expects 3 segments, the kink at 0.7 "never reached"; u does pass
    it, by 0.005 (36 of the 2001 samples), so a fit may place it: then within 0.01 of 0.7
    (it does on one seed of ten, seed 5)."""
    resp = paper_run("nn", "sine")
    u, T = resp.outputs["u"], resp.outputs["T"]
    rng = np.random.default_rng(seed)
    fit = identify_actuator(u, T + 0.01 * np.max(np.abs(T)) * rng.standard_normal(len(T)))
    assert fit.covered == (float(u.min()), float(u.max()))
    expected = (-0.6, 0.0) if fit.segments == 3 else (-0.6, 0.0, 0.7)
    assert fit.segments in (3, 4) and (fit.segments == 3 or seed == 5)
    assert np.max(np.abs(np.array(fit.breakpoints) - expected)) <= 0.01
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
