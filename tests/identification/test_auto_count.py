"""identify_actuator's choice of the count on seeded data: the issue's 10-of-10 seeds.

The most expensive identification tests (about 40 s of CPU: 60 fits of 8 counts and two
kinds each on 2000 samples), in a file of their own so that the suite's workers share
them (``--dist loadfile``). Data and maps as in ``test_fit.py``: u uniform on [-2, 2],
noise a share of max |T|.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.identification import identify_actuator

ROOT = Path(__file__).resolve().parents[2]
MAPS = {"paper": pc.PiecewiseLinear.from_paper(),
        "six": pc.load_config(ROOT / "examples" / "six_segments.toml").actuator,
        "dead zone": pc.DeadZone(-0.15, 0.2), "saturation": pc.Saturation(-0.5, 0.5)}
#: the issue's expected count per map at 1 % noise, and the kind
EXPECTED = {"paper": (4, "PiecewiseLinear"), "six": (6, "PiecewiseLinear"),
            "dead zone": (3, "DeadZone"), "saturation": (3, "Saturation")}


def _data(P, seed, noise, n=2000):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-2.0, 2.0, n)
    T = np.asarray(P(u), dtype=float)
    return u, T + noise * np.max(np.abs(T)) * rng.standard_normal(n)


def _map_rms(fit, P, lo, hi):
    x = np.linspace(lo, hi, 4001)
    return float(np.sqrt(np.mean((fit.actuator(x) - P(x)) ** 2)))


@pytest.mark.parametrize("name", list(MAPS))
def test_auto_finds_the_count_on_10_of_10_seeds_at_1_percent(name):
    """The issue: 4 / 6 / 3 / 3 segments for paper / six / dead zone / saturation."""
    found = []
    for seed in range(10):
        fit = identify_actuator(*_data(MAPS[name], seed, 0.01))
        found.append((fit.segments, fit.kind))
    assert found == [EXPECTED[name]] * 10


@pytest.mark.parametrize("name", list(MAPS))
@pytest.mark.parametrize("seed", range(2))
def test_at_5_percent_the_map_is_within_1_percent(name, seed):
    P = MAPS[name]
    u, T = _data(P, seed, 0.05)
    fit = identify_actuator(u, T)
    scale = np.max(np.abs(P(np.linspace(-2, 2, 4001))))
    assert _map_rms(fit, P, *fit.covered) <= 0.01 * scale
    if name == "saturation":
        assert fit.kind == "Saturation"
        assert np.max(np.abs(np.array(fit.breakpoints) - (-0.5, 0.5))) <= 0.02
    if name == "dead zone":
        assert fit.kind == "DeadZone"
        assert np.max(np.abs(np.array(fit.breakpoints) - (-0.15, 0.2))) <= 0.07
