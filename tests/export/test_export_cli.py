"""``pwlcomp export-c`` and ``pwlcomp export-fmu``: what they write, what they refuse.

Each refusal exits 2 with one line on stderr naming the argument; a warning is
one line and the export goes ahead. (Issue items 12, 13 and 19: a directory
where a file goes was moved aside with exit 0; the paper's delta at 1 ms was
exported without a word; ``--mode torque_loop`` was listed and refused; the
``--config`` help promised a default that always fails.)
"""

from __future__ import annotations

import os
import re
import shutil
import zipfile

import pytest

import pwlcomp as pc
from pwlcomp.cli import main
from pwlcomp.export import FMI_VERSIONS, PRECISIONS, compile_c
from pwlcomp.export.command import FMI_CHOICES, PRECISION_CHOICES

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")


@pytest.fixture
def configs(tmp_path):
    files = {"drive": pc.dumps_config(pc.design_for_sampling(None, 1e-3)),
             "paper_1ms": "[sampling]\nTs = 0.001\n",
             "no_delay": pc.dumps_config(pc.design_for_sampling(None, 1e-3, delay=0)),
             "no_sampling": "[plant]\nM = 0.02\n"}
    out = {}
    for name, text in files.items():
        out[name] = tmp_path / f"{name}.toml"
        out[name].write_text(text)
    return out


def _run(capsys, *argv):
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own usage errors and --help
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


def test_choices_are_the_api_s():
    assert PRECISION_CHOICES == PRECISIONS and FMI_CHOICES == FMI_VERSIONS


@pytest.mark.parametrize("command", ["export-c", "export-fmu"])
def test_help_says_a_sampling_table_is_required(capsys, command):
    status, out, _ = _run(capsys, command, "--help")
    text = " ".join(out.split())
    assert status == 0
    assert "a [sampling] table (required" in text and "default: the paper's values" not in text
    for table in ("[plant.friction]", "[torque_loop]", "[adaptive_inverse]", "[compensator]"):
        assert table in text
    assert "torque_loop or adaptive_inverse (the rival compensators)" in text
    assert "--precision {double,float32}" in text


def test_the_command_lists_export_fmu(capsys):
    assert "export-fmu" in _run(capsys, "--help")[1]


@needs_cc
@pytest.mark.parametrize("mode", ["torque_loop", "adaptive_inverse"])
@pytest.mark.parametrize("precision", ["double", "float32"])
def test_the_rivals_export(capsys, tmp_path, configs, mode, precision):
    status, out, err = _run(capsys, "export-c", "--config", configs["drive"], "--mode", mode,
                            "--precision", precision, "--out", tmp_path / "c")
    assert status == 0 and err == "" and f"mode {mode}, {precision}" in out
    header = (tmp_path / "c" / "pwlcomp_controller.h").read_text()
    real = "float" if precision == "float32" else "double"
    assert f"{real} pwlcomp_step(void *state, {real} w_d, {real} w, {real} T);" in header
    compile_c(tmp_path / "c" / "pwlcomp_controller.c")


def test_a_directory_where_a_file_goes_exits_2_and_is_left(capsys, tmp_path, configs):
    user = tmp_path / "e" / "pwlcomp_controller.h"
    user.mkdir(parents=True)
    status, out, err = _run(capsys, "export-c", "--config", configs["drive"], "--out",
                            tmp_path / "e")
    assert status == 2 and out == "" and len(err.splitlines()) == 1
    assert err.startswith("pwlcomp export-c: error: argument --out: ")
    assert f"{str(user)!r}: is a directory" in err
    assert user.is_dir() and sorted(os.listdir(tmp_path / "e")) == ["pwlcomp_controller.h"]


@pytest.mark.parametrize("command, out", [("export-c", "c"), ("export-fmu", "p.fmu")])
def test_the_paper_s_delta_at_1_ms_warns_on_stderr_and_exports(capsys, tmp_path, configs,
                                                               command, out):
    extra = ["--source-only"] if command == "export-fmu" else []
    status, text, err = _run(capsys, command, "--config", configs["paper_1ms"], "--out",
                             tmp_path / out, *extra)
    assert status == 0 and "wrote:" in text
    assert len(err.splitlines()) == 1 and err.startswith(f"pwlcomp {command}: warning: ")
    assert "29.1 times the critical value 1" in err and "design_for_sampling" in err
    assert (tmp_path / out).exists()


