"""The ``pwlcomp`` command: each subcommand, each bad-input path, the JSON schemas."""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp._io import to_jsonable
from pwlcomp.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "paper.toml"
PNG = b"\x89PNG\r\n\x1a\n"


def _run(capsys, *argv):
    """``(status, stdout, stderr)`` of the command run in-process."""
    try:
        status = main(list(argv))
    except SystemExit as exc:  # argparse's usage errors and --help
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


def _strict_json(text):
    def bad(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=bad)


def _one_error_line(err, *needles):
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and "error:" in lines[0]
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


# ---------------------------------------------------------------------------
# help
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("sub", [[], ["reproduce"], ["simulate"], ["analyze"]])
def test_help_everywhere(capsys, sub):
    status, out, err = _run(capsys, *sub, "--help")
    assert status == 0 and err == ""
    assert out.startswith(f"usage: pwlcomp{' ' + sub[0] if sub else ''}")
    assert "exit status" in out


def test_the_cli_page_has_every_subcommand():
    """docs/cli.rst shows each subcommand's --help (it once said "five" and had no bench),
    in the order of ``pwlcomp --help``."""
    from pwlcomp.cli.parser import build_parser

    parser = build_parser()
    subs = next(a for a in parser._actions if a.dest == "command").choices
    page = (ROOT / "docs" / "cli.rst").read_text(encoding="utf-8")
    shown = [line.split("::", 1)[1].strip() for line in page.splitlines()
             if line.startswith(".. pwlcomp-cli-help::") and line.split("::", 1)[1].strip()]
    assert shown == list(subs)
    words = {5: "five", 6: "six", 7: "seven", 8: "eight", 9: "nine", 10: "ten"}
    assert f"has {words[len(subs)]} subcommands" in page


def test_python_m_pwlcomp_is_the_same_command():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "pwlcomp", "simulate", "--help"], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "--mode {linear,pwl,inverse,nn,torque_loop," in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "pwlcomp", "simulate", "--duration", "-1"],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    _one_error_line(proc.stderr, "argument --duration")


def test_the_command_exits_with_its_output_whole_and_its_atexit_handlers_run(tmp_path):
    # run() leaves through os._exit (no interpreter teardown): what must survive it is the
    # output (flushed), the status, and the atexit handlers (run first); and the imports it
    # froze (gc.freeze, only in the command's own process) are seen by that handler
    mark = tmp_path / "atexit.txt"
    code = ("import atexit, gc, sys; import pwlcomp.cli as c; "
            f"atexit.register(lambda: open({str(mark)!r}, 'w').write(str(gc.get_freeze_count()))); "
            "sys.argv = ['pwlcomp', 'simulate', '--json', '--mode', 'linear', '--duration', "
            "'0.5']; c.run()")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["mode"] == "linear"  # the whole JSON, flushed
    assert int(mark.read_text()) > 10_000  # the handler ran, after python-control was frozen


def test_main_in_process_freezes_nothing(capsys):
    # a caller of main() (this test session) keeps its collector as it was: frozen objects
    # are never freed
    before = gc.get_freeze_count()
    status, _, _ = _run(capsys, "simulate", "--mode", "linear", "--duration", "0.5")
    assert status == 0 and gc.get_freeze_count() == before


def test_the_frozen_import_runs_under_the_interrupt_handlers(capsys, monkeypatch):
    # python-control takes 1-3 s to import: a SIGTERM then must already be Ctrl-C (exit
    # 130), not the default death (-15, no word; a CI run under load saw it)
    import signal

    import pwlcomp.cli as cli

    seen = []
    monkeypatch.setattr(cli, "_FREEZE_IMPORTS", True)
    monkeypatch.setattr(cli, "_import_frozen",
                        lambda: seen.append(signal.getsignal(signal.SIGTERM)))
    status, _, _ = _run(capsys, "simulate", "--mode", "linear", "--duration", "0.5")
    assert status == 0 and seen == [cli._interrupt]


def test_version(capsys):
    status, out, _ = _run(capsys, "--version")
    assert status == 0 and out.strip() == f"pwlcomp {pc.__version__}"


