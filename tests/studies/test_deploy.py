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


# ---------------------------------------------------------------------------
# issue 20: items 1, 2, 3, 4, 5 and 18 (deploy)
# ---------------------------------------------------------------------------
def _pwlcomp_warnings(record):
    return [str(w.message) for w in record if issubclass(w.category, pc.PwlcompWarning)]


def test_nothing_to_compensate_is_not_judged_and_said_once():
    """Item 2: 1 ms of sin t never leaves the unit-slope segment (PI alone deviates by 0):
    0/0 used to count as meeting 1 %, and recommended.toml was written."""
    with pytest.warns(pc.PwlcompWarning) as record:
        res = deploy_study(sample_times=(1e-3,), duration=1e-3)
    said = [m for m in _pwlcomp_warnings(record) if "not judged" in m]
    assert len(said) == 1
    assert said[0].startswith("8 of 8 rows are not judged") and "MIN_DEVIATION = 0.001" in said[0]
    assert all(r["ratio"] is None and r["not_judged"].startswith("PI alone deviates")
               for r in res["rows"])
    assert set(res["largest_Ts"].values()) == {None}
    from pwlcomp.studies.deploy import recommended_config

    assert recommended_config(res) is None


def test_cli_second_run_removes_the_first_runs_recommended_toml(capsys, tmp_path):
    """Item 3: a run that meets no target, into a folder holding an earlier run's set
    (recommended.toml included), leaves the new set only; other files stay."""
    out = tmp_path / "d"
    out.mkdir()
    for name in ("deploy.md", "deploy.json", "deploy.png", "recommended.toml"):
        (out / name).write_text("earlier run")
    (out / "mine.txt").write_text("not deploy's")
    status, text, err = _run(capsys, "deploy", "--Ts", "1e-3", "--duration", "1e-3",
                             "--out", str(out), "--quiet")
    assert status == 0
    assert sorted(p.name for p in out.iterdir()) == ["deploy.json", "deploy.md", "deploy.png",
                                                     "mine.txt"]
    assert f"removed (a previous run's, which this run does not make):\n  {out}/" \
           "recommended.toml" in text
    assert (out / "deploy.png").read_bytes()[:8] == PNG
    assert len(err.strip().splitlines()) == 1 and "not judged" in err  # said once


DRIVE = ("[sampling]\nTs = 1e-3\ndelay = 3\nmethod = \"capped\"\nw_quantum = 1e-3\n"
         "T_quantum = 2e-3\n")


def test_study_uses_the_configurations_drive():
    """Item 4: delay 3, the capped method and the quanta of [sampling] were ignored (delay 1,
    euler, exact measurements were run and recommended)."""
    from pwlcomp.params.toml import loads_config
    from pwlcomp.studies.deploy import recommended_config

    cfg = loads_config(DRIVE)
    res = deploy_study(cfg, sample_times=(2e-3,), duration=20.0, references=("sine",))
    assert res["delay"] == 3
    assert res["drive"] == {"delay": 3, "method": "capped", "w_quantum": 1e-3,
                            "T_quantum": 2e-3}
    assert res["quanta"] == [1e-3, 2e-3]          # the configuration's, not QUANTA
    rows = {r["settings"]: r for r in res["rows"]}
    # capped keeps the configured gains: delta is the configuration's in every setting
    assert {r["delta"] for r in rows.values()} == {cfg.compensator.delta}
    fake = dict(res, largest_Ts={"designed": 2e-3})
    rec = recommended_config(fake, cfg)
    assert rec.sampling == pc.SamplingParams(2e-3, 3, 1e-3, 2e-3, "capped")
    with pytest.raises(ValueError, match=r"delay = 1 conflicts with the configuration's "
                       r"sampling\.delay = 3; leave delay out"):
        deploy_study(cfg, sample_times=(2e-3,), delay=1, duration=0.01)


def test_cli_delay_conflicting_with_the_file(capsys, tmp_path):
    cfg_file = tmp_path / "drive.toml"
    cfg_file.write_text(DRIVE)
    status, out, err = _run(capsys, "deploy", "--config", str(cfg_file), "--delay", "1",
                            "--out", str(tmp_path / "d"))
    assert status == 2 and out == ""
    assert err.strip() == (f"pwlcomp deploy: error: argument --delay: 1 conflicts with "
                           f"[sampling] delay = 3 of {cfg_file}; leave --delay out to use the "
                           "file's, or change the file")


@pytest.mark.filterwarnings("ignore:.*rows are not judged")
def test_study_says_a_designed_configurations_delta_is_kept():
    """Item 5: deploy of an already-designed configuration (delta 0.448 from 1 ms) at
    0.1 ms kept delta 0.448 without a word, where the rule gives 0.042."""
    designed = pc.design_for_sampling(None, 1e-3)
    with pytest.warns(pc.PwlcompWarning, match=r"designed for Ts = 0\.001 s \(its delta = "
                      r"0\.448 .*keep that delta at Ts = 0\.0001 s, where the rule gives "
                      r"0\.0417: design_for_sampling never lowers delta"):
        res = deploy_study(designed, sample_times=(1e-4,), duration=0.05,
                           references=("sine",))
    assert res["delta_kept"] == [{"Ts": 1e-4, "delta": pytest.approx(0.448, abs=5e-4),
                                  "rule_delta": pytest.approx(0.0417, abs=5e-5)}]
    from pwlcomp.studies.deploy import deploy_markdown

    assert "At Ts = 0.0001 s the designed δ is the configuration's 0.448, not the rule's " \
           "0.0417" in deploy_markdown(res)
    # the continuous design (the paper's) at the default sample times: nothing kept
    paper = deploy_study(sample_times=(1e-4,), duration=0.05, references=("sine",))
    assert paper["delta_kept"] == []


@pytest.mark.filterwarnings("ignore:.*rows are not judged")
def test_tiny_sample_time_rows_are_not_marked_unbounded():
    """Item 1: at Ts = 2e-6 the linear bound is unknown; every row said "bounded: no"."""
    res = deploy_study(sample_times=(2e-6,), duration=4e-3, references=("sine",))
    assert {r["bounded"] for r in res["rows"]} == {None}
    from pwlcomp.studies.deploy import deploy_markdown

    assert "| not checked |" in deploy_markdown(res)


@pytest.mark.parametrize(("x", "text"), [(0.010002, "1.0002 %"), (0.0099996, "0.99996 %"),
                                         (0.01, "1 %"), (0.0123, "1.23 %"), (None, "n/a")])
def test_a_ratio_is_printed_on_its_side_of_the_target(x, text):
    """Item 18: 1.0002 % was printed "1 %" beside the verdict "none"."""
    from pwlcomp.studies.deploy import _pct

    assert _pct(x) == text


def test_a_pool_gives_the_same_rows_in_the_same_order():
    """One job per sample time and reference on a forked pool: the rows are those of the
    serial study, in its order (each run is deterministic: fixed-step, no solver)."""
    from pwlcomp.studies.pool import local_pool

    kw = dict(sample_times=(2e-3, 1e-3), duration=2.0)
    serial = deploy_study(None, **kw)
    with local_pool(2) as pool:
        pooled = deploy_study(None, executor=pool, **kw)
    assert pooled["rows"] == serial["rows"] and pooled["largest_Ts"] == serial["largest_Ts"]
    assert [(r["Ts"], r["reference"]) for r in pooled["rows"]][::4] == [
        (2e-3, "sine"), (2e-3, "square"), (1e-3, "sine"), (1e-3, "square")]