@pytest.mark.parametrize("argv, match", [
    (["export-c", "--config", "{drive}", "--out", "{tmp}/c", "--precision", "half"],
     "argument --precision: invalid choice: 'half'"),
    (["export-c", "--config", "{drive}", "--out", "{tmp}/f"], "argument --out: '.*f' is a file, "
                                                              "not a folder"),
    (["export-c", "--config", "{no_sampling}", "--out", "{tmp}/c"],
     r"argument --config: the configuration has no \[sampling\] table"),
    (["export-fmu", "--config", "{drive}", "--out", "{tmp}/x.fmu", "--fmi", "4"],
     "argument --fmi: must be 2 or 3 .*got '4'"),
    (["export-fmu", "--config", "{drive}", "--out", "{tmp}/x.fmu", "--precision", "single"],
     "argument --precision: invalid choice: 'single'"),
    (["export-fmu", "--config", "{drive}", "--out", "{tmp}/d.fmu"],
     "argument --out: '.*d.fmu' is a directory, not a .fmu file"),
    (["export-fmu", "--config", "{drive}", "--out", "{tmp}/x.zip"],
     r"argument --out: must name a \.fmu file"),
    (["export-fmu", "--config", "{drive}", "--out", "/proc/nope/x.fmu"],
     "argument --out: cannot create folder '/proc/nope'"),
    (["export-fmu", "--out", "{tmp}/x.fmu"],
     r"argument --config: the configuration has no \[sampling\] table"),
    (["export-fmu", "--config", "{no_delay}", "--out", "{tmp}/x.fmu"],
     r"argument --config: \[sampling\] delay must be >= 1 for an FMU"),
    (["export-fmu", "--config", "{drive}", "--out", ""], "argument --out: must name a path"),
])
def test_bad_arguments_exit_2_naming_the_argument(capsys, tmp_path, configs, argv, match):
    (tmp_path / "f").write_text("mine")
    (tmp_path / "d.fmu").mkdir()
    subs = {"{tmp}": str(tmp_path), **{f"{{{k}}}": str(v) for k, v in configs.items()}}
    for k, v in subs.items():
        argv = [a.replace(k, v) for a in argv]
    before = sorted(os.listdir(tmp_path))
    status, out, err = _run(capsys, *argv)
    assert status == 2 and len(err.splitlines()) == 1, err
    assert re.search(match, err), err
    assert sorted(os.listdir(tmp_path)) == before and (tmp_path / "f").read_text() == "mine"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_an_unwritable_folder_exits_2(capsys, tmp_path, configs):  # pragma: no cover
    (tmp_path / "ro").mkdir(mode=0o500)
    for command, out in (("export-c", tmp_path / "ro"), ("export-fmu", tmp_path / "ro" / "x.fmu")):
        status, _, err = _run(capsys, command, "--config", configs["drive"], "--out", out)
        assert status == 2 and "argument --out:" in err and "not writable" in err


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux's /proc")
@pytest.mark.parametrize("command, out", [("export-c", "/proc"), ("export-fmu", "/proc/x.fmu")])
def test_a_folder_nobody_can_write_exits_2_naming_the_target(capsys, configs, command, out):
    """/proc takes no new file, even from root (whom permissions do not stop)."""
    status, _, err = _run(capsys, command, "--config", configs["drive"], "--out", out,
                          *(["--source-only"] if command == "export-fmu" else []))
    assert status == 2 and len(err.splitlines()) == 1
    assert f"argument --out: cannot write {out!r}: " in err and ".tmp" not in err


@needs_cc
@pytest.mark.parametrize("fmi", ["2", "3"])
def test_export_fmu_writes_an_fmu_fmpy_validates(capsys, tmp_path, configs, fmi):
    fmpy_validation = pytest.importorskip("fmpy.validation")
    path = tmp_path / "sub" / "drive.fmu"
    status, out, err = _run(capsys, "export-fmu", "--config", configs["drive"], "--fmi", fmi,
                            "--out", path)
    assert status == 0 and err == "" and f"FMI {fmi}.0 Co-Simulation FMU" in out
    assert "its output after doStep(t_k) is u_k" in out
    assert fmpy_validation.validate_fmu(str(path)) == []
    assert any(n.startswith("binaries/") for n in zipfile.ZipFile(path).namelist())
