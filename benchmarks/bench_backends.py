"""Backends side by side, per 20 s of the paper's nn loop, and sweep throughput.

Run from the repository root::

    python benchmarks/bench_backends.py            # about a minute
    python benchmarks/bench_backends.py --rk45     # + blocks/RK45 (2 s horizon, scaled)

Rows (all on the same machine, in the same run):

* ``blocks/RK45``  python-control's interconnection with solve_ivp's default
  method (optional: about 150 s per 20 s, so it runs ``--rk45-duration``
  seconds and is scaled to 20 s);
* ``blocks/LSODA`` the same diagram with simulate's solver;
* ``fused``        ``simulate(..., backend="fused")``: everything a user pays
  (building the loop for its labels, integration, outputs, checks);
* ``reference``    the compiled fused right-hand side handed straight to
  ``solve_ivp(method="LSODA")`` at the same tolerances, grid and max_step, with
  LSODA's own finite-difference Jacobian: the issue's yardstick
  (fused must cost <= 1.5x this).

Times are the best of ``--repeat`` runs (``--sweep-repeat`` for the sweeps;
the machine is shared, and the best is the least disturbed); ``err`` is
max |w - w_tight| against a fused run at rtol 1e-10. Compilation is timed in
fresh processes with an empty numba cache (``NUMBA_CACHE_DIR``), then with
that cache filled.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import os
import platform
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import pwlcomp as pc  # noqa: E402
from pwlcomp import fused  # noqa: E402
from pwlcomp.solver import DEFAULT_ATOL, DEFAULT_MAX_STEP, DEFAULT_RTOL  # noqa: E402
from pwlcomp.sweeps import sweep  # noqa: E402

HORIZON = 20.0  # the figures are per 20 s of simulated time
TOLS = {"speed (rtol 1e-3, atol 1e-6)": (1e-3, 1e-6),
        f"simulate defaults (rtol {DEFAULT_RTOL:g}, atol {DEFAULT_ATOL:g})":
            (DEFAULT_RTOL, DEFAULT_ATOL)}


def machine() -> str:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import control  # noqa: PLC0415
    import numba  # noqa: PLC0415
    import scipy  # noqa: PLC0415

    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return (f"{cpu}; {os.cpu_count()} logical cores; load average {load}\n"
            f"Python {platform.python_version()}, numpy {np.__version__}, scipy "
            f"{scipy.__version__}, control {control.__version__}, numba {numba.__version__}")


def best(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


# -- compilation -------------------------------------------------------------
_PROBE = (
    "import time; t0 = time.perf_counter(); import pwlcomp.fused as f; "
    "t1 = time.perf_counter(); w = f.warm_up(); "
    "print(f'{t1 - t0:.3f} {w:.3f}')"
)


def compile_cost():
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache,
                   PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
        out = []
        for _ in range(2):  # cold: empty cache; warm: the cache the first one wrote
            res = subprocess.run([sys.executable, "-c", _PROBE], env=env, check=True,
                                 capture_output=True, text=True)
            out.append(tuple(float(v) for v in res.stdout.split()))
    return out


# -- per 20 s of the nn loop -----------------------------------------------------
def reference_run(cfg, duration, rtol, atol):
    """The yardstick: the compiled fused rhs, straight into solve_ivp's LSODA."""
    ref = pc.Sine()
    loop = pc.closed_loop(cfg, "nn", ref)
    p = fused.pack(cfg, "nn", ref, loop.state_labels)
    ext = np.zeros(fused.N_EXT)
    t = pc.time_grid(duration)

    def run():
        return solve_ivp(lambda s, y: fused._rhs(s, y, ext, np.inf, p), (0.0, duration),
                         np.array(loop.x0), method="LSODA", t_eval=t, rtol=rtol, atol=atol,
                         max_step=DEFAULT_MAX_STEP)

    return run


