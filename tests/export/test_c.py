"""The exported C controller: compiles warning-free, bit for bit the discrete step.

The C mirrors :func:`pwlcomp.loops.discrete.controller_step` operation for operation
and calls the same C library functions numba does, so single steps are
compared for exact equality, and a 20 s closed loop driven by the C step is
required to reproduce :func:`pwlcomp.simulate` to 1e-9 in w (the issue's
criterion; it is 0 in practice, and tests/export/test_c_matrix.py requires 0
for every mode and actuator). The rivals' and the lean build's random states
include the adaptive inverse's projection bounds and command history.
"""

from __future__ import annotations

import dataclasses
import shutil

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.export import CController, compile_c, drive, export_c
from pwlcomp.loops.discrete import CP, LAYOUT, controller_arrays, controller_step

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")

SIX = pc.PaperConfig(plant=pc.PlantParams(M=0.05, B=0.4), actuator=pc.PiecewiseLinear(
    [-1.0, -0.4, -0.1, 0.3, 0.9], [0.4, 1.6, 0.6, 1.2, 2.5, 0.8]))


def _compiled_step():
    from numba import njit

    @njit
    def step(x, w_d, w, T, cp, layout, gains, ik, iv, isl, ip):
        xn = np.empty_like(x)
        scratch = np.empty(max(x.shape[0], 1))
        u, _ = controller_step(x, xn, w_d, w, T, cp, layout, gains, ik, iv, isl, ip, scratch)
        return u, xn

    return step


STEP = _compiled_step()

CASES = {
    "nn, paper, euler": (pc.design_for_sampling(None, 1e-3), "nn"),
    "nn, paper, capped": (pc.design_for_sampling(None, 1e-3, method="capped"), "nn"),
    "nn, six segments": (pc.design_for_sampling(SIX, 1e-3), "nn"),
    "pwl": (pc.design_for_sampling(None, 2e-3), "pwl"),
    # PI's robust term (tanh and sign in pi_output) is off in every other case
    "pwl, robust PI": (pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), pi=pc.PIParams(robust_gain=0.4)), 2e-3), "pwl"),
    "nn, robust PI, delta 0": (pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), pi=pc.PIParams(robust_gain=0.4, delta=0.0)), 1e-3), "nn"),
    "inverse, paper": (pc.design_for_sampling(None, 1e-3), "inverse"),
    "inverse, dead zone": (pc.design_for_sampling(
        dataclasses.replace(pc.PaperConfig(), actuator=pc.DeadZone(-0.15, 0.2)), 1e-3),
        "inverse"),
    "inverse, backlash": (pc.design_for_sampling(
        dataclasses.replace(pc.PaperConfig(), actuator=pc.Backlash(0.1)), 1e-3), "inverse"),
    "nn, saturation, no v2": (pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), actuator=pc.Saturation(-0.8, 0.8),
        compensator=pc.CompensatorParams(use_robust=False, hidden=3)), 5e-4), "nn"),
    # the lean build: use_nn off leaves the hidden layer out of the C
    "v2 alone": (pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), compensator=pc.CompensatorParams(use_nn=False)), 1e-3), "nn"),
    "v2 alone, delta 0, capped": (pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), compensator=pc.CompensatorParams(use_nn=False, delta=0.0)), 1e-3,
        method="capped"), "nn"),
    "torque loop, paper": (pc.design_for_sampling(None, 1e-3), "torque_loop"),
    "torque loop, saturation": (pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), actuator=pc.Saturation(-0.8, 0.8)), 1e-3), "torque_loop"),
    # every built-in actuator has m0 = sqrt(m_min m_max) = 1: a division by 1 is exact
    # and would hide an operation order that differs from the Python kernel's
    "torque loop, m0 1.3": (pc.design_for_sampling(dataclasses.replace(
        SIX, torque_loop=pc.params.TorqueLoopParams(nominal_slope=1.3)), 1e-3), "torque_loop"),
    "nn, delay 2": (pc.design_for_sampling(None, 1e-3, delay=2), "nn"),
    "adaptive inverse, paper": (pc.design_for_sampling(None, 1e-3), "adaptive_inverse"),
    "adaptive inverse, delay 2": (pc.design_for_sampling(None, 1e-3, delay=2),
                                  "adaptive_inverse"),
    "adaptive inverse, six segments": (pc.design_for_sampling(SIX, 1e-3), "adaptive_inverse"),
    # no breakpoint: one slope, an empty map
    "adaptive inverse, backlash": (pc.design_for_sampling(
        dataclasses.replace(pc.PaperConfig(), actuator=pc.Backlash(0.1)), 1e-3),
        "adaptive_inverse"),
}


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def exported(request, tmp_path_factory):
    cfg, mode = CASES[request.param]
    out = tmp_path_factory.mktemp("c")
    paths = export_c(cfg, out, mode=mode)
    return cfg, mode, CController(compile_c(paths[1])), paths


def test_files_and_interface(exported):
    cfg, mode, c, (h, src) = exported
    assert (h.name, src.name) == ("pwlcomp_controller.h", "pwlcomp_controller.c")
    header = h.read_text()
    for sig in ("size_t pwlcomp_state_size(void);", "void pwlcomp_init(void *state);",
                "double pwlcomp_step(void *state, double w_d, double w, double T);"):
        assert sig in header
    text = src.read_text()
    assert "malloc" not in text and "#include <math.h>" in text
    assert [line for line in text.splitlines() if line.startswith("#include")] == [
        "#include <math.h>", '#include "pwlcomp_controller.h"']
    n = len(controller_arrays(cfg, mode)[4])
    assert c.size >= 8 * n


