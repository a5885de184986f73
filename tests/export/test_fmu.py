"""The controller as an FMI 2.0 / 3.0 Co-Simulation FMU, loaded and checked by FMPy.

Independent references: FMPy's validator (the FMI schemas and rules), FMPy's own
simulation loop (``simulate_fmu``), and :func:`pwlcomp.simulate` of the sampled
loop. The FMU's double controller does the exported C's operations, so ``u``
must come back **exactly** (the issue allows 1e-12 in the closed loop; it is 0).
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.blocks.servo import plant_step
from pwlcomp.export import CController, compile_c, export_c, export_fmu, fmu_files
from pwlcomp.nonlinearity.kernels import actuator_output, actuator_sample

fmpy = pytest.importorskip("fmpy", reason="the FMU tests need FMPy (the test extra)")
pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

DESIGNED = pc.design_for_sampling(None, 1e-3)
#: measurement quanta (applied inside the FMU) and two samples of delay (a buffer of one)
QUANTISED_D2 = pc.design_for_sampling(None, 1e-3, delay=2, w_quantum=1e-3, T_quantum=1e-3)
FMUS = {"fmi2": (DESIGNED, 2, "nn", "double"), "fmi3": (DESIGNED, 3, "nn", "double"),
        "fmi3 quantised delay 2": (QUANTISED_D2, 3, "nn", "double"),
        "fmi2 adaptive delay 2": (QUANTISED_D2, 2, "adaptive_inverse", "double"),
        "fmi2 float32": (DESIGNED, 2, "nn", "float32")}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = {}
    for name, (cfg, fmi, mode, precision) in FMUS.items():
        path = tmp_path_factory.mktemp("fmu") / "controller.fmu"
        export_fmu(cfg, path, fmi=fmi, mode=mode, precision=precision)
        out[name] = (path, extract(str(path)))
    return out


class Instance:
    """One FMU instance, FMI 2 or 3, in step mode: ``step(t, w_d, w, T) -> u``."""

    def __init__(self, unzipped, name="i", guid=None, step_size=None):
        md = read_model_description(unzipped)
        self.fmi = int(md.fmiVersion[0])
        cls = FMU2Slave if self.fmi == 2 else FMU3Slave
        self.fmu = cls(guid=md.guid if guid is None else guid, unzipDirectory=unzipped,
                       modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu.instantiate()
        if self.fmi == 2:
            self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, w_d, w, T):
        vrs = [self.vr["w_d"], self.vr["w"], self.vr["T"]]
        if self.fmi == 2:
            self.fmu.setReal(vrs, [w_d, w, T])
        else:
            self.fmu.setFloat64(vrs, [w_d, w, T])

    def get(self, name):
        get = self.fmu.getReal if self.fmi == 2 else self.fmu.getFloat64
        return get([self.vr[name]])[0]

    def step(self, t, h, w_d, w, T):
        self.set(w_d, w, T)
        self.fmu.doStep(t, h)
        return self.get("u")

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.mark.parametrize("name", list(FMUS))
def test_fmpy_validate_finds_no_problems(fmus, name):
    assert validate_fmu(str(fmus[name][0])) == []


def test_the_fmpy_command_validates_both_versions(fmus):
    for name in ("fmi2", "fmi3"):
        run = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmus[name][0])],
                             capture_output=True, text=True, check=False)
        assert run.returncode == 0 and "No problems found." in run.stdout


@pytest.mark.parametrize("name", ["fmi2", "fmi3"])
def test_the_model_description(fmus, name):
    md = read_model_description(str(fmus[name][0]))
    assert md.fmiVersion == name[-1] + ".0"
    assert md.coSimulation.canHandleVariableCommunicationStepSize is False
    assert md.defaultExperiment.stepSize == "0.001"
    if name == "fmi3":
        assert float(md.coSimulation.fixedInternalStepSize) == 1e-3
    v = {x.name: x for x in md.modelVariables}
    assert [v[n].causality for n in ("w_d", "w", "T", "u")] == ["input"] * 3 + ["output"]
    assert float(v["Ts"].start) == 1e-3 and v["Ts"].variability == "constant"
    names = zipfile.ZipFile(fmus[name][0]).namelist()
    assert {"sources/pwlcomp_controller.c", "sources/pwlcomp_controller.h",
            "sources/pwlcomp_fmu.c"} <= set(names)
    assert any(n.startswith("binaries/") and n.endswith(".so") for n in names)


def _inputs(cfg, mode="nn", reference="sine", duration=20.0):
    """``simulate``'s w_d, w and T held over the previous interval, on the sample grid."""
    ref = pc.simulate(cfg, mode, reference, duration)
    T0 = float(actuator_output(0, 0.0, 0.0, *cfg.actuator.kernel()[1:]))  # P(0), static map
    T_held = np.concatenate(([T0], ref.outputs["T"][:-1]))
    sig = np.zeros(len(ref.time), dtype=[("time", float), ("w_d", float), ("w", float),
                                         ("T", float)])
    sig["time"], sig["w_d"], sig["w"], sig["T"] = (ref.time, ref.outputs["w_d"],
                                                   ref.outputs["w"], T_held)
    return ref, sig