# ---------------------------------------------------------------------------
# usage errors: exit 2, one line naming the argument
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        ([], ["required", "COMMAND"]),
        (["fly"], ["argument COMMAND", "invalid choice: 'fly'"]),
        (["simulate", "--duration", "-1"], ["argument --duration", "positive, finite"]),
        (["simulate", "--duration", "0"], ["argument --duration", "got '0'"]),
        (["simulate", "--duration", "nan"], ["argument --duration", "got 'nan'"]),
        (["simulate", "--duration", "inf"], ["argument --duration", "got 'inf'"]),
        (["simulate", "--duration", "ten"], ["argument --duration", "number of seconds"]),
        (["reproduce", "--duration", "-5"], ["argument --duration"]),
        (["simulate", "--mode", "pid"], ["argument --mode", "invalid choice: 'pid'"]),
        (["simulate", "--reference", "ramp"], ["argument --reference", "'ramp'"]),
        (["simulate", "--backend", "gpu"], ["argument --backend", "'gpu'"]),
        (["simulate", "--plot", "out.xyz"], ["argument --plot", "unsupported figure type"]),
        (["analyze", "--plot", "out"], ["argument --plot", "needs a file extension"]),
        (["simulate", "--bogus"], ["unrecognized arguments: --bogus"]),
        (["analyze", "--mode", "nn"], ["unrecognized arguments: --mode nn"]),
    ],
)
def test_usage_errors(capsys, argv, needles):
    status, out, err = _run(capsys, *argv)
    assert status == 2 and out == ""
    _one_error_line(err, *needles)


@pytest.mark.parametrize(
    ("text", "key"),
    [("[pi]\nKp = -1\n", "pi.Kp"), ("[plant]\nmass = 1\n", "plant.mass"),
     ("[actuator]\nbreakpoints = [0]\nslopes = [1, 0]\n", "actuator.slopes[1]"),
     ("[extra]\n", "extra")],
)
@pytest.mark.parametrize("sub", ["simulate", "analyze", "reproduce"])
def test_config_errors_name_file_and_key(capsys, tmp_path, text, key, sub):
    path = tmp_path / "cfg.toml"
    path.write_text(text, encoding="utf-8")
    extra = ["--out", str(tmp_path / "o")] if sub == "reproduce" else ["--json"]
    status, out, err = _run(capsys, sub, "--config", str(path), *extra)
    assert status == 2 and out == ""
    _one_error_line(err, f"pwlcomp {sub}: error: argument --config: {path}: {key}:")
    assert not (tmp_path / "o").exists()  # nothing is written for a bad config


@pytest.mark.parametrize(("name", "content", "needle"),
                         [("missing.toml", None, "No such file"),
                          ("broken.toml", "[pi\n", "malformed TOML")])
def test_unreadable_config(capsys, tmp_path, name, content, needle):
    path = tmp_path / name
    if content is not None:
        path.write_text(content, encoding="utf-8")
    status, _, err = _run(capsys, "analyze", "--config", str(path))
    assert status == 2
    _one_error_line(err, str(path), needle)


