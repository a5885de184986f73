"""The reproduction: its numbers, claims, files and figures."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import stat
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

import pwlcomp as pc
from pwlcomp import _io
from pwlcomp._io import atomic_write_text, json_text, save_figure, to_jsonable
from pwlcomp.analysis.bounds import BOUND_FACTOR
from pwlcomp.loops.continuous import PAPER_MODES
from pwlcomp.reproduction import (
    document,
    metrics_document,
    reproduce,
    settings,
    write_reproduction,
)
from pwlcomp.reproduction import runs as report
from pwlcomp.reproduction.figures import comparison_figure, fault_figure
from pwlcomp.simulation.driver import resolve_backend
from pwlcomp.studies.plots import analysis_figure, run_figure

DURATION = 4.0  # short: the structure and the checks, not the paper's numbers
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def rep():
    return reproduce(duration=DURATION)


def _strict_json(text):
    def bad(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=bad)


# ---------------------------------------------------------------------------
# the numbers
# ---------------------------------------------------------------------------
RUN_KEYS = {"reference", "mode", "rms_error", "max_error", "rms_deviation", "max_deviation",
            "rms_actuator_deviation", "rms_actuator_deviation_ss", "max_T_tilde_ss"}


def test_runs_cover_both_references_and_all_modes(rep):
    assert [(r["reference"], r["mode"]) for r in rep.runs] == [
        (ref, m) for ref in ("sine", "square") for m in PAPER_MODES]
    for r in rep.runs:
        assert RUN_KEYS <= set(r)
        assert all(math.isfinite(r[k]) for k in RUN_KEYS - {"reference", "mode"})
    by = {(r["reference"], r["mode"]): r for r in rep.runs}
    for ref in ("sine", "square"):
        lin = by[ref, "linear"]
        assert lin["rms_deviation"] == 0 and lin["max_T_tilde_ss"] == 0  # T = T_des
        # the exact inverse of the true actuator gives the linear loop back
        assert by[ref, "inverse"]["rms_deviation"] < 1e-6


def test_rows_agree_with_metrics_of_the_responses(rep):
    for ref in ("sine", "square"):
        base = rep.responses[ref, "linear"]
        for mode in PAPER_MODES:
            row = next(r for r in rep.runs if (r["reference"], r["mode"]) == (ref, mode))
            m = pc.metrics(rep.responses[ref, mode], base)
            assert {k: row[k] for k in m} == m


def test_claims_have_boolean_verdicts_backed_by_numbers(rep):
    assert [c["id"] for c in rep.claims] == [1, 2, 3, 4, 5, 6]
    for c in rep.claims:
        assert set(c) == {"id", "claim", "paper", "criterion", "measured", "holds",
                          "not_judged"}
        assert isinstance(c["holds"], bool) and c["measured"] and c["not_judged"] is None
    by = {(r["reference"], r["mode"]): r for r in rep.runs}
    claim2 = rep.claims[1]["measured"]
    for ref in ("sine", "square"):
        want = by[ref, "nn"]["rms_deviation"] / by[ref, "pwl"]["rms_deviation"]
        assert claim2[ref]["ratio"] == pytest.approx(want)
    assert rep.claims[1]["holds"] == all(claim2[r]["ratio"] <= 0.05 for r in claim2)


def test_kb_sweep_and_eq49(rep):
    full = [r for r in rep.kb_sweep if r["design"] == "full"]
    assert [r["Kb"] for r in full] == pytest.approx([0.4, 4.0, 40.0, 400.0])
    # Eq. 49 is proportional to 1/K_b
    assert [r["eq49_bound"] * r["Kb"] for r in full] == pytest.approx(
        [full[0]["eq49_bound"] * 0.4] * 4)
    no_v2 = [r for r in rep.kb_sweep if r["design"] == "without v2"]
    # without v2 only K_b acts on T~: a 1000-fold K_b must shrink it a lot
    assert no_v2[-1]["max_T_tilde_ss"] < 0.1 * no_v2[0]["max_T_tilde_ss"]


def test_gain_scale_is_verified_by_resimulating(rep):
    cfg = pc.PaperConfig()
    for g in rep.gain_scale:
        if g["scale"] in (None, 1.0):
            continue
        lo, hi = g["scale_interval"]
        for s, ok in ((hi, True), (lo, False)):
            sub = report._replace(cfg, "pi", Kp=0.3 * s, Ki=1.1 * s)
            e = pc.metrics(pc.simulate(sub, "pwl", g["reference"], DURATION))["rms_error"]
            assert (e <= g["target_rms_error"]) is ok


def test_ablation_variants(rep):
    assert len(rep.ablation) == 8
    names = [r["variant"] for r in rep.ablation[:4]]
    assert names[0] == "full compensator" and "use_nn=False" in names[1]
    assert "use_robust=False" in names[2] and "filter gain 100" in names[3]
    full = rep.ablation[0]
    assert full["rms_deviation"] == next(
        r["rms_deviation"] for r in rep.runs if (r["reference"], r["mode"]) == ("sine", "nn"))


def _fake_run(error_of_scale):
    """A stand-in simulation whose rms error is error_of_scale(Kp / 0.3)."""
    calls = []

    def run(cfg, mode, ref, what):
        s = cfg.pi.Kp / 0.3
        calls.append(s)
        return SimpleNamespace(time=np.arange(5.0), outputs={"e": np.full(5, error_of_scale(s))})

    return run, calls


def test_gain_scale_bisection_brackets_the_threshold():
    run, calls = _fake_run(lambda s: 1.0 / s)
    g = report._gain_scale(pc.PaperConfig(), "sine", 0.25, 1.0, run)  # 1/s <= 0.25 at s = 4
    lo, hi = g["scale_interval"]
    assert g["reached"] and lo < 4.0 <= hi and hi / lo < 1.02
    assert len(calls) == 1 + settings.SCALE_STEPS


def test_gain_scale_not_reached_and_not_needed():
    run, _ = _fake_run(lambda s: 1.0)
    g = report._gain_scale(pc.PaperConfig(), "sine", 0.5, 1.0, run)
    assert g["reached"] is False and g["scale"] is None
    g = report._gain_scale(pc.PaperConfig(), "sine", 2.0, 1.0, run)
    assert g["scale"] == 1.0 and g["reached"]


# ---------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------
def test_write_reproduction(rep, tmp_path):
    out = tmp_path / "new" / "results"
    paths = write_reproduction(rep, out)
    names = sorted(p.name for p in paths)
    assert names == sorted([f"fig{n}{p}.png" for n in (6, 7, 8) for p in "ab"]
                           + ["fig_beyond.png", "fig_faults.png", "metrics.json", "report.md"])
    for p in paths:
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == PNG
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp left
    doc = _strict_json((out / "metrics.json").read_text(encoding="utf-8"))
    assert doc["config"] == to_jsonable(pc.PaperConfig().to_dict())
    assert doc["run_settings"]["duration"] == DURATION
    assert len(doc["runs"]) == 8 and RUN_KEYS <= set(doc["runs"][0])
    assert [set(c) >= {"claim", "measured", "holds"} for c in doc["claims"]] == [True] * 6
    md = (out / "report.md").read_text(encoding="utf-8")
    for c in rep.claims:
        verdict = "holds" if c["holds"] else "does not hold"
        assert f"### ({c['id']}) {c['claim']} — **{verdict}**" in md
    assert "## Ablation" in md and "use_robust=False" in md and "| square | nn |" in md


def test_metrics_document_is_strict_json(rep):
    text = json_text(metrics_document(rep))
    _strict_json(text)
    assert "NaN" not in text and "Infinity" not in text


def test_to_jsonable():
    data = {"a": math.inf, "b": [np.float64(2.5), np.nan, (1, np.int64(2))], 3: np.bool_(True)}
    assert to_jsonable(data) == {"a": None, "b": [2.5, None, [1, 2]], "3": True}
    with pytest.raises(ValueError, match="Out of range float values are not JSON compliant"):
        json.dumps({"x": math.inf}, allow_nan=False)  # why to_jsonable is needed


def test_atomic_write_keeps_the_old_file_when_the_rename_fails(tmp_path, monkeypatch):
    target = tmp_path / "report.md"
    target.write_text("old", encoding="utf-8")

    def broken(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_io.os, "replace", broken)
    with pytest.raises(OSError, match="No space left"):
        atomic_write_text(target, "new")
    assert target.read_text(encoding="utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]  # temp file removed


def test_atomic_write_into_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError):
        atomic_write_text(tmp_path / "missing" / "x.md", "x")


def test_atomic_write_uses_the_usual_file_mode(tmp_path):
    umask = os.umask(0o022)
    try:
        p = atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(umask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644  # not mkstemp's 0600


def test_resolve_backend():
    assert resolve_backend("blocks") == "blocks"
    assert resolve_backend(None) in ("blocks", "fused")
    with pytest.raises(ValueError, match="unknown backend 'gpu'"):
        resolve_backend("gpu")


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------
def _texts(fig):
    return [t.get_text() for t in fig.texts] + [fig.get_suptitle()]


@pytest.mark.parametrize(("modes", "signal", "unit"),
                         [(("linear", "pwl"), "w", "(rad/s)"),
                          (("linear", "pwl", "nn"), "T", "(N·m)")])
@pytest.mark.parametrize("reference", ["sine", "square"])
def test_comparison_figures_are_labelled(rep, modes, signal, unit, reference):
    fig = comparison_figure(rep.responses, reference, modes, signal, "Fig. X")
    assert isinstance(fig, Figure)
    axes = fig.get_axes()
    assert len(axes) == 2
    assert axes[-1].get_xlabel() == "time t (s)"
    assert all(unit in ax.get_ylabel() for ax in axes)
    assert reference in fig.get_suptitle()
    legend = fig.legends[0]
    labels = [t.get_text() for t in legend.get_texts()]
    assert len(labels) == len(modes) + (signal == "w")
    if signal == "w":
        assert "reference w_d" in labels


def test_run_and_analysis_figures(rep, tmp_path):
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    fig = run_figure(rep.responses["square", "nn"], rep.responses["square", "linear"])
    assert "square" in fig.get_suptitle() and "nn" in fig.get_suptitle()
    assert [ax.get_ylabel() for ax in fig.get_axes()] == [
        "velocity w (rad/s)", "error e = w_d − w (rad/s)", "actuator output T (N·m)"]
    assert all(ax.get_legend() is not None for ax in fig.get_axes())
    afig = analysis_figure()
    assert "(rad/s)" in afig.get_axes()[1].get_xlabel()
    for f, name in ((fig, "run.png"), (afig, "bode.svg")):
        save_figure(f, tmp_path / name)
    assert (tmp_path / "run.png").read_bytes()[:8] == PNG
    assert b"<svg" in (tmp_path / "bode.svg").read_bytes()[:500]
    assert plt.get_fignums() == before  # no pyplot figure was created or left open


def test_save_figure_unknown_type(tmp_path):
    with pytest.raises(ValueError, match="Format 'xyz' is not supported"):
        save_figure(Figure(), tmp_path / "a.xyz")
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------
# faults and the weak spot
# ---------------------------------------------------------------------------
FAULT_KEYS = {"fault", "description", "reference", "t_fault", "rms_deviation_pwl",
              "rms_deviation_nn", "recovery", "fault_effect_on_linear", "bounded_nn",
              "bounded_pwl", "bound_ratio_nn", "max_abs_state_nn", "holds"}


def test_fault_rows_recomputed_from_their_runs(rep):
    assert [(r["fault"], r["reference"]) for r in rep.faults] == [
        (f, ref) for f in ("step disturbance", "sensor noise", "actuator wear")
        for ref in ("sine", "square")]
    for r in rep.faults:
        assert FAULT_KEYS <= set(r)
        runs = {m: rep.fault_responses[r["fault"], r["reference"], m]
                for m in ("linear", "pwl", "nn")}
        after = runs["linear"].time >= r["t_fault"]
        dev = {m: float(np.sqrt(np.mean((runs[m].outputs["w"] - runs["linear"].outputs["w"])
                                        [after] ** 2))) for m in ("pwl", "nn")}
        assert r["rms_deviation_pwl"] == pytest.approx(dev["pwl"])
        assert r["recovery"] == pytest.approx(1 - dev["nn"] / dev["pwl"])
        assert r["bounded_nn"] == runs["nn"].bounded
        assert r["holds"] == (r["bounded_nn"] and r["recovery"] >= settings.RECOVERY_TARGET)
    # a step and wear start at FAULT_TIME of the run; the noise from the start
    assert {r["fault"]: r["t_fault"] for r in rep.faults} == {
        "step disturbance": settings.FAULT_TIME * DURATION, "sensor noise": 0.0,
        "actuator wear": settings.FAULT_TIME * DURATION}
    # the ideal actuator does not wear: the linear loop is untouched by that fault
    assert all(r["fault_effect_on_linear"] == 0.0 for r in rep.faults
               if r["fault"] == "actuator wear")


def test_weak_spot_rows(rep):
    rows = rep.weak_spot
    assert [(r["Kb"], r["reference"]) for r in rows] == [
        (0.4, "sine"), (4.0, "sine"), (40.0, "sine"), (400.0, "sine"), (0.4, "square")]
    no_v2 = [r for r in rep.kb_sweep if r["design"] == "without v2"]
    for row, sweep in zip(rows, no_v2, strict=False):
        assert row["ratio_to_pwl"] == pytest.approx(sweep["ratio_to_pwl"])
    for r in rows:
        assert isinstance(r["bounded"], bool) and isinstance(r["growing"], bool)
        assert r["bound_ratio"] > 0


def test_faults_and_weak_spot_in_the_files(rep, tmp_path):
    write_reproduction(rep, tmp_path)
    doc = _strict_json((tmp_path / "metrics.json").read_text(encoding="utf-8"))
    assert len(doc["faults"]["rows"]) == 6 and "recovery >= 80%" in doc["faults"]["criterion"]
    assert doc["faults"]["holds"] == all(r["holds"] for r in rep.faults)
    assert doc["weak_spot"]["bound_factor"] == BOUND_FACTOR
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "## Faults" in md and "## Weak spot: the compensator without v2" in md
    assert "same fault" in md and "[fig_faults.png](fig_faults.png)" in md
    for r in rep.faults:
        assert f"| {r['fault']} | {r['reference']} |" in md
    assert (tmp_path / "fig_faults.png").read_bytes()[:8] == PNG


def test_fault_figure_is_labelled(rep):
    fig = fault_figure(rep)
    axes = fig.get_axes()
    assert len(axes) == 6
    assert all(ax.get_yscale() == "log" for ax in axes)
    titles = [ax.get_title() for ax in axes]
    assert all("removes" in t and "%" in t for t in titles)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert len(labels) == 3 and any("fault's effect" in x for x in labels)


@pytest.mark.parametrize("actuator", [pc.DeadZone(-0.15, 0.2), pc.Backlash(0.1)])
def test_reproduce_other_actuator_kinds(actuator, tmp_path):
    """report.md and the analysis figure used to assume breakpoints/segments."""
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=actuator)
    r = reproduce(cfg, duration=0.5)
    write_reproduction(r, tmp_path)
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert f"actuator {type(actuator).__name__}(" in md
    faults = {row["fault"] for row in r.faults}
    assert ("actuator wear" in faults) == isinstance(actuator, pc.Backlash)  # no dead-zone wear
    assert isinstance(analysis_figure(cfg), Figure)


# ---------------------------------------------------------------------------
# output files are never half written
# ---------------------------------------------------------------------------
def test_a_rendering_failure_writes_nothing(rep, tmp_path, monkeypatch):
    def broken(_rep):
        raise RuntimeError("report template broke")

    monkeypatch.setattr(document, "report_markdown", broken)
    out = tmp_path / "results"
    with pytest.raises(RuntimeError, match="report template broke"):
        write_reproduction(rep, out)
    assert not out.exists()  # everything is rendered before the folder is touched


def _old_set(out, names):
    out.mkdir(exist_ok=True)
    for name in names:
        (out / name).write_bytes(b"old " + name.encode())
    (out / "notes.txt").write_text("mine", encoding="utf-8")  # not part of the set


def _contents(out):
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}


SET = [(f"f{i}.bin", f"new {i}".encode()) for i in range(4)]


@pytest.mark.parametrize("fail_at", range(1, 2 * len(SET) + 1))
@pytest.mark.parametrize("error", [OSError(28, "No space left on device"), KeyboardInterrupt()],
                         ids=["disk full", "Ctrl-C"])
def test_a_set_is_written_whole_or_not_at_all(tmp_path, monkeypatch, fail_at, error):
    """Whatever rename of the commit fails (or is interrupted), the old set is back."""
    out = tmp_path / "results"
    _old_set(out, [n for n, _ in SET])
    before = _contents(out)
    real_replace, calls = os.replace, []

    def replace_then_fail(src, dst):
        calls.append(dst)
        if len(calls) == fail_at:
            raise error
        real_replace(src, dst)

    monkeypatch.setattr(_io.os, "replace", replace_then_fail)
    with pytest.raises(type(error)):
        _io.atomic_write_set(out, SET)
    assert _contents(out) == before  # the old set, complete; no temporary file


@pytest.mark.parametrize("fail_at", range(1, len(SET) + 1))
def test_a_failure_while_staging_leaves_the_old_set(tmp_path, monkeypatch, fail_at):
    out = tmp_path / "results"
    _old_set(out, [n for n, _ in SET])
    before = _contents(out)
    real_fsync, calls = os.fsync, []

    def fsync_then_fail(fd):
        calls.append(fd)
        if len(calls) == fail_at:
            raise KeyboardInterrupt
        real_fsync(fd)

    monkeypatch.setattr(_io.os, "fsync", fsync_then_fail)
    with pytest.raises(KeyboardInterrupt):
        _io.atomic_write_set(out, SET)
    assert _contents(out) == before


def test_a_set_written_whole(tmp_path):
    out = tmp_path / "results"
    _old_set(out, ["f0.bin"])
    paths = _io.atomic_write_set(out, SET)
    assert paths == [out / n for n, _ in SET]
    assert _contents(out) == {**dict(SET), "notes.txt": b"mine"}


def test_a_set_removes_the_previous_sets_files_it_lacks(tmp_path):
    """Issue 20 item 3: deploy's stale recommended.toml beside a new deploy.md."""
    out = tmp_path / "results"
    _old_set(out, ["f0.bin", "stale.toml"])
    paths = _io.atomic_write_set(out, SET, remove=["stale.toml", "absent.png", "f0.bin"])
    assert paths == [out / n for n, _ in SET]  # f0.bin is written, not removed
    assert _contents(out) == {**dict(SET), "notes.txt": b"mine"}


