"""The sampled-data loop and the exported controller: how fast, side by side.

Prints, in one run (medians of repeated runs after a warm-up):

* 20 s of the paper's nn loop sampled at 1 kHz (delay 1, the designed settings of
  ``design_for_sampling``) through ``simulate(backend="fused")``, through a
  **plain yardstick** — the same loop written here from the paper's equations in
  one numba function, independently of pwlcomp's kernels (its agreement with
  pwlcomp is printed too) — and through ``backend="blocks"``
  (python-control's ``input_output_response`` on the discrete interconnection;
  2 s of it, scaled to 20 s, unless ``--full``);
* the cost of one controller step: the exported C (timed inside C over 10⁶
  steps), pwlcomp's ``controller_step`` compiled by numba (in a compiled loop)
  and interpreted (from Python).

    python benchmarks/bench_sampled.py [--full] [--repeat N]
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pwlcomp as pc  # noqa: E402
from pwlcomp.export import CFLAGS, export_c  # noqa: E402
from pwlcomp.loops.discrete import controller_arrays, controller_step  # noqa: E402
from pwlcomp.simulation.fused import sampled as fused_sampled  # noqa: E402


# --------------------------------------------------------------------------
# the yardstick: the sampled nn loop from the paper's equations, nothing shared
# --------------------------------------------------------------------------
@njit(cache=True)
def yardstick(n, Ts, M, B, Kp, Ki, pole, fgain, V0, S, Q, k, Kb, KZ1, KZ2, KZ3, ZM, delta,
              bps, slopes):
    """w at the samples: forward Euler for PI, filter and compensator (Eqs. 24-33),
    u_k = the updated u_hat, one sample of delay, exact ZOH plant M w' + B w = P(u)."""
    L = V0.shape[1]
    V = V0.copy()
    W = np.zeros(L + 1)
    xi = z = u_hat = 0.0
    w = T_held = u_prev = 0.0
    a = math.exp(-B * Ts / M)
    # the map P at its breakpoints, from P(0) = 0 (breakpoints include 0)
    vals = np.zeros(bps.shape[0])
    i0 = np.searchsorted(bps, 0.0)
    for i in range(i0 + 1, bps.shape[0]):
        vals[i] = vals[i - 1] + slopes[i] * (bps[i] - bps[i - 1])
    for i in range(i0 - 1, -1, -1):
        vals[i] = vals[i + 1] - slopes[i + 1] * (bps[i + 1] - bps[i])
    out = np.empty(n)
    x = np.empty(6)
    h = np.empty(L)
    for step in range(n):
        out[step] = w
        wd = math.sin(step * Ts)
        e = wd - w
        Td = Kp * e + Ki * xi
        dTd = fgain * (Td - pole * z)
        Tt = Td - T_held
        Zn = math.sqrt(np.sum(V * V) + np.sum(W * W))
        x[0], x[1], x[2], x[3], x[4], x[5] = 1.0, e, wd, Tt, T_held, Zn
        for j in range(L):
            h[j] = math.tanh(np.dot(x, np.ascontiguousarray(V[:, j])))
        y = W[0] + np.dot(W[1:], h)
        s = math.tanh(Tt / delta)
        Zb = Zn + ZM
        v2 = -KZ1 * Zb * (Tt + abs(e) * s) - KZ2 * abs(e) * s - KZ3 * Zb * Zb * s
        du = Kb * Tt + dTd - y - v2
        aT = abs(Tt)
        dV = -Q * aT * np.outer(x, h) - k * Q * aT * V
        dW0 = -S * Tt - k * S * aT * W[0]
        dW = -S * h * Tt - k * S * aT * W[1:]
        xi += Ts * e
        z += Ts * (Td - pole * z)
        u_hat += Ts * du
        V += Ts * dV
        W[0] += Ts * dW0
        W[1:] += Ts * dW
        u_app, u_prev = u_prev, u_hat            # one sample of delay
        j = np.searchsorted(bps, u_app, side="right")
        b = max(j - 1, 0)
        T = vals[b] + slopes[j] * (u_app - bps[b])
        w = a * w + (1.0 - a) / B * T
        T_held = T
    return out


