"""``pwlcomp identify``: the files it writes, and one line naming the problem for bad input."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.cli import main
from pwlcomp.identification import ActuatorFit
from pwlcomp.identification.log import read_log

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "identify_log.csv"
SIX_TOML = ROOT / "examples" / "six_segments.toml"


def _write_log(path, n=600, seed=0, u_range=(-2.0, 2.0), header="u,T", noise=0.01):
    rng = np.random.default_rng(seed)
    u = rng.uniform(*u_range, n)
    P = pc.PiecewiseLinear.from_paper()
    T = P(u) + noise * rng.standard_normal(n)
    path.write_text(header + "\n" + "".join(f"{a:.6f},{b:.6f}\n" for a, b in zip(u, T,
                                                                              strict=True)))
    return path


def _run(capsys, *argv):
    status = main(["identify", *map(str, argv)])
    out, err = capsys.readouterr()
    return status, out, err


def test_a_torque_log_gives_the_three_files(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv")
    status, out, err = _run(capsys, "--data", log, "--columns", "u,T", "--out", tmp_path / "o")
    assert status == 0, err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [
        "actuator.toml", "identify.json", "identify.png"]
    cfg = pc.load_config(tmp_path / "o" / "actuator.toml")  # --config takes it as it is
    assert cfg.plant == pc.PlantParams()  # no --config: no [plant] table, the default
    report = json.loads((tmp_path / "o" / "identify.json").read_text())
    fields = set(ActuatorFit.__dataclass_fields__)
    assert fields <= set(report)
    assert report["actuator"] == cfg.actuator.to_dict()
    assert report["segments"] == 4 and report["kind"] == "PiecewiseLinear"
    assert np.allclose(report["breakpoints"], (-0.6, 0.0, 0.7), atol=0.08)  # the issue's
    assert (tmp_path / "o" / "identify.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote:" in out
    assert all(line.startswith("pwlcomp identify: warning: ") for line in err.splitlines())


def test_the_example_log_both_ways(tmp_path, capsys):
    """examples/identify_log.csv: the six-segment servo, torque and speed columns."""
    six = pc.load_config(SIX_TOML)
    status, _, err = _run(capsys, "--data", EXAMPLE, "--columns", "u,T", "--out", tmp_path / "T")
    assert status == 0, err
    status, _, err = _run(capsys, "--data", EXAMPLE, "--columns", "u,w", "--config", SIX_TOML,
                          "--out", tmp_path / "w")
    assert status == 0, err
    assert "only P/B is identifiable" in err
    for sub, tol in (("T", 0.03), ("w", 0.03)):  # the "six" tolerance
        cfg = pc.load_config(tmp_path / sub / "actuator.toml")
        assert np.max(np.abs(np.array(cfg.actuator.breakpoints) - six.actuator.breakpoints)) < tol
    assert pc.load_config(tmp_path / "w" / "actuator.toml").plant == six.plant
    assert json.loads((tmp_path / "w" / "identify.json").read_text())["reconstruction"] == "zoh"


def test_the_example_log_is_small_and_reproducible():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_log", ROOT / "examples" /
                                                  "make_identify_log.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert EXAMPLE.stat().st_size < 200_000
    assert module.make_log() == EXAMPLE.read_text()


def test_read_log_with_roles(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("cmd,torque,x\n" + "".join(f"{k},{2 * k},z\n" for k in range(60)))
    log = read_log(path, "cmd,T=torque")
    assert log.names == {"u": "cmd", "T": "torque"}
    assert np.array_equal(log.T, 2 * log.u) and log.w is None


def _table(tmp_path):
    """Bad logs, each with the one line it must give (a regex after 'error: ')."""
    d = tmp_path
    rows = [f"{k / 30 - 1},{k / 40}\n" for k in range(60)]
    files = {  # the header is row 1, so the 41st data row is row 42
        "cell": "u,T\n" + "".join(rows[:40]) + "0.5,abc\n" + "".join(rows[40:]),
        "nan": "u,T\n" + "".join(rows[:40]) + "0.5,nan\n" + "".join(rows[40:]),
        "short": "u,T\n" + "".join(rows[:49]),
        "header": "u,torque\n" + "".join(rows),
        "empty": "",
        "sixty": "u,T\n" + "".join(rows),
    }
    for name, text in files.items():
        (d / f"{name}.csv").write_text(text)
    _write_log(d / "narrow.csv", u_range=(0.1, 0.6))
    _write_log(d / "good.csv")
    _write_log(d / "speed.csv", header="u,w")
    (d / "noplant.toml").write_text("[pi]\nKp = 0.3\n")
    return d


@pytest.mark.parametrize("args, message", [
    (["--data", "cell.csv", "--columns", "u,T"], r"cell\.csv: row 42, column 'T': not a number: "
                                                 r"'abc'$"),
    (["--data", "nan.csv", "--columns", "u,T"], r"nan\.csv: row 42, column 'T': 'nan' is not "
                                                r"finite"),
    (["--data", "short.csv", "--columns", "u,T"], r"short\.csv: 49 data row\(s\); a fit needs "
                                                  r"at least 50$"),
    (["--data", "header.csv", "--columns", "u,T"], r"header\.csv: column 'T' \(the torque\) is "
                                                   r"not in the header \(u, torque\)$"),
    (["--data", "empty.csv", "--columns", "u,T"], r"empty\.csv: the file is empty"),
    (["--data", "missing.csv", "--columns", "u,T"], r"missing\.csv: cannot read the log: No such"),
    (["--data", "narrow.csv", "--columns", "u,T"], r"narrow\.csv: column 'u': its range "
                                                   r"\[0\.1\d*, 0\.\d+\] covers no breakpoint"),
    (["--data", "speed.csv", "--columns", "u,w", "--config", SIX_TOML],
     r"argument --dt: a speed log \(column 'w'\) needs the sample time"),
    (["--data", "speed.csv", "--columns", "u,w", "--dt", "0.001"],
     r"argument --config: a speed log \(column 'w'\) needs the plant's M and B"),
    (["--data", "speed.csv", "--columns", "u,w", "--dt", "0.001", "--config", "noplant.toml"],
     r"argument --config: noplant\.toml has no \[plant\] table"),
    (["--data", "good.csv", "--columns", "u,T", "--config", "nofile.toml"],
     r"argument --config: nofile\.toml: cannot read config file"),
    (["--data", "speed.csv", "--columns", "u,T"], r"column 'T' \(the torque\) is not in the "
                                                  r"header \(u, w\)"),
    (["--data", "cell.csv", "--columns", "u"], r"argument --columns: must be two column names"),
    (["--data", "cell.csv", "--columns", "T,u"], r"argument --columns: 'T' must be the "
                                                 r"command's column"),
    (["--data", "sixty.csv", "--columns", "u,T", "--segments", "16"],
     r"argument --segments: segments = 16: the data cannot hold 15 breakpoint"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(_table(tmp_path))
    status, out, err = _run(capsys, *args, "--out", "out")
    assert status == 2
    assert len(err.splitlines()) == 1, err
    prefix = "pwlcomp identify: error: "
    assert err.startswith(prefix)
    assert re.search(message, err[len(prefix):].strip()), err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.parametrize("args, message", [
    (["--segments", "0"], r"argument --segments: must be in 1 \.\.\. 16, got '0'"),
    (["--segments", "x"], r"argument --segments: must be 'auto' or a whole number"),
    (["--dt", "-1"], r"argument --dt: must be a positive, finite number of seconds"),
    (["--max-segments", "99"], r"argument --max-segments: must be in 1 \.\.\. 16"),
    (["--reconstruct", "fft"], r"argument --reconstruct: invalid choice: 'fft'"),
])
def test_usage_errors_exit_2(tmp_path, capsys, args, message):
    log = _write_log(tmp_path / "log.csv")
    with pytest.raises(SystemExit) as info:
        main(["identify", "--data", str(log), "--columns", "u,T", "--out", str(tmp_path), *args])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1
    assert re.search(message, err), err


def test_a_failed_write_leaves_the_old_set(tmp_path, capsys, monkeypatch):
    """The three files are one set: an error while writing the last leaves the first two as
    they were (here: absent)."""
    from pwlcomp import _io

    log = _write_log(tmp_path / "log.csv")
    real = _io._stage

    def fail_on_png(path, data):
        if path.name == "identify.png":
            raise OSError(28, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(_io, "_stage", fail_on_png)
    status, _, err = _run(capsys, "--data", log, "--columns", "u,T", "--out", tmp_path / "o")
    assert status == 2 and "argument --out: cannot write into" in err
    assert list((tmp_path / "o").iterdir()) == []


def test_help_lists_identify(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "identify" in capsys.readouterr().out