@pytest.mark.parametrize("name", ["fmi2", "fmi3"])
def test_simulate_fmu_reproduces_u_one_sample_later(fmus, name):
    ref, sig = _inputs(DESIGNED)
    res = simulate_fmu(str(fmus[name][0]), start_time=0.0, stop_time=20.0,
                       output_interval=1e-3, input=sig, output=["u"])
    np.testing.assert_array_equal(res["time"], ref.time)
    assert res["u"][0] == 0.0  # nothing computed yet: the held command before the first
    np.testing.assert_array_equal(res["u"][1:], ref.outputs["u"][:-1])


def _closed_loop(instance, cfg, reference, duration):
    """The FMU against the exact ZOH plant: its output at t_k is held over [t_k, t_k+1)."""
    s, p = cfg.sampling, cfg.plant
    k = cfg.actuator.kernel()
    t = np.arange(round(duration / s.Ts) + 1) * s.Ts
    ref = pc.Sine() if reference == "sine" else pc.Square()
    w, m = 0.0, 0.0
    T_held = float(actuator_output(k.kind, m, 0.0, k.knots, k.values, k.slopes, k.params))
    out = {"w": np.empty(len(t)), "y": np.empty(len(t))}
    for i, tk in enumerate(t):
        y = instance.get("u")                        # u_(k - delay), from the last doStep
        instance.step(tk, s.Ts, ref(tk)[0], w, T_held)
        T, m = actuator_sample(k.kind, m, y, k.knots, k.values, k.slopes, k.params, s.Ts)
        out["w"][i], out["y"][i] = w, y
        w = plant_step(w, T, 0.0, p.M, p.B, 0.0, 0.0, 1.0, s.Ts, 0)
        T_held = T
    return out


@pytest.mark.parametrize("name, reference", [("fmi2", "square"), ("fmi3", "sine"),
                                             ("fmi3 quantised delay 2", "sine"),
                                             ("fmi2 adaptive delay 2", "square")])
def test_closed_loop_with_the_exact_plant_equals_simulate(fmus, name, reference):
    cfg, _, mode, _ = FMUS[name]
    inst = Instance(fmus[name][1])
    out = _closed_loop(inst, cfg, reference, 20.0)
    inst.free()
    ref = pc.simulate(cfg, mode, reference, 20.0)
    d = cfg.sampling.delay
    assert np.max(np.abs(out["w"] - ref.outputs["w"])) <= 1e-12
    # the command applied at t_k is u_(k-d), zero before
    applied = np.concatenate((np.zeros(d), ref.outputs["u"][:-d]))
    assert np.max(np.abs(out["y"] - applied)) <= 1e-12


def test_float32_fmu_is_the_float32_c_build(fmus, tmp_path):
    """Inputs as doubles, rounded to float inside: the same u as the float32 library fed the
    same doubles (ctypes rounds them the same way)."""
    ref, sig = _inputs(DESIGNED, duration=2.0)
    res = simulate_fmu(str(fmus["fmi2 float32"][0]), start_time=0.0, stop_time=2.0,
                       output_interval=1e-3, input=sig, output=["u"])
    c = CController(compile_c(export_c(DESIGNED, tmp_path, precision="float32")[1]), "float32")
    u = [c.step(a, b, T) for a, b, T in zip(sig["w_d"], sig["w"], sig["T"], strict=True)]
    np.testing.assert_array_equal(res["u"][1:], u[:-1])
    # float32, not the double controller: fed the double loop's signals open loop, its state
    # drifts from the double's (closed, test_c_matrix: |du| <= 1e-4, 3.3e-6 measured)
    assert 0 < np.max(np.abs(res["u"][1:] - ref.outputs["u"][:-1])) < 1e-3


@pytest.mark.parametrize("name", ["fmi2", "fmi3"])
def test_a_step_other_than_Ts_is_an_error(fmus, name):
    inst = Instance(fmus[name][1])
    inst.step(0.0, 1e-3 * (1 + 1e-12), 1.0, 0.0, 0.0)   # t_(k+1) - t_k of an importer: fine
    with pytest.raises(FMICallException):
        inst.step(1e-3, 2e-3, 1.0, 0.0, 0.0)
    with pytest.raises(FMICallException):                   # and it stays failed
        inst.step(1e-3, 1e-3, 1.0, 0.0, 0.0)
    inst.fmu.freeInstance()


