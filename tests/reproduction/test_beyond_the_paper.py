"""Issue 7's acceptance figures: dead zone, backlash and saturation in the paper's loop."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.reproduction import beyond
from pwlcomp.reproduction.figures import beyond_figure


@pytest.fixture(scope="module")
def result():
    return beyond.study(duration=20.0)


def _row(result, kind, reference):
    return next(r for r in result["rows"] if r["kind"] == kind and r["reference"] == reference)


def test_dead_zone_compensated_to_ten_percent(result):
    row = _row(result, "DeadZone", "sine")
    assert row["rms_deviation"]["pwl"] > 0.05  # the dead zone visibly hurts
    assert row["ratio_nn_pwl"] <= 0.10
    # the right-inverse gives P(P^+(T_des)) = T_des exactly: the linear loop, to rounding
    # and the integration noise of two runs whose step sequences part (measured:
    # 1.3e-9 with the compiled BDF, < 1e-9 with LSODA; simulate's rtol is 1e-6)
    assert row["rms_deviation"]["inverse"] < 1e-8


def test_backlash_compensated_to_twenty_percent(result):
    row = _row(result, "Backlash", "sine")
    assert row["rms_deviation"]["pwl"] > 0.01
    assert row["ratio_nn_pwl"] <= 0.20


@pytest.mark.parametrize("reference, limit", [("sine", 0.5), ("square", 0.8)])
def test_saturation_bounded_by_anti_windup(result, reference, limit):
    row = _row(result, "Saturation", reference)
    assert row["limits"] == [-limit, limit]
    assert row["max_abs_u_nn"] <= 10.0
    assert row["max_abs_T_nn"] <= limit + 1e-12
    # the loop really reaches the limits: without them T_des exceeds them
    lin = result["responses"][result["rows"].index(row), "linear"]
    assert np.max(np.abs(lin.outputs["T"])) > limit
    # without anti-windup u_hat winds up past 1e4 (or is stopped as divergent)
    no_aw = row["max_abs_u_no_anti_windup"]
    assert (no_aw is None and "diverg" in row["diverged_no_anti_windup"]) or no_aw >= 1e4


@pytest.mark.parametrize("actuator", [pc.DeadZone(-0.15, 0.2), pc.Backlash(0.1),
                                      pc.Saturation(-0.5, 0.5)], ids=lambda a: type(a).__name__)
@pytest.mark.parametrize("mode", pc.MODES)
def test_every_mode_runs_with_every_actuator(actuator, mode):
    cfg = replace(pc.PaperConfig(), actuator=actuator)
    r = pc.simulate(cfg, mode, "square", 6.0)
    assert np.all(np.isfinite(r.outputs["w"]))
    lo, hi = actuator.output_range if mode != "linear" else (-np.inf, np.inf)  # ideal
    assert np.all((r.outputs["T"] >= lo - 1e-12) & (r.outputs["T"] <= hi + 1e-12))


def test_figure_has_one_panel_per_kind(result):
    fig = beyond_figure(result, "sine")
    assert len(fig.axes) == 3
    assert "saturation" in fig.axes[2].get_title()