@njit(cache=True)
def scalar_yardstick(n, Ts, M, B, Kp, Ki, pole, fgain, V0, S, Q, k, Kb, KZ1, KZ2, KZ3, ZM,
                     delta, bps, slopes):
    """The same loop again, written as the plainest fast loop: scalar loops over flat
    weights, no temporary arrays. Returns w at the samples."""
    L = V0.shape[1]
    V = np.empty(6 * L)                        # V[i, j] at i * L + j
    for i in range(6):
        for j in range(L):
            V[i * L + j] = V0[i, j]
    W = np.zeros(L + 1)
    dV = np.empty(6 * L)
    h = np.empty(L)
    xin = np.empty(6)
    K = bps.shape[0]
    Pb = np.zeros(K)                           # P at the breakpoints, P(0) = 0
    for i in range(K):
        if bps[i] > 0.0:
            lo = 0.0 if i == 0 or bps[i - 1] < 0.0 else bps[i - 1]
            Pb[i] = (Pb[i - 1] if lo > 0.0 else 0.0) + slopes[i] * (bps[i] - lo)
    for i in range(K - 1, -1, -1):
        if bps[i] < 0.0:
            hi = 0.0 if i == K - 1 or bps[i + 1] > 0.0 else bps[i + 1]
            Pb[i] = (Pb[i + 1] if hi < 0.0 else 0.0) - slopes[i + 1] * (hi - bps[i])
    a = math.exp(-B * Ts / M)
    xi = z = u_hat = w = T_held = u_sent = 0.0
    out = np.empty(n)
    for step in range(n):
        out[step] = w
        wd = math.sin(step * Ts)
        e = wd - w
        Td = Kp * e + Ki * xi
        dTd = fgain * (Td - pole * z)
        Tt = Td - T_held
        sq = 0.0
        for i in range(6 * L):
            sq += V[i] * V[i]
        for j in range(L + 1):
            sq += W[j] * W[j]
        Zn = math.sqrt(sq)
        xin[0], xin[1], xin[2], xin[3], xin[4], xin[5] = 1.0, e, wd, Tt, T_held, Zn
        y = W[0]
        for j in range(L):
            acc = 0.0
            for i in range(6):
                acc += xin[i] * V[i * L + j]
            h[j] = math.tanh(acc)
            y += W[j + 1] * h[j]
        aT = abs(Tt)
        for i in range(6):
            for j in range(L):
                dV[i * L + j] = -Q * aT * xin[i] * h[j] - k * Q * aT * V[i * L + j]
        s = math.tanh(Tt / delta)
        Zb = Zn + ZM
        v2 = -KZ1 * Zb * (Tt + abs(e) * s) - KZ2 * abs(e) * s - KZ3 * Zb * Zb * s
        du = Kb * Tt + dTd - y - v2
        W0 = W[0]
        for j in range(L):
            W[j + 1] += Ts * (-S * h[j] * Tt - k * S * aT * W[j + 1])
        W[0] = W0 + Ts * (-S * Tt - k * S * aT * W0)
        for i in range(6 * L):
            V[i] += Ts * dV[i]
        xi += Ts * e
        z += Ts * (Td - pole * z)
        u_hat += Ts * du
        u_app, u_sent = u_sent, u_hat          # one sample of delay
        j = 0
        while j < K and bps[j] <= u_app:
            j += 1
        b = max(j - 1, 0)
        T = Pb[b] + slopes[j] * (u_app - bps[b])
        w = a * w + (1.0 - a) * T / B
        T_held = T
    return out


def _yardstick_args(cfg):
    p, c = cfg.plant, cfg.compensator
    V0 = pc.nn_initial_state(c)[1:1 + 6 * c.hidden].reshape(6, c.hidden)
    act = cfg.actuator
    return (p.M, p.B, cfg.pi.Kp, cfg.pi.Ki, cfg.filter.pole, cfg.filter.gain, V0, c.S, c.Q,
            c.k, c.Kb, c.KZ1, c.KZ2, c.KZ3, c.ZM, c.delta, np.array(act.breakpoints),
            np.array(act.slopes))


@njit
def _compiled_steps(n, x, cp, layout, gains, ik, iv, isl, ip):
    xn = np.empty_like(x)
    scratch = np.empty_like(x)
    u = 0.0
    for i in range(n):
        u, _ = controller_step(x, xn, math.sin(1e-3 * i), 0.01 * i % 1.0, 0.3, cp, layout,
                               gains, ik, iv, isl, ip, scratch)
        x, xn = xn, x
    return u


