"""The fused backend against the block diagram it compiles.

Both backends integrate the same equations with LSODA at simulate's default
tolerances (rtol 1e-6): their difference is integration error, measured at
about 1e-6 in w. The issue's criterion, max |Δw| <= 1e-3, is asserted as such.
Horizons are short where the claim allows: 6.5 s of the sine covers more than a
period (2π s), 5.5 s of the square includes its first edge (at 5 s).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.loops.scenario import Scenario
from pwlcomp.nonlinearity import Backlash, DeadZone, Saturation
from pwlcomp.simulation.fused import continuous as fused
from pwlcomp.simulation.guard import Solver

TOL_W = 1e-3  # the agreement criterion
DURATION = {"sine": 6.5, "square": 5.5}


def _both(cfg, mode, reference, duration, **kwargs):
    blocks = pc.simulate(cfg, mode, reference, duration, backend="blocks", **kwargs)
    fast = pc.simulate(cfg, mode, reference, duration, backend="fused", **kwargs)
    return blocks, fast


def _max_diff(a, b, name):
    return float(np.max(np.abs(a.outputs[name] - b.outputs[name])))


@pytest.mark.parametrize("reference", ["sine", "square"])
@pytest.mark.parametrize("mode", pc.MODES)
def test_agrees_with_blocks_paper_config(mode, reference):
    blocks, fast = _both(pc.PaperConfig(), mode, reference, DURATION[reference])
    assert _max_diff(blocks, fast, "w") <= TOL_W
    # every output and state, not only w (measured: all below 3e-6)
    for name in pc.LOOP_OUTPUTS:
        assert _max_diff(blocks, fast, name) <= TOL_W, name
    assert np.max(np.abs(blocks.states - fast.states)) <= TOL_W


def test_response_looks_like_blocks():
    blocks, fast = _both(pc.PaperConfig(), "nn", "square", 0.5)
    np.testing.assert_array_equal(fast.time, blocks.time)
    for attr in ("output_labels", "state_labels", "input_labels", "ninputs", "noutputs",
                 "nstates", "sysname", "title", "issiso", "success", "message", "mode",
                 "reference", "squeeze", "transpose", "return_x", "params"):
        assert getattr(fast, attr) == getattr(blocks, attr), attr
    assert fast.inputs.shape == blocks.inputs.shape == (0, 51)
    assert fast.states.shape == blocks.states.shape == (61, 51)
    # same x0: exactly the diagram's for the compiled BDF; LSODA's dense output
    # at t = 0 (the blocks) carries a rounding error of the order of 1e-16
    x0 = pc.closed_loop(pc.PaperConfig(), "nn", "square").x0
    np.testing.assert_array_equal(fast.states[:, 0], x0)
    np.testing.assert_allclose(blocks.states[:, 0], x0, rtol=0, atol=1e-15)


_FRICTION = pc.PlantParams(friction=pc.Friction(coulomb=0.05, viscous=0.02))
_CASES = {
    "backlash": (dataclasses.replace(pc.PaperConfig(), actuator=Backlash(0.1)),
                 ("pwl", "inverse", "nn")),
    "deadzone": (dataclasses.replace(pc.PaperConfig(), actuator=DeadZone(-0.15, 0.2)),
                 ("pwl", "inverse", "nn")),
    "saturation": (dataclasses.replace(pc.PaperConfig(), actuator=Saturation(-0.5, 0.5)),
                   ("pwl", "inverse", "nn")),
    "friction+feedforward+robust": (
        dataclasses.replace(pc.PaperConfig(), plant=_FRICTION,
                            pi=pc.PIParams(feedforward=True, robust_gain=0.05)),
        pc.MODES,
    ),
}


@pytest.mark.parametrize("case", sorted(_CASES))
def test_agrees_with_blocks_other_configs(case):
    cfg, modes = _CASES[case]
    for mode in modes:
        blocks, fast = _both(cfg, mode, "square", 5.2)
        assert fast.state_labels == blocks.state_labels
        assert _max_diff(blocks, fast, "w") <= TOL_W, mode
        assert _max_diff(blocks, fast, "T") <= TOL_W, mode


def _ramp_then_hold(t):
    return min(t, 1.0) * 0.5


def test_agrees_with_blocks_callable_reference_and_disturbance():
    def disturbance(t):
        return 0.1 if t >= 1.0 else 0.0

    for mode in ("pwl", "nn"):
        blocks, fast = _both(pc.PaperConfig(), mode, _ramp_then_hold, 3.0,
                             disturbance=disturbance)
        assert _max_diff(blocks, fast, "w") <= TOL_W
        np.testing.assert_allclose(fast.outputs["w_d"], blocks.outputs["w_d"], atol=1e-12)


def test_other_methods():
    """The Jacobian goes to the implicit methods only; RK45 and BDF both work."""
    ref = pc.simulate(mode="pwl", reference="sine", duration=2.0, backend="fused")
    for method in ("RK45", "BDF"):
        r = pc.simulate(mode="pwl", reference="sine", duration=2.0, backend="fused",
                        method=method)
        assert _max_diff(ref, r, "w") <= 1e-4, method


def test_square_edges_are_segment_edges():
    t = pc.time_grid(20.0)
    edges, owned = fused._segments(t, pc.Square(), None)
    assert edges == [0.0, 5.0, 10.0, 15.0, 20.0]
    np.testing.assert_array_equal(np.concatenate(owned), np.arange(len(t)))
    assert t[owned[1][0]] == 5.0  # a grid time on an edge starts the next segment


def test_reference_takes_left_value_up_to_the_edge():
    cfg = pc.PaperConfig()
    p = fused.pack(Scenario(cfg, "pwl", pc.Square()))
    x, ext = np.zeros(2), np.zeros(fused.N_EXT)
    at_edge_left = fused._rhs(5.0, x, ext, np.nextafter(5.0, 0.0), p)
    at_edge_right = fused._rhs(5.0, x, ext, np.inf, p)
    assert at_edge_left[1] == 1.0 and at_edge_right[1] == -1.0  # xi' = e = w_d here


def test_compiled_jacobian_matches_finite_differences():
    cfg = pc.PaperConfig()
    loop = pc.closed_loop(cfg, "nn", pc.Sine())
    p = fused.pack(Scenario(cfg, "nn", pc.Sine()))
    rng = np.random.default_rng(1)
    x = np.array(loop.x0) + 0.1 * rng.standard_normal(loop.nstates)
    ext = np.zeros(fused.N_EXT)
    J = fused._jac(0.3, x, ext, np.inf, p)
    h = 1e-6
    for j in (0, 1, 2, 3, 10, loop.nstates - 1):
        dx = np.zeros_like(x)
        dx[j] = h
        col = (fused._rhs(0.3, x + dx, ext, np.inf, p)
               - fused._rhs(0.3, x - dx, ext, np.inf, p)) / (2 * h)
        np.testing.assert_allclose(J[:, j], col, rtol=1e-4, atol=1e-4 * np.max(np.abs(col)))


def test_every_compiled_function_carries_the_kernel_digest():
    if not fused.HAVE_NUMBA:  # pragma: no cover
        pytest.skip("numba is not installed")
    stamps = [f._cache._cache_file._source_stamp for f in fused._compiled()]
    assert len(stamps) >= 10 and all(s[1] == fused._KERNEL_DIGEST for s in stamps)


def test_cache_digest_covers_the_modules_compiled_in():
    """numba watches a compiled function's own file only; the digest must also see the
    kernels it composes and the constants it reads by name from other modules."""
    from pwlcomp import _jit
    from pwlcomp.simulation.fused import bdf as fused_bdf
    from pwlcomp.simulation.fused import sampled as fused_sampled

    package = Path(_jit.__file__).parent

    def closure(module):
        return {p.relative_to(package).as_posix() for p in _jit.source_closure(module.__file__)}

    cont = closure(fused_bdf)
    # DIVERGENCE_LIMIT is imported by name (a float: no module object to follow)
    assert {"simulation/fused/rhs.py", "simulation/guard.py", "compensators/nn.py",
            "nonlinearity/kernels.py", "signals/references.py", "compensators/torque_loop.py",
            "compensators/adaptive_inverse.py", "blocks/servo.py", "blocks/pi.py",
            "blocks/filter.py", "_jit.py"} <= cont
    samp = closure(fused_sampled)
    assert {"loops/discrete.py", "compensators/nn.py", "nonlinearity/kernels.py",
            "simulation/guard.py", "blocks/servo.py"} <= samp


def test_an_entry_compiled_from_other_kernels_is_never_loaded(tmp_path):
    """check_cache makes numba's stamp (own stamp, digest); numba then ignores an index
    written under another digest -- by any process, at any time (a process that had
    imported the old kernels and compiled after an edit). This holds numba's part of
    that contract to account, on its own index class."""
    from numba.core.caching import IndexDataCacheFile

    from pwlcomp import _jit
    from pwlcomp.simulation.fused import sampled as fused_sampled

    class Dispatcher:
        py_func = fused_sampled._run.py_func

        class _cache:
            _cache_file = IndexDataCacheFile(str(tmp_path), "f", "own")

    digest = _jit.check_cache([Dispatcher()])
    index = Dispatcher._cache._cache_file
    assert index._source_stamp == ("own", digest)
    assert _jit.check_cache([Dispatcher()]) == digest and index._source_stamp == ("own", digest)
    index.save("signature", b"compiled from the old kernels")
    assert index.load("signature") == b"compiled from the old kernels"
    edited = IndexDataCacheFile(str(tmp_path), "f", ("own", "another digest"))
    assert edited.load("signature") is None


@pytest.mark.parametrize("backend", ["blocks", "fused"])
def test_errors_become_simulation_errors(backend):
    def bad_disturbance(t):
        return [0.0, 1.0]  # two values for one signal

    with pytest.raises(pc.SimulationError, match="mode 'pwl' failed"):
        pc.simulate(mode="pwl", duration=1.0, backend=backend, disturbance=bad_disturbance)

    def lost(t):
        if t > 0.5:
            raise ValueError("sensor lost")
        return 0.0

    with pytest.raises(pc.SimulationError, match="sensor lost"):
        pc.simulate(mode="nn", reference=lost, duration=1.0, backend=backend)


def test_bad_disturbance_type_is_refused_like_blocks():
    with pytest.raises(TypeError, match="disturbance must be callable"):
        pc.simulate(mode="pwl", duration=1.0, backend="fused", disturbance=3.0)


def test_divergence_stops_both_backends_alike():
    def runaway(t):
        return 1e7 * t * t

    messages = []
    for backend in ("blocks", "fused"):
        with pytest.raises(pc.SimulationError, match="diverged") as info:
            pc.simulate(mode="linear", reference=runaway, duration=2.0, backend=backend)
        messages.append(str(info.value))
    assert messages[0] == messages[1]


def test_agrees_with_blocks_under_faults():
    from pwlcomp.signals import faults as faults

    cfg = pc.PaperConfig()
    wear = faults.ActuatorChange.scaled(cfg.actuator, 1.0, 0.7)
    step = faults.StepDisturbance(time=1.5, magnitude=0.1)
    for mode in ("pwl", "inverse", "nn"):
        blocks, fast = _both(cfg, mode, "sine", 3.0, actuator_change=wear, disturbance=step)
        assert _max_diff(blocks, fast, "w") <= TOL_W, mode
    noise = faults.MeasurementNoise(w_std=0.01, T_std=0.01, seed=3)
    blocks, fast = _both(cfg, "pwl", "sine", 1.0, noise=noise)  # blocks: slow under noise
    assert _max_diff(blocks, fast, "w") <= TOL_W
    assert _max_diff(blocks, fast, "e") <= TOL_W  # the measured error, w_d - (w + n_w)


# --------------------------------------------------------------------------
# the compiled BDF (method=None) converges to LSODA's tight solution
# --------------------------------------------------------------------------
def _convergence_cases():
    from pwlcomp.signals import faults as faults

    cfg = pc.PaperConfig()
    backlash = dataclasses.replace(cfg, actuator=Backlash(0.1))
    cases = {f"{m}, {r}": (cfg, m, r, {}) for m in pc.MODES for r in ("sine", "square")}
    cases.update({
        "nn, backlash": (backlash, "nn", "sine", {}),
        "pwl, backlash": (backlash, "pwl", "square", {}),
        "nn, noise": (cfg, "nn", "sine", {"noise": faults.MeasurementNoise(
            w_std=0.01, T_std=0.01, seed=0, sample_time=0.05)}),
        "nn, step": (cfg, "nn", "square", {"disturbance": faults.StepDisturbance(2.0, 0.3)}),
        "nn, wear": (cfg, "nn", "sine", {"actuator_change": faults.ActuatorChange.scaled(
            cfg.actuator, 2.0, 0.6)}),
    })
    return cases


_CONVERGENCE = _convergence_cases()


@pytest.mark.parametrize("case", sorted(_CONVERGENCE))
def test_compiled_bdf_converges_to_lsoda(case):
    """Error in w against LSODA at rtol 1e-11 shrinks with the tolerance, on every
    mode: measured over 20 s, 2e-7 to 5e-6 at rtol 1e-6 (LSODA itself: 2e-7 to
    3e-6), 1e-8 to 3e-8 at 1e-8 and 2e-10 to 6e-10 at 1e-10."""
    cfg, mode, ref, kwargs = _CONVERGENCE[case]
    duration = DURATION[ref]
    truth = pc.simulate(cfg, mode, ref, duration, method="LSODA", rtol=1e-11, atol=1e-13,
                        **kwargs).outputs["w"]
    for rtol, bound in ((1e-6, 2e-5), (1e-8, 2e-7), (1e-10, 5e-9)):
        r = pc.simulate(cfg, mode, ref, duration, rtol=rtol, atol=rtol * 1e-2, **kwargs)
        err = float(np.max(np.abs(r.outputs["w"] - truth)))
        assert err <= bound, (rtol, err)
    stats = {}  # and it was the compiled integrator that ran, not solve_ivp
    fused.simulate_fused(Scenario(cfg, mode, ref, t=pc.time_grid(1.0), **kwargs),
                         Solver(rtol=1e-6, atol=1e-8), stats=stats)
    assert stats["status"] == 0 and stats["steps"] > 0


def test_compiled_divergence_is_reported_where_it_happens():
    """The compiled BDF's own divergence stop (a compiled reference: no LSODA fallback),
    in a run cut into segments shorter than the output step by the noise samples: once
    reported at t = 0, since such a segment owns no output sample."""
    noise = pc.MeasurementNoise(w_std=1e-3, seed=1, sample_time=1e-3)
    messages = []
    for backend in ("fused", "blocks"):
        with pytest.raises(pc.SimulationError, match="diverged") as info:
            pc.simulate(None, "linear", pc.Sine(amplitude=2e7), 1.0, backend=backend,
                        noise=noise)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert "failed at t = 0.18 s" in messages[0]


@pytest.mark.parametrize("backend, method", [("fused", "auto"), ("fused", "LSODA"),
                                             ("blocks", "auto")])
def test_a_blow_up_between_two_samples_is_divergence_on_every_path(backend, method):
    """The state passes DIVERGENCE_LIMIT before the first output sample: the solve_ivp
    paths once said "solver stopped early (a very stiff ... loop)" instead."""
    with pytest.raises(pc.SimulationError, match=r"failed at t = 0 s: diverged"):
        pc.simulate(None, "linear", pc.Sine(amplitude=1e11), 1.0, backend=backend,
                    method=method)


_NO_ARRAY_CHECK = """
import dataclasses
from numba.core import types
from numba.core.registry import CPUDispatcher
import pwlcomp as pc
from pwlcomp.simulation.fused import bdf, rhs, sampled
pc.simulate(mode="nn", duration=0.5)
pc.simulate(mode="adaptive_inverse", duration=0.5, method="LSODA")
pc.simulate(dataclasses.replace(pc.PaperConfig(), sampling=pc.SamplingParams(1e-3)), "nn",
            "sine", 0.1)