@pytest.mark.parametrize("fail_at", range(1, 2 * len(SET) + 2))
def test_a_failed_commit_puts_a_removed_file_back(tmp_path, monkeypatch, fail_at):
    """The removal belongs to the commit: whichever rename fails, the old set is back,
    the file to remove included; no aside file is left."""
    out = tmp_path / "results"
    _old_set(out, [n for n, _ in SET] + ["stale.toml"])
    before = _contents(out)
    real_replace, calls = os.replace, []

    def replace_then_fail(src, dst):
        calls.append(dst)
        if len(calls) == fail_at:
            raise OSError(28, "No space left on device")
        real_replace(src, dst)

    monkeypatch.setattr(_io.os, "replace", replace_then_fail)
    with pytest.raises(OSError):
        _io.atomic_write_set(out, SET, remove=["stale.toml"])
    assert _contents(out) == before


def test_ctrl_c_during_the_commit_is_held_back(tmp_path, monkeypatch):
    """A real SIGINT among the renames: the new set is completed, then the interrupt."""
    import signal

    out = tmp_path / "results"
    _old_set(out, [n for n, _ in SET])
    real_replace, calls = os.replace, []

    def replace_and_interrupt(src, dst):
        calls.append(dst)
        if len(calls) == 3:
            signal.raise_signal(signal.SIGINT)
        real_replace(src, dst)

    monkeypatch.setattr(_io.os, "replace", replace_and_interrupt)
    # Ctrl-C handled as Python does from a terminal, whatever this run inherited (a test
    # run started as a script's background job has SIGINT ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            _io.atomic_write_set(out, SET)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert _contents(out) == {**dict(SET), "notes.txt": b"mine"}  # the new set, complete


