"""How long a 20 s nn run takes as the network grows (the basis of params.MAX_HIDDEN).

    python benchmarks/bench_hidden.py [L ...]      # default: 8 16 32 48 64

The loop has 7 L + 5 states; LSODA (simulate's default) factors a dense
Jacobian of (7 L + 5)^2 entries whenever it switches to or refreshes its BDF
method, so the cost grows far faster than L. Each size is compiled and warmed up
first (a 0.1 s run), then one 20 s run per reference is timed on the fused
backend (the default). Every accepted ``hidden`` must finish in under a minute
on the project's 2-core machine; MAX_HIDDEN records the measurement.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import pwlcomp as pc
from pwlcomp.params import paper as params


def main(sizes):
    params.MAX_HIDDEN = max(sizes)  # measure beyond the limit too: that is what sets it
    print(f"{'hidden':>6s} {'states':>6s} {'sine (s)':>9s} {'square (s)':>10s}")
    for L in sizes:
        cfg = dataclasses.replace(pc.PaperConfig(),
                                  compensator=pc.CompensatorParams(hidden=L))
        pc.simulate(cfg, "nn", "sine", 0.1)  # compile and warm up
        times = []
        for ref in ("sine", "square"):
            t0 = time.perf_counter()
            resp = pc.simulate(cfg, "nn", ref, 20.0)
            times.append(time.perf_counter() - t0)
        print(f"{L:6d} {resp.nstates:6d} {times[0]:9.2f} {times[1]:10.2f}", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [8, 16, 32, 48, 64])
