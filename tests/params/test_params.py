"""Parameter dataclasses: the paper's defaults and every validation path."""

from __future__ import annotations

import dataclasses
import math

import pytest

import pwlcomp as pc


def test_paper_defaults():
    """Section 5 of the paper, value by value."""
    cfg = pc.PaperConfig()
    assert (cfg.plant.M, cfg.plant.B, cfg.plant.friction) == (0.015, 0.951, None)
    assert (cfg.pi.Kp, cfg.pi.Ki) == (0.3, 1.1)
    assert cfg.filter.pole == 100.0
    c = cfg.compensator
    assert (c.hidden, c.S, c.Q, c.k, c.Kb) == (8, 8.0, 9.0, 0.002, 0.4)
    assert (c.KZ1, c.KZ2, c.KZ3) == (5.2, 3.5, 5.8)
    assert cfg.actuator == pc.PiecewiseLinear.from_paper(1.0, 2.0, 0.7, 0.5, 0.7, -0.6)


def test_ints_become_floats_and_frozen():
    p = pc.PlantParams(M=1, B=2)
    assert isinstance(p.M, float) and p.M == 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.M = 3.0


def test_to_dict_is_plain_data():
    d = pc.PaperConfig().to_dict()
    assert d["actuator"] == {"kind": "PiecewiseLinear", "breakpoints": [-0.6, 0.0, 0.7],
                             "slopes": [0.5, 0.7, 1.0, 2.0]}
    assert d["compensator"]["KZ3"] == 5.8 and d["plant"]["friction"] is None


BAD = [
    (pc.PlantParams, {"M": 0.0}, ValueError, r"PlantParams.M must be > 0, got 0.0"),
    (pc.PlantParams, {"M": -0.015}, ValueError, r"PlantParams.M must be > 0"),
    (pc.PlantParams, {"M": math.nan}, ValueError, r"PlantParams.M must be finite, got nan"),
    (pc.PlantParams, {"B": -1.0}, ValueError, r"PlantParams.B must be >= 0"),
    (pc.PlantParams, {"B": math.inf}, ValueError, r"PlantParams.B must be finite"),
    (pc.PlantParams, {"M": "0.1"}, TypeError, r"PlantParams.M must be a real number, got '0.1'"),
    (pc.PlantParams, {"friction": 0.1}, TypeError, r"PlantParams.friction must be a Friction"),
    (pc.Friction, {"coulomb": -0.1}, ValueError, r"Friction.coulomb must be >= 0"),
    (pc.Friction, {"velocity_scale": 0.0}, ValueError, r"Friction.velocity_scale must be > 0"),
    (pc.PIParams, {"Kp": -0.3}, ValueError, r"PIParams.Kp must be >= 0, got -0.3"),
    (pc.PIParams, {"Ki": math.nan}, ValueError, r"PIParams.Ki must be finite"),
    (pc.PIParams, {"Kp": True}, TypeError, r"PIParams.Kp must be a real number, got True"),
    (pc.PIParams, {"feedforward": 1}, TypeError, r"PIParams.feedforward must be True or False"),
    (pc.PIParams, {"robust_gain": -1.0}, ValueError, r"PIParams.robust_gain must be >= 0"),
    (pc.FilterParams, {"pole": 0.0}, ValueError, r"FilterParams.pole must be > 0"),
    (pc.FilterParams, {"gain": -1.0}, ValueError, r"FilterParams.gain must be > 0"),
    (pc.CompensatorParams, {"hidden": 0}, ValueError, r"CompensatorParams.hidden must be >= 1"),
    (pc.CompensatorParams, {"hidden": 8.0}, TypeError, r"CompensatorParams.hidden must be an int"),
    (pc.CompensatorParams, {"S": 0.0}, ValueError, r"CompensatorParams.S must be > 0"),
    (pc.CompensatorParams, {"Q": -9.0}, ValueError, r"CompensatorParams.Q must be > 0"),
    (pc.CompensatorParams, {"k": -0.002}, ValueError, r"CompensatorParams.k must be >= 0"),
    (pc.CompensatorParams, {"Kb": math.inf}, ValueError, r"CompensatorParams.Kb must be finite"),
    (pc.CompensatorParams, {"KZ1": -5.2}, ValueError, r"CompensatorParams.KZ1 must be >= 0"),
    (pc.CompensatorParams, {"ZM": -1.0}, ValueError, r"CompensatorParams.ZM must be >= 0"),
    (pc.CompensatorParams, {"delta": -0.01}, ValueError, r"CompensatorParams.delta must be >= 0"),
    (pc.CompensatorParams, {"use_nn": "yes"}, TypeError, r"CompensatorParams.use_nn must be True"),
    (pc.CompensatorParams, {"seed": -1}, ValueError, r"CompensatorParams.seed must be >= 0"),
    (pc.CompensatorParams, {"seed": 1.5}, TypeError, r"CompensatorParams.seed must be an integer"),
    (pc.PaperConfig, {"plant": pc.PIParams()}, TypeError, r"PaperConfig.plant must be a PlantPa"),
    (pc.PaperConfig, {"actuator": abs}, TypeError, r"PaperConfig.actuator must be a Nonlin"),
    (pc.PaperConfig, {"compensator": None}, TypeError, r"PaperConfig.compensator must be a Comp"),
]


@pytest.mark.parametrize("cls, kwargs, exc, match", BAD)
def test_bad_values(cls, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        cls(**kwargs)


@pytest.mark.parametrize("cls, kwargs, exc, match", BAD)
def test_replace_revalidates(cls, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        dataclasses.replace(cls(), **kwargs)


@pytest.mark.parametrize(
    "cls", [pc.PlantParams, pc.PIParams, pc.FilterParams, pc.CompensatorParams, pc.PaperConfig]
)
def test_unknown_keyword(cls):
    with pytest.raises(TypeError, match="unexpected keyword argument 'gian'"):
        cls(gian=1.0)