def test_init_is_the_configuration_s_initial_state(exported):
    cfg, mode, c, _ = exported
    x0 = controller_arrays(cfg, mode)[4]
    c.reset()
    np.testing.assert_array_equal(c.states(len(x0)), x0)


def _random_state(cfg, mode, x0, rng):
    """``x0`` perturbed; the adaptive inverse's slopes often at or past their bounds (the
    projection's branches), its command history anything."""
    x = x0 + rng.normal(scale=0.5, size=x0.shape)
    if mode == "adaptive_inverse":
        cp, layout = controller_arrays(cfg, mode)[:2]
        a, n = int(layout[LAYOUT.comp]), int(layout[LAYOUT.n_theta])
        for j in range(n):
            x[a + j] = rng.choice([x[a + j], cp[CP.m_lo], cp[CP.m_hi], cp[CP.m_lo] - 0.1,
                                   cp[CP.m_hi] + 0.5], p=[0.8, 0.05, 0.05, 0.05, 0.05])
    return x


def test_one_step_bit_for_bit_at_random_states(exported):
    cfg, mode, c, _ = exported
    cp, layout, gains, inv, x0, _ = controller_arrays(cfg, mode)
    rng = np.random.default_rng(7)
    for _ in range(200):
        x = _random_state(cfg, mode, x0, rng)
        w_d, w, T = rng.normal(size=3)
        c.states(len(x))[:] = x
        u_c = c.step(w_d, w, T)
        u_py, xn = STEP(x, w_d, w, T, cp, layout, gains, *inv)
        assert u_c == u_py
        np.testing.assert_array_equal(c.states(len(x)), xn)


@pytest.mark.parametrize("case", ["nn, paper, euler", "nn, six segments", "nn, paper, capped",
                                  "nn, delay 2", "adaptive inverse, delay 2"])
@pytest.mark.parametrize("reference", ["sine", "square"])
def test_closed_loop_reproduces_simulate(case, reference, tmp_path):
    cfg, mode = CASES[case]
    c = CController(compile_c(export_c(cfg, tmp_path, mode=mode)[1]))
    out = drive(cfg, c.step, reference, 20.0)
    ref = pc.simulate(cfg, mode, reference, 20.0)
    assert np.max(np.abs(out["w"] - ref.outputs["w"])) <= 1e-9
    assert np.max(np.abs(out["u"] - ref.outputs["u"])) <= 1e-9


def test_quantised_measurements_and_no_delay(tmp_path):
    cfg = pc.design_for_sampling(None, 1e-3, delay=0, w_quantum=1e-3, T_quantum=1e-3)
    c = CController(compile_c(export_c(cfg, tmp_path)[1]))
    out = drive(cfg, c.step, "sine", 5.0)
    ref = pc.simulate(cfg, "nn", "sine", 5.0)
    assert np.max(np.abs(out["w"] - ref.outputs["w"])) <= 1e-9


def test_without_sampling_is_refused(tmp_path):
    with pytest.raises(ValueError, match="config.sampling must be set to export"):
        export_c(pc.PaperConfig(), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_bad_mode_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown mode 'pid'"):
        export_c(pc.design_for_sampling(None, 1e-3), tmp_path, mode="pid")


def test_compiler_errors_are_reported(tmp_path):
    bad = tmp_path / "pwlcomp_controller.c"
    bad.write_text("int f(void) { return; }\n")
    with pytest.raises(RuntimeError, match="cc failed"):
        compile_c(bad)


def test_a_failed_export_leaves_the_previous_pair(tmp_path, monkeypatch):
    """The header and the source are one set: when the source cannot be written (here a
    full disk while it is staged), the previous header stays, not a new header (with
    another Ts) beside the old source."""
    from pwlcomp import _io

    first = export_c(pc.design_for_sampling(None, 1e-3), tmp_path)
    before = [p.read_bytes() for p in first]
    stage = _io._stage

    def full_disk(path, data):
        if path.name == first[1].name:
            raise OSError(28, "No space left on device")
        return stage(path, data)

    monkeypatch.setattr(_io, "_stage", full_disk)
    with pytest.raises(OSError, match="No space left"):
        export_c(pc.design_for_sampling(None, 2e-3), tmp_path)
    assert [p.read_bytes() for p in first] == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in first)


def test_export_c_is_the_function_and_no_module_hides_it(tmp_path):
    """``pwlcomp.export_c`` is the function (its module was ``pwlcomp/export_c.py``, so
    ``pc.export_c(cfg, out)`` failed with "'module' object is not callable")."""
    import importlib.util

    import pwlcomp.export as ex

    assert importlib.util.find_spec("pwlcomp.export_c") is None
    assert ex.export_c is pc.export_c and callable(pc.export_c)
    assert [p.name for p in pc.export_c(pc.design_for_sampling(None, 1e-3), tmp_path)] == [
        "pwlcomp_controller.h", "pwlcomp_controller.c"]


