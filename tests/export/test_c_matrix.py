"""Every exported mode x {double, float32} x every actuator kind, and float32 against double.

The matrix (7 controllers x 4 actuators x 2 precisions, 56 builds) is compiled once
for the module, each build with the strict flags (``-Wdouble-promotion
-Wfloat-conversion -pedantic -Werror``: a float32 build with a double left in it
fails). The double builds must reproduce :func:`pwlcomp.simulate` of the sampled
loop **exactly** over 20 s (they do the same operations in the same order). The
float32 builds are compared with the double ones: one step from the same
float-representable state within 1e-6 relative (a float's rounding is 6e-8 of
the value; a step is a few dozen roundings, the worst measured 3e-7), and over
the issue's 20 s closed loops (max |dw| <= 1e-5, max |du| <= 1e-4, the deviation
ratio within 0.01 percentage points).
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import warnings

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.export import CController, c_source, compile_c, drive, export_c
from pwlcomp.loops.discrete import controller_arrays
from pwlcomp.studies.measure import rms

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")

ACTUATORS = {
    "PiecewiseLinear": pc.PiecewiseLinear.from_paper(),
    "DeadZone": pc.DeadZone(-0.15, 0.2),
    "Saturation": pc.Saturation(-0.8, 0.8),
    "Backlash": pc.Backlash(0.1),
}
#: the exported controllers: (mode, use_nn); "v2 alone" is nn's lean build
CONTROLLERS = {"nn": ("nn", True), "v2 alone": ("nn", False), "torque_loop": ("torque_loop", True),
               "adaptive_inverse": ("adaptive_inverse", True), "inverse": ("inverse", True),
               "pwl": ("pwl", True), "linear": ("linear", True)}
PRECISIONS = ("double", "float32")


def _config(actuator: str, controller: str):
    use_nn = CONTROLLERS[controller][1]
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=ACTUATORS[actuator],
                              compensator=pc.CompensatorParams(use_nn=use_nn))
    return pc.design_for_sampling(cfg, 1e-3)


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    """``(actuator, controller, precision) -> CController``, or the compiler's error."""
    out = {}
    for a in ACTUATORS:
        for name, (mode, _) in CONTROLLERS.items():
            cfg = _config(a, name)
            for precision in PRECISIONS:
                folder = tmp_path_factory.mktemp("m")
                try:
                    src = export_c(cfg, folder, mode=mode, precision=precision)[1]
                    out[a, name, precision] = CController(compile_c(src), precision)
                except RuntimeError as exc:  # reported by the test of that build
                    out[a, name, precision] = exc
    return out


def _get(builds, *key):
    c = builds[key]
    if isinstance(c, Exception):
        pytest.fail(f"{key} did not compile warning-free: {c}")
    return c


MATRIX = [(a, c) for a in ACTUATORS for c in CONTROLLERS]


@pytest.mark.parametrize("actuator, controller", MATRIX)
def test_double_build_is_simulate_bit_for_bit(builds, actuator, controller):
    cfg, mode = _config(actuator, controller), CONTROLLERS[controller][0]
    c = _get(builds, actuator, controller, "double")
    c.reset()
    out = drive(cfg, c.step, "sine", 20.0, mode=mode)
    ref = pc.simulate(cfg, mode, "sine", 20.0, on_unbounded="ignore")
    np.testing.assert_array_equal(out["u"], ref.outputs["u"])
    np.testing.assert_array_equal(out["w"], ref.outputs["w"])


@pytest.mark.parametrize("actuator, controller", MATRIX)
def test_float32_step_is_the_double_step_to_float_rounding(builds, actuator, controller):
    cfg, mode = _config(actuator, controller), CONTROLLERS[controller][0]
    c64 = _get(builds, actuator, controller, "double")
    c32 = _get(builds, actuator, controller, "float32")
    x0 = controller_arrays(cfg, mode)[4]
    rng = np.random.default_rng(11)
    for _ in range(100):  # a state and inputs both builds hold exactly
        x = (x0 + rng.normal(scale=0.5, size=x0.shape)).astype(np.float32).astype(float)
        w_d, w, T = (float(v) for v in rng.normal(size=3).astype(np.float32))
        c64.states(len(x))[:] = x
        c32.states(len(x))[:] = x
        u64, u32 = c64.step(w_d, w, T), c32.step(w_d, w, T)
        assert abs(u32 - u64) <= 1e-6 * max(1.0, abs(u64))
        xn64 = c64.states(len(x)).copy()
        assert np.all(np.abs(c32.states(len(x)) - xn64) <= 1e-6 * np.maximum(1.0, np.abs(xn64)))


