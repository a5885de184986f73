"""The observer in the studies: ``pwlcomp deploy --observer-tau`` and the leaderboard's column.

The study's numbers are checked against runs made here with :func:`pwlcomp.simulate`
(the same configurations, another path to them: equality to 1e-12 relative, the
same arithmetic), the issue's targets (ratio ≤ 1 % on the 1 ms sine), and the
load-step convention: the observer column's step-load row is the deviation from
the *no-load* linear loop (≤ 0.002 rad/s, the issue's number).
"""

from __future__ import annotations

import json

import pytest

import pwlcomp as pc
from pwlcomp.cli import main
from pwlcomp.signals.faults import StepDisturbance
from pwlcomp.studies.deploy import OBSERVED, SETTINGS, deploy_markdown, deploy_study
from pwlcomp.studies.leaderboard import cases, leaderboard, leaderboard_markdown
from pwlcomp.studies.observer_column import NO_LOAD, SAME_FAULTS
from pwlcomp.studies.observer_column import OBSERVED as COLUMN

OBS = pc.ObserverParams(2e-3)


@pytest.fixture(scope="module")
def study():
    return deploy_study(sample_times=(1e-3,), duration=20.0, observer=OBS)


def test_deploy_runs_both_sensings_side_by_side(study):
    rows = {(r["Ts"], r["reference"], r["settings"]): r for r in study["rows"]}
    assert {r["settings"] for r in study["rows"]} == {*SETTINGS, OBSERVED}
    assert study["observer"] == {"tau": 2e-3, "plant": None}
    cfg = pc.design_for_sampling(None, 1e-3, observer=OBS)
    lin, pwl = pc.simulate(cfg, "linear", "sine", 20.0), pc.simulate(cfg, "pwl", "sine", 20.0)
    nn = pc.simulate(cfg, "nn", "sine", 20.0)
    want = pc.metrics(nn, lin)["rms_deviation"] / pc.metrics(pwl, lin)["rms_deviation"]
    got = rows[1e-3, "sine", OBSERVED]
    assert got["ratio"] == pytest.approx(want, rel=1e-12) and got["ratio"] <= 0.01
    assert got["delta"] == cfg.compensator.delta
    # the measured-T rows are those of a study without the observer
    plain = deploy_study(sample_times=(1e-3,), duration=20.0, references=("sine",))
    assert "observer" not in plain and len(plain["rows"]) == len(SETTINGS)
    for r in plain["rows"]:
        assert rows[1e-3, "sine", r["settings"]] == r
    md = deploy_markdown(study)
    assert "## Measured T against the torque observer (τ = 2 ms)" in md
    assert f"| 0.001 | sine | 0.448 | 0.764 % | 0.661 | {100 * want:.3g} % | yes |" in md
    assert "Measured T against" not in deploy_markdown(plain)


def test_the_config_s_observer_is_used_and_the_designed_rows_stay_measured():
    # a config file's [sampling] with [sampling.observer] (the paper's compensator settings)
    cfg = pc.PaperConfig(sampling=pc.SamplingParams(1e-3, observer=pc.ObserverParams(5e-3)))
    res = deploy_study(cfg, sample_times=(1e-3,), duration=2.0, references=("sine",))
    assert res["observer"]["tau"] == 5e-3
    plain = deploy_study(None, sample_times=(1e-3,), duration=2.0, references=("sine",))
    designed = [r for r in res["rows"] if r["settings"] == "designed"]
    assert designed == [r for r in plain["rows"] if r["settings"] == "designed"]


def test_cli_deploy_observer_tau(capsys, tmp_path):
    out = tmp_path / "d"
    status = main(["deploy", "--Ts", "1e-3", "--duration", "2", "--observer-tau", "2e-3",
                   "--out", str(out), "--quiet"])
    text, err = capsys.readouterr()
    # 2 s is too short for the square wave's PI alone to deviate by MIN_DEVIATION: those
    # rows are not judged, said once (issue 20, item 2), and nothing else is said
    assert status == 0 and err.count("warning:") == 1 and "rows are not judged" in err, err
    doc = json.loads((out / "deploy.json").read_text())
    assert doc["observer"]["tau"] == 2e-3
    assert f"{OBSERVED}: 0.001 s" in text or f"{OBSERVED}: none" in text
    assert "## Measured T against the torque observer" in (out / "deploy.md").read_text()


@pytest.mark.parametrize("argv, match", [
    (["--observer-tau", "-1"], "argument --observer-tau: must be a finite number of seconds "
                               ">= 0 (0: no filter), got '-1'"),
    (["--observer-tau", "nan"], "argument --observer-tau: must be a finite number"),
    (["--observer-tau", "2ms"], "argument --observer-tau: must be a number of seconds, got "
                                "'2ms'"),
    (["--observer-tau", "1e-6"], "argument --observer-tau: must be 0 (no filter) or at least "
                                 "Ts/100 = 1e-05 s for --Ts 0.001, got 1e-06"),
])
def test_cli_deploy_bad_observer_tau(capsys, tmp_path, argv, match):
    try:
        status = main(["deploy", "--Ts", "1e-3", "--out", str(tmp_path), *argv])
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert match in err


def test_deploy_study_bad_observer():
    with pytest.raises(TypeError, match="observer must be a ObserverParams, got 0.002"):
        deploy_study(sample_times=(1e-3,), observer=2e-3)
    with pytest.raises(ValueError, match=r"SamplingParams\.observer\.tau must be 0"):
        deploy_study(sample_times=(1e-3,), observer=pc.ObserverParams(5e-6))


def test_leaderboard_column_and_its_load_step_convention():
    res = leaderboard(compensators=["PI only", "NN (paper)", "torque loop"],
                      only_cases=["configured actuator, sine", "step load"],
                      samplings=["1 kHz, delay 1", COLUMN], progress=False)
    by = {(r["case"], r["sampling"], r["compensator"]): r for r in res["rows"]}
    assert all("baseline" not in r for r in res["rows"] if r["sampling"] != COLUMN)
    assert by["step load", COLUMN, "NN (paper)"]["baseline"] == NO_LOAD
    assert by["configured actuator, sine", COLUMN, "NN (paper)"]["baseline"] == SAME_FAULTS
    # the step load, recomputed here: against the no-load linear loop
    dist = dict(cases()[[c["case"] for c in cases()].index("step load")]["faults"])
    assert isinstance(dist["disturbance"], StepDisturbance)
    cfg = pc.design_for_sampling(None, 1e-3, observer=OBS)
    run = pc.simulate(cfg, "nn", "sine", 20.0, disturbance=dist["disturbance"])
    no_load = pc.simulate(cfg, "linear", "sine", 20.0)
    want = pc.metrics(run, no_load)["rms_deviation"]
    assert by["step load", COLUMN, "NN (paper)"]["rms_deviation"] == pytest.approx(want,
                                                                                 rel=1e-12)
    assert want <= 0.002
    # the paper's sine in the column: the numbers of the issue (≤ 1 %, ≤ 1.4 %)
    assert by["configured actuator, sine", COLUMN, "NN (paper)"]["ratio"] <= 0.010
    assert by["configured actuator, sine", COLUMN, "torque loop"]["ratio"] <= 0.014
    md = leaderboard_markdown(res)
    assert f"| {COLUMN} † | NN (paper) |" in md and "marked †" in md