def test_output_folder_that_cannot_be_created(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x", encoding="utf-8")
    status, out, err = _run(capsys, "reproduce", "--duration", "1", "--out",
                            str(blocker / "results"))
    assert status == 2 and out == ""
    _one_error_line(err, "argument --out: cannot create folder", str(blocker / "results"))
    status, _, err = _run(capsys, "simulate", "--duration", "1", "--plot",
                          str(blocker / "fig.png"))
    assert status == 2
    _one_error_line(err, "argument --plot: cannot create folder")


def test_library_value_error_becomes_one_line(capsys, tmp_path):
    # a sampled run whose duration is no whole number of samples: refused by sample_grid
    cfg = tmp_path / "drive.toml"
    cfg.write_text("[sampling]\nTs = 0.003\n")
    status, out, err = _run(capsys, "simulate", "--config", str(cfg), "--duration", "1")
    assert status == 2 and out == ""
    _one_error_line(err, "pwlcomp simulate: error:",
                    "duration = 1.0 is not a whole number of samples of Ts = 0.003")


@pytest.mark.parametrize("command", ["simulate", "reproduce"])
def test_a_duration_shorter_than_the_output_step_names_the_argument(capsys, tmp_path, command):
    extra = ["--out", str(tmp_path / "r")] if command == "reproduce" else []
    status, out, err = _run(capsys, command, "--duration", "0.005", *extra)
    assert status == 2 and out == ""
    _one_error_line(err, f"pwlcomp {command}: error: argument --duration: must be at least "
                    "the output step 0.01 s, got 0.005")
    assert not (tmp_path / "r").exists()      # refused before the folder is made


def test_simulation_failure_exits_1(capsys, monkeypatch):
    def fail(*args, **kwargs):
        raise pc.SimulationError("nn", 1.25, "step size became too small")

    monkeypatch.setattr(sys.modules["pwlcomp.simulation.driver"], "simulate", fail)
    status, out, err = _run(capsys, "simulate", "--duration", "2")
    assert status == 1 and out == ""
    _one_error_line(err, "simulation of mode 'nn' failed at t = 1.25 s",
                    "step size became too small")


# ---------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------
def test_simulate_json_schema(capsys):
    status, out, err = _run(capsys, "simulate", "--mode", "pwl", "--reference", "square",
                            "--duration", "3", "--json")
    assert status == 0 and err == ""
    doc = _strict_json(out)
    assert set(doc) == {"mode", "reference", "duration", "method", "metrics"}
    assert (doc["mode"], doc["reference"], doc["duration"]) == ("pwl", "square", 3.0)
    assert doc["method"] == "auto"  # simulate's default (the fused backend's compiled BDF)
    assert set(doc["metrics"]) == {"rms_error", "max_error", "rms_deviation",
                                   "max_deviation", "rms_actuator_deviation"}
    # "against mode linear": the same numbers as metrics() with the linear baseline
    cfg = pc.PaperConfig()
    want = pc.metrics(pc.simulate(cfg, "pwl", "square", 3.0),
                      pc.simulate(cfg, "linear", "square", 3.0))
    assert doc["metrics"] == pytest.approx(want, rel=1e-6, abs=1e-9)
    assert doc["metrics"]["rms_deviation"] > 0  # the square wave reaches the outer segments


def test_simulate_linear_deviates_from_itself_by_nothing(capsys):
    status, out, _ = _run(capsys, "simulate", "--mode", "linear", "--duration", "1", "--json")
    m = _strict_json(out)["metrics"]
    assert status == 0
    assert m["rms_deviation"] == m["max_deviation"] == m["rms_actuator_deviation"] == 0.0


def test_simulate_text_and_plot(capsys, tmp_path):
    plot = tmp_path / "figs" / "run.png"
    status, out, err = _run(capsys, "simulate", "--mode", "nn", "--duration", "2",
                            "--config", str(EXAMPLE), "--plot", str(plot))
    assert status == 0 and err == ""
    assert "mode nn, reference sine, 2 s" in out and "rms_deviation" in out
    assert f"wrote: {plot}" in out
    assert plot.read_bytes()[:8] == PNG


# ---------------------------------------------------------------------------
# analyze
# ---------------------------------------------------------------------------
def test_analyze_json_poles_are_the_characteristic_roots(capsys):
    status, out, err = _run(capsys, "analyze", "--config", str(EXAMPLE), "--json")
    assert status == 0 and err == ""
    doc = _strict_json(out)
    assert {"segments", "theorem2"} <= set(doc)
    M, B, Kp, Ki = 0.015, 0.951, 0.3, 1.1  # the example file's values
    assert [s["slope"] for s in doc["segments"]] == [0.5, 0.7, 1.0, 2.0]
    for seg in doc["segments"]:
        assert {"slope", "poles", "gain_margin", "phase_margin_deg", "bandwidth", "damping",
                "step"} <= set(seg)
        m = seg["slope"]
        want = np.sort_complex(np.roots([M, B + Kp * m, Ki * m]))
        got = np.sort_complex(np.array([complex(re, im) for re, im in seg["poles"]]))
        np.testing.assert_allclose(got, want, rtol=1e-6)
        assert seg["gain_margin"] is None  # infinite: the phase never reaches -180°
        assert 90 < seg["phase_margin_deg"] < 180
        assert seg["bandwidth"] > 0
    assert [s["u_low"] for s in doc["segments"]] == [None, -0.6, 0.0, 0.7]  # -inf -> null
    th = doc["theorem2"]
    assert [c["holds"] for c in th["conditions"]] == [True, True, True]
    assert th["bound_T_tilde"] > 0 and th["bound_Z_tilde"] > 0


def test_analyze_text_plot_and_warnings(capsys, tmp_path):
    cfg = tmp_path / "weak.toml"
    cfg.write_text("[compensator]\nKZ1 = 1.0\nKZ2 = 0.5\n", encoding="utf-8")
    plot = tmp_path / "bode.png"
    status, out, err = _run(capsys, "analyze", "--config", str(cfg), "--plot", str(plot))
    assert status == 0
    lines = err.splitlines()
    assert len(lines) == 2 and all(ln.startswith("pwlcomp analyze: warning:") for ln in lines)
    assert "K_Z1 > sqrt(L)" in lines[0] and "K_Z2 > 1" in lines[1]
    assert "VIOLATED" in out and "-0.8888" in out  # slope 1: the slow pole
    assert plot.read_bytes()[:8] == PNG


def test_analyze_json_sector_and_limit_cycles_of_the_paper(capsys):
    status, out, err = _run(capsys, "analyze", "--json")
    assert status == 0 and err == ""
    doc = _strict_json(out)  # every number JSON-safe: inf / nan are null
    s = doc["sector"]
    assert {"m_min", "m_max", "circle", "popov", "guaranteed_sector"} <= set(s)
    assert (s["m_min"], s["m_max"]) == (0.5, 2.0)
    assert s["circle"]["holds"] is True and s["popov"]["holds"] is True
    assert s["guaranteed_sector"] == {"lower": 0.5, "upper": None, "lower_open": False}
    lc = doc["limit_cycles"]
    assert lc["predicted"] == [] and lc["phase_crossovers"] == []
    assert -90.0 <= lc["phase_range_deg"][0] and lc["phase_range_deg"][1] < 0.0
    assert "never -180°" in lc["note"]


def _analyze_config(capsys, tmp_path, toml, *extra):
    path = tmp_path / "cfg.toml"
    path.write_text(toml, encoding="utf-8")
    status, out, err = _run(capsys, "analyze", "--config", str(path), *extra)
    assert status == 0 and err == "", err
    return out


def test_analyze_a_backlash_loop_that_limit_cycles(capsys, tmp_path):
    # a frictionless inertia with gear play: no sector, one stable cycle
    toml = '[plant]\nB = 0.0\n[actuator]\nkind = "Backlash"\nwidth = 0.2\n'
    doc = _strict_json(_analyze_config(capsys, tmp_path, toml, "--json"))
    s = doc["sector"]
    assert s["m_min"] is None and s["m_max"] is None and s["static"] is False
    assert s["circle"]["holds"] is None and "has memory" in s["circle"]["reason"]
    assert s["guaranteed_sector"] is None
    (cyc,) = doc["limit_cycles"]["predicted"]
    assert cyc["stable"] is True
    assert cyc["amplitude"] == pytest.approx(0.1227, abs=1e-4)
    assert cyc["frequency"] == pytest.approx(5.528, abs=1e-3)
    text = _analyze_config(capsys, tmp_path, toml)
    assert "sector: none (Backlash has memory" in text
    assert "A = 0.1227 around 0, w = 5.528 rad/s (period 1.137 s): stable" in text


@pytest.mark.parametrize("toml, circle, popov, guaranteed, words", [
    # a heavy plant with a slow proportional part: Re G(0) = (Kp B - Ki M)/B² << 0,
    # the circle fails on [0.5, 2] while Popov's multiplier proves it
    ("[plant]\nM = 1.0\nB = 0.1\n[pi]\nKp = 0.01\n", False, True,
     {"lower": 0.5, "upper": None, "lower_open": False},
     ["circle criterion: fails on [0.5, 2]", "Popov criterion: holds on [0.5, 2] (q = "]),
    ('[actuator]\nkind = "DeadZone"\nleft = -0.15\nright = 0.2\n', None, False, None,
     ["circle criterion: does not apply", "every PI state in it is an equilibrium"]),
    ('[actuator]\nkind = "Saturation"\nlower = -0.5\nupper = 0.5\n', None, True,
     {"lower": 0.0, "upper": None, "lower_open": True},
     ["guaranteed globally stable for every static map in (0, inf)"]),
], ids=["circle_fails", "dead_zone", "saturation"])
def test_analyze_sector_verdicts(capsys, tmp_path, toml, circle, popov, guaranteed, words):
    doc = _strict_json(_analyze_config(capsys, tmp_path, toml, "--json"))
    s = doc["sector"]
    assert s["circle"]["holds"] is circle and s["popov"]["holds"] is popov
    assert s["guaranteed_sector"] == guaranteed
    assert doc["limit_cycles"]["predicted"] == []
    text = _analyze_config(capsys, tmp_path, toml)
    for w in words:
        assert w in text


# ---------------------------------------------------------------------------
# reproduce
# ---------------------------------------------------------------------------
def test_reproduce_writes_everything(capsys, tmp_path):
    out_dir = tmp_path / "deep" / "results"
    status, out, err = _run(capsys, "reproduce", "--duration", "4", "--out", str(out_dir))
    assert status == 0
    files = sorted(p.name for p in out_dir.iterdir())
    assert files == sorted([f"fig{n}{p}.png" for n in (6, 7, 8) for p in "ab"]
                           + ["fig_beyond.png", "fig_faults.png", "metrics.json", "report.md"])
    for name in files:
        assert f"  {out_dir / name}" in out  # the paths written
    assert "reference mode" in out and "claim 6:" in out
    progress = err.splitlines()
    assert len(progress) > 10 and all(ln.startswith("pwlcomp reproduce: ") for ln in progress)
    doc = _strict_json((out_dir / "metrics.json").read_text(encoding="utf-8"))
    assert doc["config"] == to_jsonable(pc.PaperConfig().to_dict())
    for run in doc["runs"]:
        assert {"reference", "mode", "rms_error", "max_error", "rms_deviation",
                "max_deviation", "rms_actuator_deviation"} <= set(run)
    for claim in doc["claims"]:
        assert isinstance(claim["claim"], str) and claim["measured"]
        assert claim["holds"] in (True, False)
    report = (out_dir / "report.md").read_text(encoding="utf-8")
    assert report.startswith("# pwlcomp reproduction report")


def test_reproduce_quiet(capsys, tmp_path):
    status, _, err = _run(capsys, "reproduce", "--duration", "0.5", "--quiet",
                          "--out", str(tmp_path))
    # no progress lines; warnings still show (0.5 s is too short to judge the claims)
    assert status == 0
    assert [ln.startswith("pwlcomp reproduce: warning: ") for ln in err.splitlines()] == [True]


# ---------------------------------------------------------------------------
# --method: any solve_ivp method, passed through to simulate
# ---------------------------------------------------------------------------
def test_method_gets_a_stiff_loop_through(capsys, tmp_path):
    """M = 1e-9: LSODA gives up on the linear baseline (exit 1, naming --method); Radau
    gets through, and the JSON says which method ran."""
    path = tmp_path / "light.toml"
    path.write_text("[plant]\nM = 1e-9\n", encoding="utf-8")
    status, out, err = _run(capsys, "simulate", "--config", str(path), "--duration", "1",
                            "--method", "Radau", "--json")
    assert status == 0 and err == ""
    doc = _strict_json(out)
    assert doc["method"] == "Radau" and doc["metrics"]["rms_deviation"] < 1e-4


def test_reproduce_passes_method_through(capsys, tmp_path, monkeypatch):
    from pwlcomp.reproduction import runs

    seen, real = set(), runs.simulate

    def spy(*args, **kwargs):
        seen.add(kwargs.get("method"))
        return real(*args, **kwargs)

    monkeypatch.setattr(runs, "simulate", spy)
    # every run in this process (the spy does not see into worker processes)
    monkeypatch.setattr(runs, "local_pool", lambda workers=None: None)
    out_dir = tmp_path / "r"
    status, _, err = _run(capsys, "reproduce", "--duration", "0.5", "--method", "BDF",
                          "--out", str(out_dir))
    assert status == 0 and "method BDF" in err.splitlines()[0]
    assert seen == {"BDF"}  # every run of the reproduction
    doc = _strict_json((out_dir / "metrics.json").read_text(encoding="utf-8"))
    assert doc["run_settings"]["method"] == "BDF"
    assert "method BDF" in (out_dir / "report.md").read_text(encoding="utf-8")