_C_TIMER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <time.h>
#include "pwlcomp_controller.h"
int main(void) {
    void *s = malloc(pwlcomp_state_size());
    struct timespec a, b;
    double u = 0.0;
    long i, n = 1000000;
    pwlcomp_init(s);
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (i = 0; i < n; i++) u += pwlcomp_step(s, sin(1e-3 * i), fmod(0.01 * i, 1.0), 0.3);
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.3f %g\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n, u);
    free(s);
    return 0;
}
"""


def _c_ns_per_step(cfg) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        export_c(cfg, tmp)
        timer = Path(tmp) / "timer.c"
        timer.write_text(_C_TIMER)
        exe = Path(tmp) / "timer"
        flags = [f for f in CFLAGS if f not in ("-shared", "-fPIC")]
        subprocess.run(["cc", *flags, "-D_POSIX_C_SOURCE=199309L", "-o", str(exe),
                        str(timer), str(Path(tmp) / "pwlcomp_controller.c"), "-lm"],
                       check=True)
        return float(subprocess.run([str(exe)], capture_output=True, text=True,
                                    check=True).stdout.split()[0])


def _times(f, repeat):
    """``repeat`` wall times of ``f()`` (s), after the caller's warm-up."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return np.array(times)


def _loop_args(cfg):
    """The arguments ``simulate`` hands the compiled loop for 20 s of nn, captured."""
    captured = []
    run = fused_sampled._run

    def spy(*args):
        captured.append(args)
        return run(*args)

    fused_sampled._run = spy
    try:
        pc.simulate(cfg, "nn", "sine", 20.0)
    finally:
        fused_sampled._run = run
    return captured[0]


def _blocks_profile(cfg, seconds):
    """Shares of the blocks backend's time: pwlcomp's functions, python-control's, the rest."""
    prof = cProfile.Profile()
    prof.enable()
    pc.simulate(cfg, "nn", "sine", seconds, backend="blocks")
    prof.disable()
    stats = pstats.Stats(prof).stats
    shares = {"pwlcomp": 0.0, "python-control": 0.0, "numpy": 0.0, "other": 0.0}
    for (filename, _, _), (_, _, tottime, _, _) in stats.items():
        path = filename.replace("\\", "/")
        key = ("pwlcomp" if "/pwlcomp/" in path else "python-control" if "/control/" in path
               else "numpy" if "/numpy/" in path else "other")
        shares[key] += tottime
    total = sum(shares.values())
    return {k: v / total for k, v in shares.items()}


