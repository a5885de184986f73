"""``pwlcomp bench``: the rows, the ranking computed from them, the files, bad input."""

from __future__ import annotations

import json
import math

import pytest

import pwlcomp as pc
from pwlcomp.cli import main
from pwlcomp.studies.leaderboard import (
    COLUMNS,
    COMPENSATORS,
    ROW_KEYS,
    SAMPLINGS,
    cases,
    leaderboard,
    ranking,
    run_case,
)

PNG = b"\x89PNG\r\n\x1a\n"
PAPER_SINE = "configured actuator, sine"


def _case(name):
    return next(c for c in cases() if c["case"] == name)


def test_cases_and_the_quick_subset():
    full, quick = cases(), cases(quick=True)
    names = [c["case"] for c in full]
    for n in ("six-segment servo", "dead zone", "backlash", "saturation", "actuator wear",
              "sensor noise", "step load", "random loop 20"):
        assert n in names
    assert len(full) == 29 and {c["case"] for c in quick} < set(names)


def test_a_row_has_the_keys_and_the_baseline_is_one():
    row = run_case((_case(PAPER_SINE), "continuous", "PI only", None))
    assert set(ROW_KEYS) <= set(row) and row["ratio"] == 1.0 and row["bounded"]
    nn = run_case((_case(PAPER_SINE), "continuous", "NN (paper)", None))
    assert nn["ratio"] == pytest.approx(3.5e-4, rel=0.05)  # the reproduction's claim 2


def test_slope_error_inverse_is_na_where_the_model_cannot_be_scaled():
    row = run_case((_case("dead zone"), "continuous", "fixed inverse, 20 % slope error", None))
    assert row["error"].startswith("n/a") and math.isnan(row["ratio"])


def test_ranking_is_computed_from_the_rows():
    rows = [{"case": c, "compensator": k, "sampling": "continuous", "ratio": r,
             "bounded": b, "error": None}
            for c, k, r, b in [("a", "x", 0.1, True), ("b", "x", 0.3, True), ("c", "x", 0.2, True),
                               ("a", "y", 0.01, True), ("b", "y", 0.02, False),
                               ("c", "y", 0.03, True)]]
    out = ranking(rows)
    # y is unbounded once (counted as inf): its median 0.03 still beats x's 0.2
    assert [g["compensator"] for g in out] == ["y", "x"]
    assert out[0]["median_ratio"] == pytest.approx(0.03) and out[0]["worst_ratio"] == math.inf
    assert out[0]["bounded"] == pytest.approx(2 / 3) and out[1]["median_ratio"] == 0.2


def test_ranking_keeps_a_ratio_whose_bound_was_unknown():
    """``bounded`` None (the linear bound could not be computed, issue 20 item 1): the
    run is not flagged, so its ratio counts; it is not counted as bounded either (the
    share is of runs checked and bounded). sum() over None used to raise."""
    from pwlcomp.studies.leaderboard import leaderboard_markdown

    rows = [{"case": c, "compensator": "x", "sampling": "continuous", "ratio": r,
             "bounded": b, "error": None, "rms_deviation": r, "rms_u": 1.0, "tv_u": 1.0,
             "max_abs_u": 1.0}
            for c, r, b in [("a", 0.1, True), ("b", 0.2, None), ("c", 0.3, True)]]
    out = ranking(rows)
    assert out[0]["median_ratio"] == pytest.approx(0.2) and out[0]["worst_ratio"] == 0.3
    assert out[0]["bounded"] == pytest.approx(2 / 3)
    res = {"rows": rows, "cases": ["a", "b", "c"], "compensators": ["x"],
           "samplings": ["continuous"], "ranking": out}
    assert "| continuous | x | 20 % | 0.2 | 1 | 1 | 1 | not checked |" in (
        leaderboard_markdown(res))


def test_leaderboard_on_two_cases():
    res = leaderboard(compensators=["PI only", "NN (paper)", "PI, gain-matched",
                                    "fixed inverse, 20 % slope error", "adaptive inverse"],
                      only_cases=[PAPER_SINE, "dead zone"], progress=False)
    assert len(res["rows"]) == 2 * 3 * 5          # cases × samplings (3 columns) × compensators
    for r in res["rows"]:
        assert set(ROW_KEYS) <= set(r)
    by = {(r["case"], r["sampling"], r["compensator"]): r for r in res["rows"]}
    # the gain-matched PI reaches the NN's tracking error with the gain scale of claim 6
    assert by[PAPER_SINE, "continuous", "PI, gain-matched"]["gain_scale"] == pytest.approx(
        1.26, abs=0.02)
    # the test: the inverse with a 20 % slope error loses to the adaptive one
    for s in ("continuous", "1 kHz, delay 1"):
        assert (by[PAPER_SINE, s, "adaptive inverse"]["ratio"]
                < by[PAPER_SINE, s, "fixed inverse, 20 % slope error"]["ratio"])
    assert res["ranking"] == ranking(res["rows"])


