"""TOML configuration files: the example, round trips and every bad-input path."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import pwlcomp as pc
from pwlcomp.nonlinearity import Backlash, DeadZone, Saturation
from pwlcomp.params.toml import ConfigError, dumps_config, load_config, loads_config

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "paper.toml"


def test_example_config_is_the_papers_section_5():
    cfg = load_config(EXAMPLE)
    # the values printed in the paper's Section 5 (Eq. 51 and the text after it)
    assert (cfg.plant.M, cfg.plant.B) == (0.015, 0.951)
    assert (cfg.pi.Kp, cfg.pi.Ki) == (0.3, 1.1)
    assert cfg.actuator.slopes == (0.5, 0.7, 1.0, 2.0)        # m_l2, m_l1, m_r1, m_r2
    assert cfg.actuator.breakpoints == (-0.6, 0.0, 0.7)       # u_l, 0, u_r
    c = cfg.compensator
    assert (c.hidden, c.S, c.Q, c.k, c.Kb) == (8, 8.0, 9.0, 0.002, 0.4)
    assert (c.KZ1, c.KZ2, c.KZ3) == (5.2, 3.5, 5.8)
    assert cfg.filter.pole == 100.0
    # ... and it is the library's default, every field included
    assert cfg == pc.PaperConfig()


def test_missing_tables_and_keys_keep_the_papers_values():
    cfg = loads_config("[pi]\nKp = 0.6\n")
    assert cfg.pi.Kp == 0.6 and cfg.pi.Ki == 1.1
    assert cfg.plant == pc.PlantParams() and cfg.actuator == pc.PaperConfig().actuator
    assert loads_config("") == pc.PaperConfig()


def test_integer_is_accepted_for_a_float():
    cfg = loads_config("[compensator]\nKb = 4\n[plant]\nB = 1\n")
    assert cfg.compensator.Kb == 4.0 and isinstance(cfg.compensator.Kb, float)
    assert cfg.plant.B == 1.0


@pytest.mark.parametrize(
    "actuator",
    [
        pc.PiecewiseLinear((-1.0, 0.5), (0.3, 1.0, 1.7)),
        DeadZone(-0.1, 0.2, slope_right=1.5),
        Saturation(-0.8, 0.9),
        Backlash(0.1, slope=1.2),
    ],
)
def test_round_trip_through_toml(actuator):
    base = pc.PaperConfig()
    cfg = dataclasses.replace(
        base,
        plant=pc.PlantParams(M=0.02, B=0.5, friction=pc.Friction(coulomb=0.05)),
        pi=dataclasses.replace(base.pi, Kp=0.9, feedforward=True),
        filter=pc.FilterParams(pole=50.0, gain=50.0),
        actuator=actuator,
        compensator=dataclasses.replace(base.compensator, Kb=3.0, use_nn=False, seed=7),
    )
    assert loads_config(dumps_config(cfg)) == cfg


def test_actuator_kind_selects_the_model():
    cfg = loads_config('[actuator]\nkind = "DeadZone"\nleft = -0.1\nright = 0.2\n')
    assert cfg.actuator == DeadZone(-0.1, 0.2)


@pytest.mark.parametrize(
    ("text", "key", "match"),
    [
        ("[pi]\nKq = 1\n", "pi.Kq", "unknown key; allowed: Ki, Kp"),
        ("[pid]\nKp = 1\n", "pid", "unknown table"),
        ("Kp = 1\n", "Kp", "unknown top-level key"),
        ("pi = 3\n", "pi", "must be a table"),
        ("[pi]\nKp = -1\n", "pi.Kp", "must be >= 0, got -1"),
        ("[pi]\nKp = true\n", "pi.Kp", "must be a real number"),
        ("[pi]\nKp = \"0.3\"\n", "pi.Kp", "must be a real number"),
        ("[pi]\nfeedforward = 1\n", "pi.feedforward", "must be True or False"),
        ("[plant]\nM = nan\n", "plant.M", "must be finite"),
        ("[plant]\nM = inf\n", "plant.M", "must be finite"),
        ("[plant]\nM = 0\n", "plant.M", "must be > 0"),
        ("[plant]\nfriction = 3\n", "plant.friction", "must be a table"),
        ("[plant.friction]\ncoulomb = -1\n", "plant.friction.coulomb", "must be >= 0"),
        ("[plant.friction]\nstiction = 1\n", "plant.friction.stiction", "unknown key"),
        ("[filter]\npole = [1]\n", "filter.pole", "must be a real number"),
        ("[filter.sub]\nx = 1\n", "filter.sub", "unknown key"),
        ("[compensator]\nhidden = 2.5\n", "compensator.hidden", "must be an integer"),
        ("[compensator]\nhidden = 0\n", "compensator.hidden", "must be >= 1"),
        ("[actuator]\nslopes = [1, 2]\n", "actuator.breakpoints", "missing"),
        ("[actuator]\nbreakpoints = [0]\n", "actuator.slopes", "missing"),
        ("[actuator]\nbreakpoints = [0]\nslopes = [1, -2]\n", "actuator.slopes[1]",
         "must be > 0"),
        ("[actuator]\nbreakpoints = [0, 0]\nslopes = [1, 2, 3]\n", "actuator.breakpoints",
         "strictly increasing"),
        ("[actuator]\nbreakpoints = [0]\nslopes = [1]\n", "actuator.slopes",
         r"len\(breakpoints\) \+ 1"),
        ("[actuator]\nbreakpoints = \"a\"\nslopes = [1]\n", "actuator.breakpoints",
         "sequence of numbers"),
        ("[actuator]\nbreakpoints = [nan]\nslopes = [1, 1]\n", "actuator.breakpoints[0]",
         "must be finite"),
        ("[actuator]\nkind = \"Hysteresis\"\n", "actuator.kind", "unknown actuator kind"),
        ("[actuator]\nkind = \"Saturation\"\nlower = -1\nupper = 1\ngain = 2\n",
         "actuator.gain", "unknown key for kind 'Saturation'"),
        ("[actuator]\nkind = \"DeadZone\"\nleft = 0.1\nright = 0.2\n", "actuator.left",
         "must be < 0"),
    ],
)
def test_bad_value_names_file_and_key(tmp_path, text, key, match):
    path = tmp_path / "my.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=match) as info:
        load_config(path)
    err = info.value
    assert err.key == key and err.path == str(path)
    assert str(err).startswith(f"{path}: {key}: ")
    assert "\n" not in str(err)


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match="cannot read config file: No such file") as info:
        load_config(path)
    assert info.value.key is None and str(info.value).startswith(str(path))


def test_folder_instead_of_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path)


def test_malformed_toml_names_the_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[pi]\nKp = \n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"bad\.toml: malformed TOML: .*line 2"):
        load_config(path)


def test_not_utf8(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(b"# \xe9\n[pi]\nKp = 1\n")
    with pytest.raises(ConfigError, match="not UTF-8 text"):
        load_config(path)


def test_config_error_is_a_value_error():
    with pytest.raises(ValueError, match=r"<string>: pi\.Kp: must be >= 0"):
        loads_config("[pi]\nKp = -3\n")


def test_dumps_refuses_non_config():
    with pytest.raises(TypeError, match="config must be a PaperConfig"):
        dumps_config({"plant": {}})


def test_byte_order_mark_is_accepted(tmp_path):
    # editors on some systems save UTF-8 with a BOM; the file is still the same TOML
    p = tmp_path / "bom.toml"
    p.write_bytes("\ufeff[plant]\nM = 0.02\n".encode("utf-8"))
    assert load_config(p).plant.M == 0.02
