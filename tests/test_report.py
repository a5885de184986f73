"""The reproduction: its numbers, claims, files and figures."""

from __future__ import annotations

import json
import math
import os
import stat
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

import pwlcomp as pc
from pwlcomp import report
from pwlcomp.report import (
    analysis_figure,
    atomic_write_text,
    comparison_figure,
    json_text,
    metrics_document,
    reproduce,
    resolve_backend,
    run_figure,
    save_figure,
    to_jsonable,
    write_reproduction,
)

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
        (ref, m) for ref in ("sine", "square") for m in pc.MODES]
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
        for mode in pc.MODES:
            row = next(r for r in rep.runs if (r["reference"], r["mode"]) == (ref, mode))
            m = pc.metrics(rep.responses[ref, mode], base)
            assert {k: row[k] for k in m} == m


def test_claims_have_boolean_verdicts_backed_by_numbers(rep):
    assert [c["id"] for c in rep.claims] == [1, 2, 3, 4, 5, 6]
    for c in rep.claims:
        assert set(c) == {"id", "claim", "paper", "criterion", "measured", "holds"}
        assert isinstance(c["holds"], bool) and c["measured"]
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
    assert len(calls) == 1 + report.SCALE_STEPS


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
                           + ["metrics.json", "report.md"])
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

    monkeypatch.setattr(report.os, "replace", broken)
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


def test_fused_refused_when_it_does_not_import(monkeypatch):
    monkeypatch.setattr(report, "_fused_available", lambda: False)
    assert resolve_backend("auto") == "blocks"
    with pytest.raises(ValueError, match="backend 'fused' is not available"):
        resolve_backend("fused")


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