def test_cli_writes_the_files(capsys, tmp_path):
    """One set: an earlier run's adaptation.png (from a run with the adaptive inverse)
    does not stay beside a leaderboard without it (issue 20, item 3)."""
    out = tmp_path / "b"
    out.mkdir()
    (out / "adaptation.png").write_bytes(PNG + b"an earlier run's")
    status = main(["bench", "--cases", PAPER_SINE, "--compensators", "PI only", "torque loop",
                   "--workers", "1", "--out", str(out), "--quiet"])
    text, err = capsys.readouterr()
    assert status == 0 and err == ""
    assert sorted(p.name for p in out.iterdir()) == ["leaderboard.json", "leaderboard.md",
                                                     "leaderboard.png"]
    assert f"removed (a previous run's, which this run does not make):\n  {out}/adaptation.png" \
        in text
    doc = json.loads((out / "leaderboard.json").read_text())
    assert len(doc["rows"]) == 6 and all(set(ROW_KEYS) <= set(r) for r in doc["rows"])
    assert doc["ranking"] == ranking(doc["rows"])
    assert (out / "leaderboard.png").read_bytes()[:8] == PNG
    assert "## Overall ranking" in (out / "leaderboard.md").read_text()


def test_cli_columns(capsys, tmp_path):
    """--columns: only those columns, each once, in the order given (one case and one
    compensator: one row per column named)."""
    out = tmp_path / "b"
    status = main(["bench", "--cases", PAPER_SINE, "--compensators", "PI only", "--columns",
                   "observer", "continuous", "observer", "--workers", "1", "--out", str(out),
                   "--quiet"])
    text, err = capsys.readouterr()
    assert status == 0 and err == ""
    doc = json.loads((out / "leaderboard.json").read_text())
    assert doc["samplings"] == [SAMPLINGS[2], "continuous"] == [COLUMNS["observer"],
                                                               COLUMNS["continuous"]]
    assert [r["sampling"] for r in doc["rows"]] == ["continuous", SAMPLINGS[2]]
    assert "1 kHz, delay 1:" not in text and "continuous:" in text


@pytest.mark.parametrize("argv, match", [
    (["bench", "--columns", "hourly"], "argument --columns: invalid choice: 'hourly'"),
    (["bench", "--compensators", "PID"], "argument --compensators: unknown compensator 'PID'"),
    (["bench", "--cases", "moon"], "argument --cases: unknown case 'moon'"),
    (["bench", "--workers", "-1"], "argument --workers: must be in 0 ... 256 (0: every core), "
                                   "got '-1'"),
    (["bench", "--workers", "1e3"], "argument --workers: must be a whole number of processes"),
    (["bench", "--workers", "1000"], "argument --workers: must be in 0 ... 256"),
    (["bench", "--out", ""], "argument --out: must name a folder"),
])
def test_cli_bad_arguments(capsys, tmp_path, argv, match):
    try:
        status = main(argv + (["--out", str(tmp_path)] if "--out" not in argv else []))
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert match in err


def test_api_bad_input():
    with pytest.raises(ValueError, match=r"unknown compensator 'LQR' \(compensators\[1\]\)"):
        leaderboard(compensators=["PI only", "LQR"], progress=False)
    with pytest.raises(ValueError, match="'PI, gain-matched' matches 'NN \\(paper\\)'"):
        leaderboard(compensators=["PI, gain-matched"], progress=False)
    with pytest.raises(ValueError, match="unknown samplings\\[0\\] 'hourly'"):
        leaderboard(samplings=["hourly"], progress=False)
    with pytest.raises(ValueError, match="unknown case 'x'"):
        leaderboard(only_cases=["x"], progress=False)
    assert "NN (paper)" in COMPENSATORS and pc.MODES[-2:] == ("torque_loop", "adaptive_inverse")


def test_a_compensator_named_twice_is_run_once():
    res = leaderboard(compensators=["torque loop", "torque loop"], samplings=["continuous",
                                                                              "continuous"],
                      only_cases=[cases()[0]["case"]], progress=False)
    keys = [(r["case"], r["sampling"], r["compensator"]) for r in res["rows"]]
    assert len(keys) == len(set(keys)) == 2          # PI only and the torque loop, once each
    assert sorted((r["compensator"], r["cases"]) for r in res["ranking"]) == [
        ("PI only", 1), ("torque loop", 1)]              # one case each, not two


def test_nothing_to_compensate_is_not_ranked():
    """An actuator with one slope: PI alone does not deviate, so no ratio is a number and
    no compensator is ranked (they once ranked ∞, bounded runs counted as failures)."""
    import dataclasses

    from pwlcomp.studies.leaderboard import leaderboard_markdown

    cfg = dataclasses.replace(pc.PaperConfig(), actuator=pc.PiecewiseLinear((0.0,), (1.0, 1.0)))
    res = leaderboard(cfg, compensators=["torque loop"], samplings=["continuous"],
                      only_cases=[cases(cfg)[0]["case"]], progress=False)
    assert [r["ratio"] for r in res["rows"]] == [None, None]
    assert all(r["error"].startswith("n/a: PI alone deviates by") for r in res["rows"])
    assert res["ranking"] == []
    assert "No case to rank: PI alone does not deviate" in leaderboard_markdown(res)


def test_markdown_from_the_json_with_a_failed_gain_matched_row():
    """leaderboard_markdown takes leaderboard.json read back, where a failed run's
    numbers are null: the claim table once crashed on its rms error."""
    from pwlcomp._io import json_text
    from pwlcomp.studies.leaderboard import leaderboard_markdown

    row = dict.fromkeys(ROW_KEYS)
    row.update(case="c", sampling="continuous", compensator="PI, gain-matched",
               bounded=False, error="diverged", rms_error=None, gain_scale=None)
    res = {"rows": [row], "cases": ["c"], "compensators": ["PI, gain-matched"],
           "samplings": ["continuous"], "ranking": ranking([row])}
    text = leaderboard_markdown(json.loads(json_text(res)))
    assert "| c | continuous | PI, gain-matched | — | — |" in text
