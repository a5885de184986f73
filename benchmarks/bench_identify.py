"""pwlcomp's actuator fit against pwlf, side by side: accuracy and time, a given count and auto.

The data of issue 21: N = 2000 samples, u uniform on [-2, 2], the paper's four-segment
map and the six-segment one of examples/six_segments.toml, seeded Gaussian noise of 1 %
of max |T|. For each seed and map:

* a given count (4 / 6 segments): ``pwlcomp.identify_actuator(segments=K)``, pwlf's
  ``fitfast(K)`` (its default, 2 multi-starts of L-BFGS-B), ``fitfast(K, pop=10)`` and
  ``fit(K)`` (differential evolution: its global search);
* auto: ``identify_actuator()`` (BIC over 1-8 segments and the dead-zone and saturation
  kinds) against pwlf run for every count 1-8 with the same BIC (pwlf cannot choose the
  count itself), with ``fitfast`` and with ``fit``.

pwlf's maps have a free intercept (its fitfast takes no constraint); pwlcomp's pass
through the origin. Reported: the largest breakpoint and slope errors (when the count is
right), the count found, and the wall time (one process, one BLAS thread for every
method; 2 shared cores). ``--threads`` also times pwlcomp's fit with BLAS left to
OpenBLAS's own thread pool.

    pip install ".[bench]"          # pwlf
    python benchmarks/bench_identify.py [--seeds N] [--quick] [--threads]
"""

from __future__ import annotations

import argparse
import contextlib
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pwlcomp as pc  # noqa: E402
import pwlcomp.identification.identify as ident  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MAPS = {"paper": pc.PiecewiseLinear.from_paper(),
        "six": pc.load_config(ROOT / "examples" / "six_segments.toml").actuator}


def data(P, seed, noise=0.01, n=2000):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-2.0, 2.0, n)
    T = np.asarray(P(u), dtype=float)
    return u, T + noise * np.max(np.abs(T)) * rng.standard_normal(n)


def errors(P, breakpoints, slopes):
    """Largest |error| of the breakpoints and of the slopes, or None for a wrong count."""
    if len(slopes) != len(P.slopes):
        return None
    return (float(np.max(np.abs(np.asarray(breakpoints) - P.breakpoints))),
            float(np.max(np.abs(np.asarray(slopes) - P.slopes))))


def ours(u, T, K, seed):
    fit = pc.identify_actuator(u, T, segments=K, seed=seed)
    return fit.breakpoints, fit.slopes, fit.segments


def pwlf_fit(u, T, K, seed, how):
    import pwlf

    np.random.seed(seed)  # pwlf draws its starts from numpy's global generator
    m = pwlf.PiecewiseLinFit(u, T)
    if how == "fit":
        m.fit(K, seed=seed)
    else:
        m.fitfast(K, pop=how)
    return tuple(m.fit_breaks[1:-1]), tuple(m.calc_slopes()), K, float(m.ssr)


def pwlf_auto(u, T, seed, how):
    """pwlf at every count 1-8, the count chosen by the same BIC (k = 2K + 1: the intercept)."""
    best = None
    for K in range(1, 9):
        b, s, _, ssr = pwlf_fit(u, T, K, seed, how)
        value = len(u) * math.log(ssr / len(u)) + (2 * K + 1) * math.log(len(u))
        if best is None or value < best[0]:
            best = (value, b, s, K)
    return best[1], best[2], best[3]


def timed(func, *args):
    with ident._one_blas_thread():
        t0 = time.perf_counter()
        out = func(*args)
        return out, time.perf_counter() - t0


def row(label, results, P):
    errs = [errors(P, b, s) for (b, s, *_), _ in results]
    good = [e for e in errs if e is not None]
    times = [t for _, t in results]
    counts = [r[2] for r, _ in results]
    eb = f"{max(e[0] for e in good):.4f}" if good else "-"
    es = f"{max(e[1] for e in good):.4f}" if good else "-"
    print(f"  {label:34s} count right {len(good):2d}/{len(errs):2d}  max |Δb| {eb:>7s}  "
          f"max |Δs| {es:>7s}  time median {statistics.median(times):6.2f} s "
          f"(max {max(times):.2f})  counts {sorted(set(counts))}")


def given_count(seeds, quick):
    print("\n== a given count (4 for paper, 6 for six) ==")
    methods = [("pwlcomp identify_actuator", lambda u, T, K, s: ours(u, T, K, s)),
               ("pwlf fitfast (pop=2, default)", lambda u, T, K, s: pwlf_fit(u, T, K, s, 2)),
               ("pwlf fitfast (pop=10)", lambda u, T, K, s: pwlf_fit(u, T, K, s, 10))]
    if not quick:
        methods.append(("pwlf fit (differential evolution)",
                        lambda u, T, K, s: pwlf_fit(u, T, K, s, "fit")))
    for name, P in MAPS.items():
        print(f"{name}:")
        for label, func in methods:
            res = [timed(func, *data(P, seed), len(P.slopes), seed) for seed in seeds]
            row(label, res, P)


def auto(seeds, quick):
    print("\n== auto: the count chosen by the BIC over 1-8 segments ==")
    methods = [("pwlcomp identify_actuator()", lambda u, T, s: ours(u, T, "auto", s)),
               ("pwlf fitfast 1-8 + BIC", lambda u, T, s: pwlf_auto(u, T, s, 2))]
    if not quick:
        methods.append(("pwlf fit (DE) 1-8 + BIC", lambda u, T, s: pwlf_auto(u, T, s, "fit")))
    for name, P in MAPS.items():
        print(f"{name}:")
        for label, func in methods:
            res = [timed(func, *data(P, seed), seed) for seed in seeds]
            row(label, res, P)


def threads(seeds):
    print("\n== BLAS on one thread (as identify_actuator runs) or OpenBLAS's own pool ==")
    from threadpoolctl import threadpool_info

    pool = max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
    capped = ident._one_blas_thread
    jobs = (("pwlcomp identify_actuator() (auto)", lambda u, T, s: ours(u, T, "auto", s)),
            ("pwlf fitfast(6, pop=10)", lambda u, T, s: pwlf_fit(u, T, 6, s, 10)))
    for label, func in jobs:
        for how, cm in (("one thread", capped), (f"pool of {pool}", contextlib.nullcontext)):
            ident._one_blas_thread = cm
            try:
                res = [timed(func, *data(MAPS["six"], seed), seed) for seed in seeds]
            finally:
                ident._one_blas_thread = capped
            t = [r[1] for r in res]
            print(f"  {label:34s} {how:12s} median {statistics.median(t):.2f} s "
                  f"(max {max(t):.2f})")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5, help="seeds per map (default 5)")
    p.add_argument("--quick", action="store_true", help="no differential evolution (slow)")
    p.add_argument("--threads", action="store_true", help="also time BLAS threads")
    args = p.parse_args()
    try:
        import pwlf
    except ImportError:
        print("pwlf is not installed (pip install '.[bench]'): nothing to compare; skipped")
        return
    seeds = list(range(args.seeds))
    print(f"pwlf {pwlf.__version__}, numpy {np.__version__}; N = 2000, 1 % noise, seeds {seeds}")
    pc.identify_actuator(*data(MAPS["paper"], 99), segments=2)  # imports and warm-up
    given_count(seeds, args.quick)
    auto(seeds, args.quick)
    if args.threads:
        threads(seeds)


if __name__ == "__main__":
    main()
