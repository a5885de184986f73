"""Backends side by side against a plain yardstick, per 20 s of the paper's nn loop.

Run from the repository root::

    python benchmarks/bench_backends.py            # about two minutes
    python benchmarks/bench_backends.py --quick    # the loop rows only, fewer repeats

Rows (all on the same machine, in the same run, interleaved so that a drift
of the machine's speed hits every row alike):

* ``yardstick``     a plain numba right-hand side of the paper's loop, written
  here from the paper's equations (Eqs. 5, 7, 10, 17, 24, 27, 32, 33 with the
  README's readings) and independent of pwlcomp's kernels, handed to
  ``solve_ivp(method="LSODA")`` with no Jacobian, at the same tolerances,
  ``max_step`` and output grid: what anyone would write in an afternoon;
* ``fused``         ``simulate(..., backend="fused")``, everything a user pays
  (the block diagram built for its labels, integration by the compiled BDF,
  outputs, checks);
* ``fused, LSODA``  the same with ``method="LSODA"``: pwlcomp's compiled
  right-hand side and Jacobian through ``solve_ivp`` (the default before);
* ``blocks/LSODA``  the python-control interconnection (``--blocks``; ``--rk45``
  adds solve_ivp's default method through it, over a short run scaled up).

Each time is the median of ``--repeat`` runs, with min-max; ``err`` is
max |w - w_tight| against LSODA at rtol 1e-11 on the yardstick's own
equations, and the yardstick's agreement with pwlcomp is printed. Also:
numba's first compilation (fresh processes, empty cache) against a cache hit,
``monte_carlo(n)`` and a sweep on one and two worker processes, and
(``--pattern``) the Jacobian's sparsity, checked numerically.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import pwlcomp as pc  # noqa: E402
from pwlcomp.loops.scenario import Scenario  # noqa: E402
from pwlcomp.simulation.fused import continuous as fused  # noqa: E402
from pwlcomp.simulation.guard import (  # noqa: E402
    DEFAULT_ATOL,
    DEFAULT_MAX_STEP,
    DEFAULT_RTOL,
    Solver,
)

HORIZON = 20.0  # the figures are per 20 s of simulated time
TOLS = {"rtol 1e-3, atol 1e-6": (1e-3, 1e-6),
        f"simulate's defaults (rtol {DEFAULT_RTOL:g}, atol {DEFAULT_ATOL:g})":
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


# -- the yardstick: the paper's nn loop, written here, once ---------------------------
@njit(cache=True)
def yardstick_rhs(t, x, M, B, Kp, Ki, pole, fgain, knots, slopes, L, S, Q, k, Kb, KZ1, KZ2,
                  KZ3, ZM, delta):
    """The paper's loop, sine reference: x = [w, xi, z, u_hat, V (6 x L, row-major), W].

    Plant M w' + B w = T (Eq. 7); PI T_des = Kp e + Ki xi (Eq. 10); filter
    z' = T_des - pole z, dT_des = fgain (T_des - pole z); actuator T = P(u_hat),
    continuous piecewise linear through 0 (Eq. 5); T~ = T_des - T (Eq. 17);
    x_nn = [1, e, w_d, T~, T, |Z|_F] (Eq. 24); u_hat' = Kb T~ + dT_des - W'sigma
    - v2 (Eq. 27) with v2 of Eq. (32) and sgn = tanh(./delta); the tuning law
    of Eq. (33).
    """
    w, xi, z, u = x[0], x[1], x[2], x[3]
    w_d = math.sin(t)
    e = w_d - w
    T_des = Kp * e + Ki * xi
    dT_des = fgain * (T_des - pole * z)
    # Eq. (5): P(u) with breakpoints u_l < 0 < u_r and slopes m_l2, m_l1, m_r1, m_r2
    ul, ur = knots[0], knots[1]
    ml2, ml1, mr1, mr2 = slopes[0], slopes[1], slopes[2], slopes[3]
    if u > ur:
        T = mr1 * ur + mr2 * (u - ur)
    elif u >= 0.0:
        T = mr1 * u
    elif u >= ul:
        T = ml1 * u
    else:
        T = ml1 * ul + ml2 * (u - ul)
    Tt = T_des - T
    nV = 6 * L
    V = x[4:4 + nV].reshape((6, L))
    W = x[4 + nV:]
    Zn = math.sqrt(np.sum(x[4:] ** 2))
    xnn = np.array([1.0, e, w_d, Tt, T, Zn])
    sig = np.tanh(xnn @ V)
    aT = abs(Tt)
    s = math.tanh(Tt / delta)
    Zb = Zn + ZM
    ae = abs(e)
    v2 = -KZ1 * Zb * (Tt + ae * s) - KZ2 * ae * s - KZ3 * Zb * Zb * s
    dx = np.empty_like(x)
    dx[0] = (T - B * w) / M
    dx[1] = e
    dx[2] = T_des - pole * z
    dx[3] = Kb * Tt + dT_des - (W[0] + W[1:] @ sig) - v2
    dx[4:4 + nV] = (-Q * aT * np.outer(xnn, sig) - k * Q * aT * V).ravel()
    dx[4 + nV] = -S * Tt - k * S * aT * W[0]
    dx[5 + nV:] = -S * sig * Tt - k * S * aT * W[1:]
    return dx


def yardstick_args(cfg):
    """The yardstick's parameters and initial state, from the config's plain numbers."""
    pl, pi, fl, c, act = cfg.plant, cfg.pi, cfg.filter, cfg.compensator, cfg.actuator
    if len(act.breakpoints) != 3 or act.breakpoints[1] != 0.0:
        raise SystemExit("the yardstick is the paper's actuator: breakpoints (u_l, 0, u_r)")
    knots = np.array([act.breakpoints[0], act.breakpoints[2]], dtype=float)
    slopes = np.array(act.slopes, dtype=float)
    args = (pl.M, pl.B, pi.Kp, pi.Ki, fl.pole, fl.gain, knots, slopes, c.hidden, c.S, c.Q,
            c.k, c.Kb, c.KZ1, c.KZ2, c.KZ3, c.ZM, c.delta)
    V0 = np.random.default_rng(c.seed).uniform(-1.0, 1.0, size=(6, c.hidden))
    x0 = np.concatenate(([0.0, 0.0, 0.0, 0.0], V0.ravel(), np.zeros(c.hidden + 1)))
    return args, x0


def yardstick_run(cfg, duration, rtol, atol):
    args, x0 = yardstick_args(cfg)
    t = pc.time_grid(duration)

    def run():
        return solve_ivp(lambda s, y: yardstick_rhs(s, y, *args), (0.0, duration), x0,
                         method="LSODA", t_eval=t, rtol=rtol, atol=atol,
                         max_step=DEFAULT_MAX_STEP)

    return run


# -- timing ------------------------------------------------------------------------
def interleaved(fns: dict, repeat: int) -> dict:
    """``{name: (times, last result)}``, the functions run in turn, ``repeat`` rounds."""
    out = {name: ([], None) for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            res = fn()
            out[name][0].append(time.perf_counter() - t0)
            out[name] = (out[name][0], res)
    return out


def spread(times) -> str:
    return f"{min(times):.3f}-{max(times):.3f}"


def backends(args):
    cfg = pc.PaperConfig()
    d = args.duration
    scale = HORIZON / d
    truth = yardstick_run(cfg, d, 1e-11, 1e-13)().y[0]
    _, x0 = yardstick_args(cfg)
    same_x0 = np.array_equal(x0, pc.closed_loop(cfg, "nn", "sine").x0)
    tight = pc.simulate(cfg, "nn", "sine", d, rtol=1e-11, atol=1e-13, method="LSODA")
    print(f"\nyardstick vs pwlcomp, both LSODA at rtol 1e-11: max |dw| = "
          f"{np.max(np.abs(truth - tight.outputs['w'])):.1e} over {d:g} s "
          f"(same initial state: {same_x0})")
    ratios = {}
    for label, (rtol, atol) in TOLS.items():
        sim = functools.partial(pc.simulate, cfg, "nn", "sine", d, rtol=rtol, atol=atol)
        fns = {
            "yardstick (plain numba rhs + LSODA)": yardstick_run(cfg, d, rtol, atol),
            "fused (compiled BDF, default)": sim,
            "fused, method='LSODA' (solve_ivp)": functools.partial(sim, method="LSODA"),
        }
        res = interleaved(fns, args.repeat)
        if args.blocks:
            res.update(interleaved({"blocks/LSODA": functools.partial(sim, backend="blocks")},
                                   1))
        if args.rk45 and rtol >= 1e-3:  # a shorter run, scaled to the horizon below
            dr = min(args.rk45_duration, d)
            t0 = time.perf_counter()
            r = pc.simulate(cfg, "nn", "sine", dr, rtol=rtol, atol=atol, backend="blocks",
                            method="RK45")
            sec = (time.perf_counter() - t0) * d / dr
            w = np.full(len(truth), np.nan)  # its error over its own horizon
            w[:len(r.time)] = r.outputs["w"]
            res[f"blocks/RK45 ({dr:g} s, scaled)"] = ([sec], SimpleNamespace(y=[w]))
        base = statistics.median(res["yardstick (plain numba rhs + LSODA)"][0]) * scale
        print(f"\n{label}: seconds per {HORIZON:g} s of the nn loop (61 states), sine; "
              f"median of {args.repeat} (min-max)")
        print(f"  {'':38s} {'s/20 s':>8s} {'min-max':>13s} {'x yard':>7s} {'err in w':>9s}")
        for name, (times, r) in res.items():
            w = r.y[0] if hasattr(r, "y") else r.outputs["w"]
            med = statistics.median(times) * scale
            print(f"  {name:38s} {med:8.4f} {spread([x * scale for x in times]):>13s} "
                  f"{med / base:7.2f} {np.nanmax(np.abs(w - truth)):9.1e}")
            ratios[label, name] = med / base
        fused_times = res["fused (compiled BDF, default)"][0]
        yard_times = res["yardstick (plain numba rhs + LSODA)"][0]
        pairs = [a / b for a, b in zip(fused_times, yard_times, strict=True)]
        print(f"  fused / yardstick, pair by pair: median {statistics.median(pairs):.2f} "
              f"(min-max {min(pairs):.2f}-{max(pairs):.2f}; issue 14: <= 0.5)")
        stats = {}
        fused.simulate_fused(Scenario(cfg, "nn", pc.Sine(), t=pc.time_grid(d)),
                             Solver(rtol=rtol, atol=atol, max_step=DEFAULT_MAX_STEP),
                             stats=stats)
        print("  fused's BDF: {steps:.0f} steps, {nrej:.0f} rejected, {nfev:.0f} rhs "
              "evaluations, {njev:.0f} full and {npjev:.0f} partial Jacobians, "
              "{nlu:.0f} LU".format(**stats))
    return ratios


# -- compilation ----------------------------------------------------------------------
_PROBE = (
    "import time; t0 = time.perf_counter(); import pwlcomp.simulation.fused.continuous as f; "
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


# -- many runs --------------------------------------------------------------------------
def many_runs(args):
    print(f"\nmonte_carlo(n={args.mc}) (linear + pwl + nn per draw, 20 s each), and a sweep "
          f"of {args.runs} configs (linear + nn)")
    print(f"  {'':44s} {'wall s':>8s} {'runs/s':>8s}")
    grid = [pc.PaperConfig(pi=pc.PIParams(Kp=float(k))) for k in np.linspace(0.2, 0.6,
                                                                                args.runs)]
    rows = []
    for n in (1, 2):
        def pool(n=n):  # the pool's start-up and shut-down are counted
            return ProcessPoolExecutor(max_workers=n)

        t0 = time.perf_counter()
        with pool() as ex:
            pc.monte_carlo(n=args.mc, executor=ex, progress=False)
        rows.append((f"monte_carlo, ProcessPoolExecutor({n})", time.perf_counter() - t0,
                     3 * args.mc))
        t0 = time.perf_counter()
        with pool() as ex:
            pc.sweep(grid, mode="nn", executor=ex, progress=False)
        rows.append((f"sweep, ProcessPoolExecutor({n})", time.perf_counter() - t0,
                     2 * args.runs))
    if args.dask:
        from distributed import Client, LocalCluster  # noqa: PLC0415

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(fused.warm_up)  # load the compiled loop in each worker
            t0 = time.perf_counter()
            pc.sweep(grid, mode="nn", executor=client.get_executor(), progress=False)
            rows.append(("sweep, dask LocalCluster(2 procs), warm", time.perf_counter() - t0,
                         2 * args.runs))
    for name, sec, n_runs in rows:
        print(f"  {name:44s} {sec:8.2f} {n_runs / sec:8.1f}")


# -- the Jacobian's pattern ---------------------------------------------------------------
def pattern():
    """Which entries of the nn loop's Jacobian are ever nonzero (20 random states)."""
    cfg = pc.PaperConfig()
    loop = pc.closed_loop(cfg, "nn", "sine")
    p = fused.pack(Scenario(cfg, "nn", pc.Sine()))
    rng = np.random.default_rng(0)
    ext = np.zeros(fused.N_EXT)
    nz = np.zeros((loop.nstates, loop.nstates), dtype=bool)
    for _ in range(20):
        x = np.array(loop.x0) + rng.normal(0.0, 0.3, loop.nstates)
        nz |= fused._jac(rng.uniform(0, 20), x, ext, math.inf, p) != 0.0
    # two columns can share a finite difference if no row reads both
    overlap = (nz.T.astype(int) @ nz.astype(int)) > 0
    np.fill_diagonal(overlap, False)
    free = int(np.sum(~overlap) - loop.nstates) // 2
    u = loop.state_labels.index("nn_u_hat")
    print(f"\nJacobian pattern (nn loop, 20 random states): {nz.sum()} of {nz.size} entries "
          f"nonzero; u_hat's row reads {nz[u].sum()} of {loop.nstates} states; pairs of "
          f"structurally orthogonal columns: {free} (column grouping saves nothing)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=HORIZON,
                    help="simulated seconds per timed run (figures are scaled to 20 s)")
    ap.add_argument("--repeat", type=int, default=15, help="rounds of the loop rows")
    ap.add_argument("--blocks", action="store_true", help="also time blocks/LSODA (slow)")
    ap.add_argument("--rk45", action="store_true", help="also time blocks/RK45 (slower)")
    ap.add_argument("--rk45-duration", type=float, default=2.0,
                    help="horizon of the blocks/RK45 run, scaled to the full one")
    ap.add_argument("--dask", action="store_true", help="also a sweep on a dask LocalCluster")
    ap.add_argument("--mc", type=int, default=1000, help="draws of the Monte Carlo row")
    ap.add_argument("--runs", type=int, default=40, help="configs in the sweep")
    ap.add_argument("--quick", action="store_true",
                    help="the loop rows only, 7 rounds (no compilation, no many-runs)")
    ap.add_argument("--pattern", action="store_true", help="print the Jacobian's pattern")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = min(args.repeat, 7)

    print(machine())
    if not args.quick:
        (imp_c, cold), (imp_w, warm) = compile_cost()
        print(f"\nfirst call of the fused loop: {cold:.2f} s with an empty numba cache "
              f"(compilation), {warm:.2f} s in a later process (cache hit); importing "
              f"pwlcomp.simulation.fused.continuous: {imp_w:.2f} s")
    fused.warm_up()
    yardstick_run(pc.PaperConfig(), 0.1, 1e-3, 1e-6)()  # compile (or load) the yardstick
    backends(args)
    if args.pattern:
        pattern()
    if not args.quick:
        many_runs(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