def holds_array(t):
    return isinstance(t, types.Array) or (
        isinstance(t, types.BaseTuple) and any(holds_array(e) for e in t.types))
for module in (bdf, rhs, sampled):
    for name, f in vars(module).items():
        if isinstance(f, CPUDispatcher) and f.targetoptions.get("_nrt") is False:
            for cres in f.overloads.values():
                print(name, holds_array(cres.signature.return_type))
"""


def test_the_functions_compiled_without_reference_counting_return_no_array(tmp_path):
    # _nrt=False (the compiled loops' per-step functions) skips numba's reference
    # counting; an array returned from such a function to a caller that counts references
    # is released once too often, and the heap is corrupted later (it was: _rhs_into
    # returned its dx, and loading the next cached function aborted with "malloc():
    # unaligned tcache chunk"). So none may return one, nor a tuple holding one. Compiled
    # afresh in a process of its own (an empty cache): a callee loaded with its caller
    # from the cache has no signature of its own to read.
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", _NO_ARRAY_CHECK], capture_output=True,
                          text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    seen = dict(line.split() for line in proc.stdout.splitlines())
    assert {"_run", "_rhs_into", "_attempt", "_newton", "_jac_columns", "_signals"} <= set(seen)
    assert [name for name, returns in seen.items() if returns != "False"] == []