@pytest.mark.parametrize("name", ["fmi2", "fmi3"])
def test_a_wrong_guid_refuses_to_instantiate(fmus, name):
    with pytest.raises(Exception, match="[Ff]ailed to instantiate"):
        Instance(fmus[name][1], guid="{00000000-0000-0000-0000-000000000000}")


@pytest.mark.parametrize("name", ["fmi2", "fmi3"])
def test_two_instances_in_one_process_are_independent(fmus, name):
    rng = np.random.default_rng(5)
    inputs = rng.normal(size=(2, 200, 3))
    alone = []
    for j in range(2):
        inst = Instance(fmus[name][1], name=f"alone{j}")
        alone.append([inst.step(k * 1e-3, 1e-3, *inputs[j, k]) for k in range(200)])
        inst.free()
    a, b = Instance(fmus[name][1], "a"), Instance(fmus[name][1], "b")
    both = [[], []]
    for k in range(200):  # interleaved
        both[0].append(a.step(k * 1e-3, 1e-3, *inputs[0, k]))
        both[1].append(b.step(k * 1e-3, 1e-3, *inputs[1, k]))
    a.free()
    b.free()
    assert both == alone and alone[0] != alone[1]


def test_the_guid_is_a_hash_of_the_c_source():
    def token(files):
        md = files["modelDescription.xml"].decode()
        return md.split('guid="')[1].split('"')[0] if 'guid="' in md else None

    a = token(fmu_files(DESIGNED, fmi=2))
    assert a == token(fmu_files(DESIGNED, fmi=2)) and a.startswith("{") and len(a) == 38
    other = pc.design_for_sampling(None, 2e-3)
    assert token(fmu_files(other, fmi=2)) != a
    files = fmu_files(DESIGNED, fmi=2)
    assert f'#define TOKEN "{a}"' in files["sources/pwlcomp_fmu.c"].decode()


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy compile needs cmake")
@pytest.mark.parametrize("fmi", [2, 3])
def test_a_source_only_fmu_rebuilt_by_fmpy_compile_gives_the_same_u(fmus, tmp_path, fmi):
    path = export_fmu(DESIGNED, tmp_path / "src.fmu", fmi=fmi, binary=False)
    assert not any(n.startswith("binaries/") for n in zipfile.ZipFile(path).namelist())
    run = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(path)],
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    _, sig = _inputs(DESIGNED, duration=2.0)
    kw = dict(start_time=0.0, stop_time=2.0, output_interval=1e-3, input=sig, output=["u"])
    rebuilt = simulate_fmu(str(path), **kw)["u"]
    ours = simulate_fmu(str(fmus[f"fmi{fmi}"][0]), **kw)["u"]
    np.testing.assert_array_equal(rebuilt, ours)


@pytest.mark.parametrize("kwargs, kind, match", [
    (dict(fmi=4), ValueError, "fmi must be 2 or 3 .*got 4"),
    (dict(fmi="3"), ValueError, "fmi must be 2 or 3"),
    (dict(precision="half"), ValueError, "unknown precision 'half'"),
    (dict(mode="pid"), ValueError, "unknown mode 'pid'"),
    (dict(binary="yes"), TypeError, "binary"),
])
def test_bad_arguments(tmp_path, kwargs, kind, match):
    with pytest.raises(kind, match=match):
        export_fmu(DESIGNED, tmp_path / "c.fmu", **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_bad_paths_and_configurations(tmp_path):
    (tmp_path / "d.fmu").mkdir()
    with pytest.raises(IsADirectoryError, match="path is a directory"):
        export_fmu(DESIGNED, tmp_path / "d.fmu")
    with pytest.raises(ValueError, match=r"path must name a \.fmu file"):
        export_fmu(DESIGNED, tmp_path / "c.zip")
    with pytest.raises(TypeError, match="path must be a file path"):
        export_fmu(DESIGNED, None)
    with pytest.raises(ValueError, match="config.sampling must be set"):
        export_fmu(pc.PaperConfig(), tmp_path / "c.fmu")
    with pytest.raises(ValueError, match="sampling.delay must be >= 1 for an FMU"):
        export_fmu(dataclasses.replace(DESIGNED, sampling=pc.SamplingParams(1e-3, delay=0)),
                   tmp_path / "c.fmu")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.fmu"]


def test_without_fmpy_the_binary_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "fmpy", None)  # import fmpy fails
    with pytest.raises(RuntimeError, match=r'pip install "pwlcomp\[fmu\]"'):
        export_fmu(DESIGNED, tmp_path / "c.fmu")
    assert export_fmu(DESIGNED, tmp_path / "c.fmu", binary=False).exists()


def test_the_package_level_function(tmp_path):
    assert pc.export_fmu is export_fmu
    with pytest.warns(pc.PwlcompWarning, match="design_for_sampling"):
        pc.export_fmu(pc.PaperConfig(sampling=pc.SamplingParams(1e-3)), tmp_path / "p.fmu",
                      binary=False)
