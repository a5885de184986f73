"""The build's compilation covers every path a user takes (``simulation.fused.precompile``).

``setup.py`` compiles the two fused loops into the wheel by running each once
(:data:`pwlcomp.simulation.fused.precompile.LOOPS`). That only helps if every other run shares
those compiled signatures: a run that hands the compiled loop an argument of
another type (an int array, a non-contiguous one, another tuple layout)
would compile a second signature on the user's machine, and the first run
after an install would pay for it again. This runs the precompile's loops in
a fresh interpreter, then every mode, reference kind, actuator kind, fault,
the sampled loop's options and a Monte Carlo draw, and checks that no entry
point gained a signature.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import json
from dataclasses import replace

import numpy as np

import pwlcomp as pc
from pwlcomp.simulation.fused import bdf as fused_bdf, precompile as _precompile
from pwlcomp.simulation.fused import rhs as fused_rhs, sampled as fused_sampled

for loop in _precompile.LOOPS.values():
    loop()

ENTRY = {"integrate": fused_bdf._integrate, "outputs": fused_rhs._outputs,
         "sampled": fused_sampled._run}


def signatures():
    return {name: [str(s) for s in d.signatures] for name, d in ENTRY.items()}


before = signatures()
cfg = pc.PaperConfig()
backlash = replace(cfg, actuator=pc.Backlash(0.2))


def faults(c):
    return {"disturbance": pc.StepDisturbance(0.2, 0.1),
            "noise": pc.MeasurementNoise(1e-3, 1e-2, 1),
            "actuator_change": pc.ActuatorChange.scaled(c.actuator, 0.2, 0.8)}


for c in (cfg, backlash):
    for mode in pc.MODES:
        for ref in ("sine", "square", lambda t: 0.5 * np.sin(t)):
            pc.simulate(c, mode, ref, 0.4, on_unbounded="ignore")
        pc.simulate(c, mode, "sine", 0.4, on_unbounded="ignore", **faults(c))
pc.simulate(cfg, "inverse", "sine", 0.4, inverse_model=cfg.actuator.scaled(1.2))
pc.monte_carlo(cfg, 2, duration=0.4)
for sampling in (pc.SamplingParams(1e-3), pc.SamplingParams(2e-3, 0, 1e-3, 1e-2, "capped")):
    for c in (cfg, backlash):
        for mode in pc.MODES:
            pc.simulate(replace(c, sampling=sampling), mode, "square", 0.2,
                        on_unbounded="ignore", **faults(c))
print(json.dumps({"before": before, "after": signatures()}))
"""


def test_every_path_runs_the_precompiled_signatures():
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path, "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    seen = json.loads(out.stdout.strip().splitlines()[-1])
    for name, sigs in seen["before"].items():
        assert len(sigs) == 1, f"the precompile compiled {name} {len(sigs)} times: {sigs}"
    added = {name: [s for s in sigs if s not in seen["before"][name]]
             for name, sigs in seen["after"].items()}
    assert not any(added.values()), f"compiled beyond the precompile: {added}"


LOADS = r"""
import json
import pwlcomp.simulation.fused.continuous as f
from pwlcomp.simulation.fused import bdf as fused_bdf, precompile as _precompile
from pwlcomp.simulation.fused import sampled as fused_sampled

warm = f.compiled_cache_is_warm()
for loop in _precompile.LOOPS.values():
    loop()
print(json.dumps({"warm": warm, "hits": [len(d.stats.cache_hits) for d in
                                         (fused_bdf._integrate, fused_sampled._run)],
                  "misses": [len(d.stats.cache_misses) for d in
                             (fused_bdf._integrate, fused_sampled._run)]}))
"""


def test_the_build_step_ships_a_cache_that_loads_where_the_package_is_installed(tmp_path):
    """setup.py's build_py leaves numba's cache in the built package, and a copy of it
    elsewhere (as ``pip install`` makes: new paths, new modification times) loads
    both loops from it instead of compiling them."""
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    env["MPLBACKEND"] = "Agg"
    built = tmp_path / "build"
    out = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib",
                          str(built)], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=900, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    cache = built / "pwlcomp" / "simulation" / "fused" / "__pycache__"
    for entry in ("bdf._integrate-", "sampled._run-"):
        assert any(cache.glob(entry + "*.nbi")), sorted(p.name for p in cache.iterdir())
    assert not list(built.rglob("*.pyc")), "the build ships .pyc files"
    site = tmp_path / "site"
    shutil.copytree(built, site)  # new paths and modification times, the same contents
    env["PYTHONPATH"] = str(site)
    run = subprocess.run([sys.executable, "-c", LOADS], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600, check=False)
    assert run.returncode == 0, run.stderr[-3000:]
    seen = json.loads(run.stdout.strip().splitlines()[-1])
    assert seen == {"warm": True, "hits": [1, 1], "misses": [0, 0]}


WARM = r"""
import sys
import pwlcomp.simulation.fused.continuous as f
print(f.compiled_cache_is_warm())
if sys.argv[1] == "then-another-cpu":
    from numba.core import codegen
    codegen.JITCPUCodegen.magic_tuple = lambda self: ("x86_64-other", "other-cpu", "")
    print(f.compiled_cache_is_warm())
"""


def test_compiled_cache_is_warm_says_when_the_next_run_compiles(tmp_path):
    """True once a loop is cached for this CPU (what the first test's moved copy saw);
    False for an empty cache, and for a cache compiled for another CPU (a wheel built
    elsewhere), so that reproduce announces the compilation instead of hanging."""
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path, "MPLBACKEND": "Agg"}
    env.pop("NUMBA_CACHE_DIR", None)
    empty = dict(env, NUMBA_CACHE_DIR=str(tmp_path / "empty"))
    # the source tree's own cache (loaded, or compiled if no other test has yet)
    subprocess.run([sys.executable, "-c", "import pwlcomp.simulation.fused as f; f.warm_up()"],
                   env=env, check=True, timeout=600)
    mine = subprocess.run([sys.executable, "-c", WARM, "then-another-cpu"], env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=600, check=True)
    none = subprocess.run([sys.executable, "-c", WARM, "-"], env=empty, cwd=tmp_path,
                          capture_output=True, text=True, timeout=600, check=True)
    runs = dict(zip(("this cpu", "other cpu"), mine.stdout.split()[-2:], strict=True))
    runs["empty"] = none.stdout.split()[-1]
    assert runs == {"empty": "False", "this cpu": "True", "other cpu": "False"}


@pytest.mark.parametrize("value", ["0", "off"])
def test_pwlcomp_precompile_off_builds_without_the_cache(tmp_path, value):
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    env["PWLCOMP_PRECOMPILE"] = value
    built = tmp_path / "build"
    out = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib",
                          str(built)], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=300, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    assert (built / "pwlcomp" / "simulation" / "fused" / "bdf.py").is_file()
    assert not list(built.rglob("*.nbi"))