def _row(name, t, ref=None, ref_name=""):
    med, lo, hi = np.median(t), t.min(), t.max()
    unit, scale = ("ms", 1e3) if med < 1.0 else ("s", 1.0)
    text = f"  {name:38s} {med * scale:8.2f} {unit}  ({lo * scale:.2f}-{hi * scale:.2f})"
    if ref is not None:
        r = t / ref
        text += f"   {ref_name} {np.median(r):.2f} ({r.min():.2f}-{r.max():.2f})"
    print(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="20 s through the blocks backend")
    ap.add_argument("--repeat", type=int, default=11)
    ap.add_argument("--mc", type=int, default=0, metavar="N",
                    help="also time monte_carlo(n=N) of the designed 1 kHz loop on two "
                         "workers (issue 24: N = 1000)")
    args = ap.parse_args(argv)
    cfg = pc.design_for_sampling(None, 1e-3)
    n = 20001
    pc.simulate(cfg, "nn", "sine", 0.1)                      # compile / load
    loop_args = _loop_args(cfg)
    yard_args = _yardstick_args(cfg)
    yardstick(10, 1e-3, *yard_args)
    scalar_yardstick(10, 1e-3, *yard_args)
    # interleaved, so that a drift of the machine's speed hits all five alike
    t_sim, t_bare, t_loop, t_yard, t_scalar = (np.empty(args.repeat) for _ in range(5))
    for i in range(args.repeat):
        t_sim[i] = _times(lambda: pc.simulate(cfg, "nn", "sine", 20.0), 1)[0]
        t_bare[i] = _times(lambda: pc.simulate(cfg, "nn", "sine", 20.0, states=False), 1)[0]
        t_loop[i] = _times(lambda: fused_sampled._run(*loop_args), 1)[0]
        t_yard[i] = _times(lambda: yardstick(n, 1e-3, *yard_args), 1)[0]
        t_scalar[i] = _times(lambda: scalar_yardstick(n, 1e-3, *yard_args), 1)[0]
    w_pc = pc.simulate(cfg, "nn", "sine", 20.0).outputs["w"]
    agree = [np.max(np.abs(w_pc - f(n, 1e-3, *yard_args))) for f in (yardstick,
                                                                      scalar_yardstick)]
    print(f"20 s of the nn loop at 1 kHz (delay 1, designed settings): median (min-max) of "
          f"{args.repeat}, ratios run by run")
    _row("simulate(backend='fused')", t_sim, t_yard, "/ yardstick")
    _row("  its compiled loop alone", t_loop, t_yard, "/ yardstick")
    _row("  the rest: labels, arrays, response", t_sim - t_loop)
    _row("simulate(..., states=False)", t_bare, t_yard, "/ yardstick")
    _row("  the rest without the states", t_bare - t_loop)
    _row("yardstick (numba, numpy-style)", t_yard)
    _row("scalar yardstick (numba, scalar loops)", t_scalar)
    r = t_loop / t_scalar
    print(f"  {'the compiled loop / scalar yardstick':38s} {np.median(r):8.2f}     "
          f"({r.min():.2f}-{r.max():.2f})")
    print(f"  max |w - w_yardstick| = {agree[0]:.1e}, scalar: {agree[1]:.1e}")
    blocks_s = 20.0 if args.full else 2.0
    t0 = time.perf_counter()
    pc.simulate(cfg, "nn", "sine", blocks_s, backend="blocks")
    blocks = (time.perf_counter() - t0) * 20.0 / blocks_s
    print(f"  simulate(backend='blocks')             {blocks:8.2f} s"
          + ("" if args.full else "  (2 s measured, x10)")
          + f"   / fused {blocks / np.median(t_sim):.0f}")
    shares = _blocks_profile(cfg, 0.2)
    print("  where the blocks backend's time goes (cProfile, own time, 0.2 s of the loop): "
          + ", ".join(f"{k} {100 * v:.0f} %" for k, v in shares.items()))
    cp, layout, gains, inv, x0, _ = controller_arrays(cfg, "nn")
    _compiled_steps(10, x0.copy(), cp, layout, gains, *inv)
    m = 1_000_000
    compiled = np.median(_times(lambda: _compiled_steps(m, x0.copy(), cp, layout, gains,
                                                        *inv), 3)) / m
    xn, sc = np.empty_like(x0), np.empty_like(x0)
    k = 2000
    t0 = time.perf_counter()
    x = x0.copy()
    for i in range(k):
        controller_step(x, xn, math.sin(1e-3 * i), 0.0, 0.3, cp, layout, gains, *inv, sc)
        x, xn = xn, x
    interpreted = (time.perf_counter() - t0) / k
    c_ns = _c_ns_per_step(cfg)
    print("one controller step (nn, L = 8, 60 states):")
    print(f"  exported C (-O2, timed in C)           {c_ns:8.0f} ns")
    print(f"  controller_step, numba                 {compiled * 1e9:8.0f} ns   / C "
          f"{compiled * 1e9 / c_ns:.2f}")
    print(f"  controller_step, Python                {interpreted * 1e9:8.0f} ns   / C "
          f"{interpreted * 1e9 / c_ns:.0f}")
    if args.mc:
        _monte_carlo(cfg, args.mc)


def _monte_carlo(cfg, n):
    """monte_carlo(n) of the sampled loop on a forked pool of two: seconds, share bounded,
    and the same draws' per-draw cost on one worker (20 of them) for the ratio."""
    from pwlcomp.studies.pool import local_pool

    pc.monte_carlo(cfg, 2, progress=False)                 # loaded, warm
    t0 = time.perf_counter()
    pc.monte_carlo(cfg, 20, progress=False)
    serial = (time.perf_counter() - t0) / 20
    with local_pool(2) as pool:
        t0 = time.perf_counter()
        _, summary = pc.monte_carlo(cfg, n, executor=pool, progress=False)
        took = time.perf_counter() - t0
    print(f"monte_carlo(n={n}) of the designed 1 kHz loop (delay 1; linear, pwl and nn, 20 s "
          f"each, per draw), 2 workers: {took:.2f} s, {100 * summary['fraction_bounded']:.0f} % "
          f"bounded, median ratio {summary['median_ratio']:.4g}; one draw on one worker "
          f"{1e3 * serial:.1f} ms (x n / 2 = {serial * n / 2:.1f} s)")


if __name__ == "__main__":
    main()
