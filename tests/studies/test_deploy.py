"""``pwlcomp deploy`` and ``pwlcomp export-c``: the files, the numbers, bad arguments."""

from __future__ import annotations

import json
import shutil

import pytest

import pwlcomp as pc
from pwlcomp.cli import main
from pwlcomp.export import compile_c
from pwlcomp.params.toml import load_config
from pwlcomp.studies.deploy import SETTINGS, deploy_study

PNG = b"\x89PNG\r\n\x1a\n"


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def study():
    return deploy_study(sample_times=(1e-3, 2e-3), duration=20.0)


def test_study_rows_and_verdicts(study):
    assert len(study["rows"]) == 2 * 2 * len(SETTINGS)
    rows = {(r["Ts"], r["reference"], r["settings"]): r for r in study["rows"]}
    # the targets for the designed settings, and the naive ones far above
    assert rows[1e-3, "sine", "designed"]["ratio"] <= 0.01
    assert rows[1e-3, "square", "designed"]["ratio"] <= 0.03
    assert rows[2e-3, "sine", "designed"]["ratio"] <= 0.03
    assert rows[2e-3, "square", "designed"]["ratio"] <= 0.06
    assert rows[1e-3, "sine", "as configured"]["ratio"] > 0.1
    assert study["largest_Ts"]["designed"] == 1e-3
    assert study["largest_Ts"]["as configured"] is None
    # chattering: the paper's delta at 1 ms moves u far more than the designed one
    assert rows[1e-3, "sine", "as configured"]["tv_u"] > 50 * rows[1e-3, "sine", "designed"][
        "tv_u"]
    assert all(r["bounded"] for r in study["rows"])


def test_cli_deploy_writes_the_files(capsys, tmp_path):
    out = tmp_path / "dep"
    status, text, err = _run(capsys, "deploy", "--Ts", "1e-3", "5e-3", "--duration", "5",
                             "--out", str(out), "--quiet")
    assert status == 0 and err == ""
    assert sorted(p.name for p in out.iterdir()) == ["deploy.json", "deploy.md", "deploy.png",
                                                     "recommended.toml"]
    doc = json.loads((out / "deploy.json").read_text())
    assert {r["settings"] for r in doc["rows"]} == set(SETTINGS)
    assert (out / "deploy.png").read_bytes()[:8] == PNG
    md = (out / "deploy.md").read_text()
    assert "## sine reference" in md and "What the network adds" in md
    rec = load_config(out / "recommended.toml")
    assert rec.sampling is not None and rec.sampling.Ts == doc["largest_Ts"]["designed"]
    assert "largest Ts with ratio <= 1 % (sine), designed: 0.001 s" in text


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_cli_export_c_from_a_config(capsys, tmp_path):
    cfg_file = tmp_path / "drive.toml"
    cfg_file.write_text(pc.dumps_config(pc.design_for_sampling(None, 1e-3)))
    status, text, err = _run(capsys, "export-c", "--config", str(cfg_file), "--out",
                             str(tmp_path / "c"))
    assert status == 0 and err == ""
    assert "apply its output 1 sample(s) later" in text
    compile_c(tmp_path / "c" / "pwlcomp_controller.c")


@pytest.mark.parametrize("argv, match", [
    (["deploy", "--Ts", "0"], "argument --Ts: must be a positive, finite number of seconds"),
    (["deploy", "--Ts", "nan"], "argument --Ts: must be a positive, finite number of seconds"),
    (["deploy", "--delay", "1.5"], "argument --delay: must be a whole number of samples"),
    (["deploy", "--delay", "-1"], "argument --delay: must be >= 0"),
    (["deploy", "--out", ""], "argument --out: must name a folder"),
    (["deploy", "--Ts", "0.003", "--duration", "1"],
     "duration = 1.0 is not a whole number of samples of Ts = 0.003"),
    (["deploy", "--Ts", "0.05", "--duration", "1"], "sampling.Ts = 0.05 is too long"),
    (["export-c", "--out", "{tmp}/c"], "argument --config: the configuration has no "
                                       r"\[sampling\] table"),
    (["export-c", "--config", "{cfg}", "--out", "/proc/nope/c"],
     "argument --out: cannot create folder"),
    (["export-c", "--config", "{cfg}", "--out", "{tmp}/c", "--mode", "pid"],
     "argument --mode: invalid choice"),
])
def test_cli_bad_arguments(capsys, tmp_path, argv, match):
    cfg_file = tmp_path / "drive.toml"
    cfg_file.write_text("[sampling]\nTs = 0.001\n")
    argv = [a.replace("{tmp}", str(tmp_path)).replace("{cfg}", str(cfg_file)) for a in argv]
    if argv[0] == "deploy" and "--out" not in argv:
        argv += ["--out", str(tmp_path / "d")]
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        status = exc.code
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    import re

    assert re.search(match, lines[0]), lines[0]


@pytest.mark.parametrize("kwargs, match", [
    # the second sample time does not divide the duration: refused before the first runs
    ({"sample_times": (1e-3, 3e-3), "duration": 0.01},
     "duration = 0.01 is not a whole number of samples of Ts = 0.003"),
    ({"references": "sine"}, r"references must be a non-empty sequence, got 'sine'"),
    ({"references": ()}, r"references must be a non-empty sequence, got \(\)"),
])
def test_study_refuses_bad_arguments_before_any_run(kwargs, match):
    lines = []
    with pytest.raises(ValueError, match=match):
        deploy_study(progress=lines.append, **kwargs)
    assert lines == []


def test_cli_deploy_takes_every_ts_once(capsys, tmp_path):
    out = tmp_path / "d"
    status = main(["deploy", "--Ts", "1e-3", "1e-3", "--Ts", "2e-3", "--duration", "0.01",
                   "--out", str(out), "--quiet"])
    assert status == 0
    rows = json.loads((out / "deploy.json").read_text())["rows"]
    assert sorted({r["Ts"] for r in rows}) == [1e-3, 2e-3]
    assert len(rows) == 2 * 2 * len(SETTINGS)          # Ts x reference x setting, once each


def test_study_runs_a_sample_time_given_twice_once():
    res = deploy_study(sample_times=(2e-3, 1e-3, 2e-3), duration=0.01, references=("sine",))
    assert [r["Ts"] for r in res["rows"]][::len(SETTINGS)] == [2e-3, 1e-3]