def backends(args):
    cfg = pc.PaperConfig()
    d = args.duration
    scale = HORIZON / d
    tight = pc.simulate(cfg, "nn", "sine", d, rtol=1e-10, atol=1e-12).outputs["w"]
    for label, (rtol, atol) in TOLS.items():
        rows = []
        sim = functools.partial(pc.simulate, cfg, "nn", "sine", rtol=rtol, atol=atol)
        if args.rk45 and rtol >= 1e-3:
            dr = min(args.rk45_duration, d)
            sec, r = best(functools.partial(sim, duration=dr, backend="blocks",
                                            method="RK45"), 1)
            err = np.max(np.abs(r.outputs["w"] - tight[:len(r.time)]))
            rows.append((f"blocks/RK45 ({dr:g} s, scaled)", sec * HORIZON / dr, err))
        sec, r = best(functools.partial(sim, duration=d, backend="blocks"), args.blocks_repeat)
        rows.append(("blocks/LSODA", sec * scale, np.max(np.abs(r.outputs["w"] - tight))))
        sec, r = best(functools.partial(sim, duration=d, backend="fused"), args.repeat)
        t_fused = sec * scale
        rows.append(("fused", t_fused, np.max(np.abs(r.outputs["w"] - tight))))
        sec, sol = best(reference_run(cfg, d, rtol, atol), args.repeat)
        t_ref = sec * scale
        rows.append(("reference (compiled rhs + LSODA)", t_ref,
                     np.max(np.abs(sol.y[0] - tight))))
        print(f"\n{label}: seconds per {HORIZON:g} s of the nn loop (61 states), sine")
        print(f"  {'backend':34s} {'s/20 s':>9s} {'x fused':>9s} {'err in w':>9s}")
        for name, sec20, err in rows:
            print(f"  {name:34s} {sec20:9.3f} {sec20 / t_fused:9.1f} {err:9.1e}")
        print(f"  fused / reference = {t_fused / t_ref:.2f} (issue: <= 1.5); reference "
              f"rhs calls {sol.nfev}, of which LSODA's Jacobian columns "
              f"{sol.njev * len(sol.y)}")


# -- sweep throughput ------------------------------------------------------------------
def sweep_throughput(args):
    cfg = pc.PaperConfig()
    kps = np.linspace(0.2, 0.6, args.runs)
    grid = [dataclasses.replace(cfg, pi=dataclasses.replace(cfg.pi, Kp=float(k))) for k in kps]
    kw = {"mode": "nn", "reference": "sine", "duration": HORIZON, "progress": False}
    t_serial, serial = best(functools.partial(sweep, grid, **kw), args.sweep_repeat)
    print(f"\nsweep: {args.runs} configs x (linear + nn), {HORIZON:g} s each, fused backend")
    print(f"  {'executor':40s} {'wall s':>8s} {'x serial':>9s} {'runs/s':>7s}  same?")
    print(f"  {'none (this process)':40s} {t_serial:8.2f} {1.0:9.2f} "
          f"{args.runs / t_serial:7.1f}  -")
    for n in (1, 2):
        def pooled(n=n):  # the pool's start-up and shut-down are counted
            with ProcessPoolExecutor(max_workers=n) as ex:
                return sweep(grid, executor=ex, **kw)

        sec, got = best(pooled, args.sweep_repeat)
        print(f"  {f'ProcessPoolExecutor({n}), incl. start-up':40s} {sec:8.2f} "
              f"{sec / t_serial:9.2f} {args.runs / sec:7.1f}  {got == serial}")
    if args.dask:
        from distributed import Client, LocalCluster  # noqa: PLC0415

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(fused.warm_up)  # load the compiled loop in each worker
            sec, got = best(functools.partial(sweep, grid, executor=client.get_executor(),
                                              **kw), args.sweep_repeat)
        print(f"  {'dask LocalCluster(2 procs), warm':40s} {sec:8.2f} "
              f"{sec / t_serial:9.2f} {args.runs / sec:7.1f}  {got == serial}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=HORIZON,
                    help="simulated seconds per timed run (figures are scaled to 20 s)")
    ap.add_argument("--repeat", type=int, default=5, help="repeats of the fast rows")
    ap.add_argument("--blocks-repeat", type=int, default=1, help="repeats of blocks/LSODA")
    ap.add_argument("--rk45", action="store_true", help="also time blocks/RK45 (slow)")
    ap.add_argument("--rk45-duration", type=float, default=2.0,
                    help="horizon of the blocks/RK45 run, scaled to 20 s")
    ap.add_argument("--runs", type=int, default=40, help="configs in the sweep")
    ap.add_argument("--sweep-repeat", type=int, default=2, help="repeats of each sweep")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile timing")
    ap.add_argument("--no-backends", action="store_true", help="skip the backend timing")
    ap.add_argument("--no-sweep", action="store_true", help="skip the sweep timing")
    ap.add_argument("--dask", action="store_true", help="also time a dask LocalCluster")
    args = ap.parse_args(argv)

    print(machine())
    if not args.no_compile:
        (imp_c, cold), (imp_w, warm) = compile_cost()
        print(f"\nfirst call of the fused loop: {cold:.2f} s with an empty numba cache "
              f"(compilation), {warm:.2f} s in a later process (cache hit); importing "
              f"pwlcomp.fused: {imp_w:.2f} s")
    fused.warm_up()
    if not args.no_backends:
        backends(args)
    if not args.no_sweep:
        sweep_throughput(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