def test_an_ignored_sigint_stays_ignored_during_the_commit(tmp_path, monkeypatch):
    """A process that ignores SIGINT (a background job) is not interrupted by the commit's
    hold: holding it used to turn the ignored signal into a KeyboardInterrupt."""
    import signal

    out = tmp_path / "results"
    out.mkdir()
    real_replace = os.replace

    def replace_and_signal(src, dst):
        signal.raise_signal(signal.SIGINT)
        real_replace(src, dst)

    monkeypatch.setattr(_io.os, "replace", replace_and_signal)
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        _io.atomic_write_set(out, SET)  # no KeyboardInterrupt
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # and still ignored
    finally:
        signal.signal(signal.SIGINT, previous)
    assert _contents(out) == dict(SET)


def test_reproduce_interrupted_while_writing_keeps_the_old_set(rep, tmp_path, monkeypatch):
    """The issue's case: Ctrl-C in the write phase used to leave five new figures beside
    the old metrics.json and report.md."""
    out = tmp_path / "results"
    write_reproduction(rep, out)
    before = _contents(out)
    real_replace, calls = os.replace, []

    def replace_then_interrupt(src, dst):
        calls.append(dst)
        if len(calls) == 11:  # mid-commit: fig6a..fig8a renamed aside and into place
            raise KeyboardInterrupt
        real_replace(src, dst)

    monkeypatch.setattr(_io.os, "replace", replace_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_reproduction(dataclasses.replace(rep, seconds=rep.seconds + 1.0), out)
    assert _contents(out) == before


def test_cli_failure_mid_reproduce_leaves_no_file(tmp_path, monkeypatch, capsys):
    from pwlcomp.cli import main

    calls = []

    def fails_on_the_fifth(*args, **kwargs):
        calls.append(args)
        if len(calls) == 5:
            raise pc.SimulationError("nn", 0.7, "step size became too small")
        return pc.simulate(*args, **kwargs)

    monkeypatch.setattr(report, "simulate", fails_on_the_fifth)
    out = tmp_path / "results"
    status = main(["reproduce", "--duration", "0.5", "--quiet", "--out", str(out)])
    _, err = capsys.readouterr()
    assert status == 1 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert "simulation of mode 'nn' failed at t = 0.7 s" in err
    assert list(out.iterdir()) == []  # created up front, but nothing half written in it


def test_reproduction_reports_beyond_the_paper(rep, tmp_path):
    """The 'beyond the paper' section: each other actuator, in markdown, JSON and a figure."""
    kinds = [r["kind"] for r in rep.beyond["rows"]]
    assert kinds == ["DeadZone", "Backlash", "Saturation"]
    write_reproduction(rep, tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "## Beyond the paper" in md and "[fig_beyond.png](fig_beyond.png)" in md
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert [r["kind"] for r in doc["beyond_the_paper"]] == kinds
    assert (tmp_path / "fig_beyond.png").read_bytes()[:8] == PNG


# ---------------------------------------------------------------------------
# a run too short to judge: "not judged", never a number from nothing
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def short():
    with pytest.warns(pc.PwlcompWarning, match=r"0\.05 s runs: 6 of 6 claims and 4 of 6 fault "
                      r"runs are not judged .*PI alone deviates from the linear loop by 0 "
                      r"rad/s rms \(sine\)"):
        return reproduce(duration=0.05)


def test_a_short_run_judges_nothing_it_cannot_measure(short, tmp_path):
    """0.05 s of sin t never leaves the actuator's unit-slope segment: PI alone equals the
    linear loop, and every ratio to its deviation used to be reported (-inf %, -740349 %,
    claim verdicts)."""
    for c in short.claims:
        assert c["holds"] is None and "below the 0.001 rad/s" in c["not_judged"]
    for r in short.faults:
        if r["fault"] == "actuator wear":  # wear makes PI alone deviate even here
            assert r["holds"] is True and r["recovery"] > 0.9
        else:
            assert r["recovery"] is None and r["holds"] is None and r["not_judged"]
        assert r["nominal_recovery"] is None
    assert all(r["deviation_ratio_to_pwl"] is None for r in short.ablation)
    assert all(r["ratio_to_pwl"] is None for r in short.weak_spot)
    write_reproduction(short, tmp_path)
    doc = _strict_json((tmp_path / "metrics.json").read_text(encoding="utf-8"))
    assert [c["holds"] for c in doc["claims"]] == [None] * 6
    assert doc["faults"]["holds"] is True  # the judged rows (wear) hold
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert md.count("— **not judged**") == 6 and "-inf" not in md and "inf %" not in md
    table = document.summary_table(short)
    assert table.count("NOT JUDGED") == 6 and table.count("recovery not judged") == 4
    assert "-inf" not in table


def test_cli_short_reproduce_warns_in_one_line(capsys, tmp_path):
    from pwlcomp.cli import main

    status = main(["reproduce", "--duration", "0.05", "--quiet", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 0 and "-inf" not in out and out.count("NOT JUDGED") == 6
    (line,) = err.splitlines()
    assert line.startswith("pwlcomp reproduce: warning: 0.05 s runs: 6 of 6 claims")


# -- the claims' sentences follow their numbers (not the paper's configuration) --------
def _m5(full, without, v2=True):
    def sweep(x):
        return {"Kb": [0.4, 400.0], "max_T_tilde_ss": x, "shrink_factor": x[-1] / x[0]}

    return {**sweep(full), "v2_in_design": v2, "without_v2": sweep(without)}


@pytest.mark.parametrize("m, says, never", [
    # the paper's case: v2 holds T~, K_b acts only without it
    (_m5([6.5e-5, 6.3e-5], [3.6, 2.5e-3]), ["v2", "little left", "there K_b does act"], []),
    # no v2 in the design (use_robust = false): K_b acts, v2 is not credited
    (_m5([3.6, 2.5e-3], [3.6, 2.5e-3], v2=False), ["no v2", "acts as the theorem says"],
     ["robustifying", "little left"]),
    # K_b acts in the full design too
    (_m5([1.0, 0.1], [3.6, 2.5e-3]), ["acts as the theorem says"], ["little left"]),
    # in neither design
    (_m5([1.0, 0.9], [1.0, 0.9]), ["in either design"], ["little left", "acts as"]),
])
def test_claim_5_words_follow_the_numbers(m, says, never):
    from pwlcomp.reproduction.claims import _words_5

    text = _words_5(m)
    assert all(s in text for s in says), text
    assert not any(s in text for s in never), text


def test_claim_4_words_say_where_the_bound_fails():
    from pwlcomp.reproduction.claims import _words_4

    m = {"Kb": [0.4, 4.0], "eq49_bound": [1.0, 0.01], "max_T_tilde_ss": [0.1, 0.05],
         "bound_over_measured_min": 0.2, "constants": {"k": 0.002}}
    text = _words_4(m)
    assert "below* the measured value at K_b = 4." in text and "holds" not in text
    m["eq49_bound"] = [1.0, 0.5]
    assert "The bound holds" in _words_4(m)


def test_a_sampled_reproduction_says_which_loop_every_number_comes_from():
    """Issue 20 item 6: report.md of a sampled configuration named neither Ts nor δ, and
    claim 5's verdict (which flips against the continuous loop's) came without a word."""
    cfg = pc.design_for_sampling(None, 1e-3)
    rep = reproduce(cfg, duration=5.0, workers=1)
    md = document.report_markdown(rep)
    assert ("*Loop:* every run of this report, the linear baselines included, is the "
            "**sampled** loop: Ts = 0.001 s, 1 sample(s) of computation delay, method euler, "
            "exact measurements, compensator δ = 0.448") in md
    claim5 = md[md.index("### (5)"):md.index("### (6)")]
    assert "*Loop:* measured on the **sampled** loop: Ts = 0.001 s" in claim5
    assert document.metrics_document(rep)["run_settings"]["loop"] == {
        "kind": "sampled", "Ts": 1e-3, "delay": 1, "method": "euler", "w_quantum": 0.0,
        "T_quantum": 0.0, "delta": cfg.compensator.delta}
    assert document.summary_table(rep).startswith("loop: the sampled loop: Ts = 0.001 s")


def test_a_continuous_reproduction_says_so(rep):
    assert "*Loop:* every run of this report, the linear baselines included, is the " \
           "continuous loop (no sampling), compensator δ = 0.01" in document.report_markdown(rep)
    assert document.metrics_document(rep)["run_settings"]["loop"] == {"kind": "continuous",
                                                                       "delta": 0.01}
