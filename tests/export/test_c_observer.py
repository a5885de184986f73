"""The exported C without a torque sensor: the observer in ``pwlcomp_step``, bit for bit.

As for every exported controller (tests/export/test_c.py) the C mirrors
:func:`pwlcomp.loops.discrete.controller_step` operation for operation: one step
at random states is compared for exact equality (the observer's state among
them), and a 20 s closed loop driven by the C step must reproduce
:func:`pwlcomp.simulate` exactly. ``T`` is not read: a NaN ``T`` leaves ``u``
as it is (every comparison below feeds NaN or garbage to the C). Both
precisions compile under the strict flags (warnings are errors).
"""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.export import CController, c_source, compile_c, drive, export_c
from pwlcomp.loops.discrete import controller_arrays, controller_step

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")

OBS = pc.ObserverParams(2e-3)
V2 = dataclasses.replace(pc.PaperConfig(), compensator=pc.CompensatorParams(use_nn=False))
CASES = {
    "nn": (pc.design_for_sampling(None, 1e-3, observer=OBS), "nn"),
    "v2 alone (lean)": (pc.design_for_sampling(V2, 1e-3, observer=OBS), "nn"),
    "torque loop": (pc.design_for_sampling(None, 1e-3, observer=OBS), "torque_loop"),
    "adaptive inverse": (pc.design_for_sampling(None, 1e-3, observer=OBS), "adaptive_inverse"),
    "nn, tau 0, model plant, delay 2, capped": (pc.design_for_sampling(
        None, 1e-3, delay=2, method="capped",
        observer=pc.ObserverParams(0.0, pc.PlantParams(M=0.02, B=1.1))), "nn"),
}


def _step():
    from numba import njit

    @njit
    def step(x, w_d, w, T, cp, layout, gains, ik, iv, isl, ip):
        xn = np.empty_like(x)
        scratch = np.empty(max(x.shape[0], 1))
        u, _ = controller_step(x, xn, w_d, w, T, cp, layout, gains, ik, iv, isl, ip, scratch)
        return u, xn

    return step


STEP = _step()


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def exported(request, tmp_path_factory):
    cfg, mode = CASES[request.param]
    paths = export_c(cfg, tmp_path_factory.mktemp("obs"), mode=mode)
    return cfg, mode, CController(compile_c(paths[1])), paths


def test_the_observer_is_in_the_state_and_the_source(exported):
    cfg, mode, c, (h, src) = exported
    names = controller_arrays(cfg, mode)[5]
    assert names[names.index("w_prev") + 1] == "T_hat"
    text = src.read_text()
    assert "static double observer_step(double w, double w_prev, double T_prev)" in text
    assert "T = observer_step(w, s->x[" in text
    assert "No torque sensor: T is not read" in h.read_text()
    c.reset()
    np.testing.assert_array_equal(c.states(len(names)), controller_arrays(cfg, mode)[4])


def test_one_step_bit_for_bit_and_T_is_not_read(exported):
    cfg, mode, c, _ = exported
    cp, layout, gains, inv, x0, _ = controller_arrays(cfg, mode)
    rng = np.random.default_rng(11)
    for _ in range(200):
        x = x0 + rng.normal(scale=0.5, size=x0.shape)
        w_d, w, T = rng.normal(size=3)
        u_py, xn = STEP(x, w_d, w, T, cp, layout, gains, *inv)
        u_other, xn_other = STEP(x, w_d, w, -7.0 * T, cp, layout, gains, *inv)
        assert u_other == u_py
        np.testing.assert_array_equal(xn_other, xn)       # the Python step ignores T too
        for T_c in (T, math.nan):
            c.states(len(x))[:] = x
            assert c.step(w_d, w, T_c) == u_py
            np.testing.assert_array_equal(c.states(len(x)), xn)


@pytest.mark.parametrize("reference", ["sine", "square"])
def test_closed_loop_with_a_nan_torque_reproduces_simulate(exported, reference):
    cfg, mode, c, _ = exported
    c.reset()
    out = drive(cfg, lambda w_d, w, T: c.step(w_d, w, math.nan), reference, 20.0, mode=mode)
    ref = pc.simulate(cfg, mode, reference, 20.0)
    np.testing.assert_array_equal(out["w"], ref.outputs["w"])
    np.testing.assert_array_equal(out["u"], ref.outputs["u"])


@pytest.mark.parametrize("mode", ["nn", "torque_loop", "adaptive_inverse"])
def test_float32_build_compiles_warning_free_and_follows_the_double_one(mode, tmp_path):
    cfg = CASES["nn"][0]
    runs = {}
    for precision in ("double", "float32"):
        src = export_c(cfg, tmp_path / precision, mode=mode, precision=precision)[1]
        c = CController(compile_c(src), precision)    # -Werror -Wdouble-promotion ...
        runs[precision] = drive(cfg, lambda w_d, w, T, c=c: c.step(w_d, w, math.nan), "sine",
                                20.0, mode=mode)
    assert "float observer_step(float w, float w_prev, float T_prev)" in c_source(
        cfg, mode, precision="float32")[1]
    # the float32 tolerances of tests/export/test_c_matrix.py
    assert np.max(np.abs(runs["float32"]["w"] - runs["double"]["w"])) <= 1e-5
    assert np.max(np.abs(runs["float32"]["u"] - runs["double"]["u"])) <= 1e-4


def test_without_an_observer_the_source_is_unchanged_by_it():
    h, src = c_source(pc.design_for_sampling(None, 1e-3), "nn")
    assert "observer" not in src and "torque observer" not in h
    assert "T = " not in src.split("double pwlcomp_step")[1].split("return u;")[0].replace(
        "T_des = ", "")


def test_export_cli_says_T_is_not_read(capsys, tmp_path):
    from pathlib import Path

    from pwlcomp.cli import main

    example = Path(__file__).resolve().parents[2] / "examples" / "no_torque_sensor.toml"
    status = main(["export-c", "--config", str(example), "--mode", "torque_loop",
                   "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 0 and err == ""
    assert "no torque sensor (T not read: observer tau = 0.002 s)" in out
    status = main(["export-c", "--config", str(example), "--mode", "inverse",
                   "--out", str(tmp_path)])
    assert "no torque sensor" not in capsys.readouterr()[0]       # the inverse reads no T