_DOUBLE_LEFT = re.compile(r"\bdouble\b|\b(tanh|sqrt|fabs|exp)\(|\bHUGE_VAL\b")
_LITERAL = re.compile(r"(?<![\w.])(0x[0-9a-f.]+p[+-]\d+|\d+\.\d*)(f?)(?![\w.])")


@pytest.mark.parametrize("controller", list(CONTROLLERS))
def test_float32_source_computes_in_float_only(controller):
    cfg, mode = _config("PiecewiseLinear", controller), CONTROLLERS[controller][0]
    header, source = c_source(cfg, mode, precision="float32")
    for text in (header, source):
        code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)  # comments may say "double"
        assert _DOUBLE_LEFT.search(code) is None
        literals = _LITERAL.findall(code)
        assert literals and all(suffix == "f" for _, suffix in literals)
    assert "float pwlcomp_step(void *state, float w_d, float w, float T);" in header
    assert "typedef float pwlcomp_real;" in header


def test_float32_rounds_each_parameter_to_the_nearest_float():
    cfg = pc.design_for_sampling(None, 1e-3)
    source = c_source(cfg, precision="float32")[1]
    kp = re.search(r"#define KP (\S+)f\n", source).group(1)
    assert float.fromhex(kp) == float(np.float32(cfg.pi.Kp)) != cfg.pi.Kp


def test_float32_outside_its_range_is_refused():
    cfg = pc.design_for_sampling(dataclasses.replace(
        pc.PaperConfig(), pi=pc.PIParams(Kp=1e-50)), 1e-3)
    with pytest.raises(ValueError, match="Kp = 1e-50 in float32: it is outside"):
        c_source(cfg, precision="float32")
    assert "#define KP 0x1" in c_source(cfg)[1]  # a double holds it


#: the issue's numbers, float32 against double, 20 s at 1 kHz
F32_CASES = {"designed": pc.design_for_sampling(None, 1e-3),
             "paper": pc.PaperConfig(sampling=pc.SamplingParams(1e-3))}


@pytest.fixture(scope="module")
def both_precisions(tmp_path_factory):
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pc.PwlcompWarning)  # the paper's delta: unstable
        for name, cfg in F32_CASES.items():
            for precision in PRECISIONS:
                src = export_c(cfg, tmp_path_factory.mktemp("f"), precision=precision)[1]
                out[name, precision] = CController(compile_c(src), precision)
    return out


@pytest.mark.parametrize("reference", ["sine", "square"])
@pytest.mark.parametrize("case", list(F32_CASES))
def test_float32_closed_loop_against_double(both_precisions, case, reference):
    cfg = F32_CASES[case]
    runs = {}
    for precision in PRECISIONS:
        c = both_precisions[case, precision]
        c.reset()
        runs[precision] = drive(cfg, c.step, reference, 20.0)
    assert np.max(np.abs(runs["float32"]["w"] - runs["double"]["w"])) <= 1e-5
    assert np.max(np.abs(runs["float32"]["u"] - runs["double"]["u"])) <= 1e-4
    lin = pc.simulate(cfg, "linear", reference, 20.0).outputs["w"]
    pwl = pc.simulate(cfg, "pwl", reference, 20.0).outputs["w"]
    pct = {p: 100 * rms(r["w"] - lin) / rms(pwl - lin) for p, r in runs.items()}
    assert abs(pct["float32"] - pct["double"]) <= 0.01
    assert pct["double"] > 0.5  # a ratio that means something (0.76 % ... 20 %)
