"""How close healthy runs come to the linear bound: the margin behind BOUND_FACTOR.

Run from the repository root::

    python benchmarks/bound_margin.py        # about a minute on one core

``pwlcomp.simulate`` flags a run as unbounded when ``max |w|`` exceeds
``BOUND_FACTOR`` times :func:`pwlcomp.analysis.bounds.linear_bound` (the most the
linear PI loop can produce for the same reference, disturbance and noise, with
the ideal actuator or any single actuator slope). The factor must sit well
above every healthy run and below the runaways of ``weak_spot_map.py``. This
script runs a wide healthy set, 20 s each, and prints ``max |w| / bound``:

* every mode of the paper's loop and of tutorial 03's, both references;
* the paper's loop with a dead zone, a saturation, a backlash, friction, the
  feedforward f̂, the robust term v1, a unit-slope filter, without the network;
* the three faults of ``pwlcomp reproduce`` (pwl and nn);
* 20 random actuators on random plants (:func:`pwlcomp.studies.sweeps.random_configs`,
  seed 2024), pwl and nn.
"""

from __future__ import annotations

import dataclasses
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import pwlcomp as pc  # noqa: E402
from pwlcomp.analysis.bounds import BOUND_FACTOR  # noqa: E402
from pwlcomp.errors import UnboundedRunWarning  # noqa: E402
from pwlcomp.params.toml import load_config  # noqa: E402
from pwlcomp.reproduction import fault_scenarios  # noqa: E402
from pwlcomp.studies.sweeps import random_configs  # noqa: E402

DURATION = 20.0


def variants() -> dict:
    c = pc.PaperConfig()
    rep = dataclasses.replace
    return {
        "paper": c,
        "tutorial 03": load_config(ROOT / "examples" / "six_segments.toml"),
        "dead zone": rep(c, actuator=pc.DeadZone(-0.15, 0.2)),
        "saturation": rep(c, actuator=pc.Saturation(-0.8, 0.9)),
        "backlash": rep(c, actuator=pc.Backlash(0.1)),
        "friction": rep(c, plant=rep(c.plant, friction=pc.Friction(0.05, 0.1))),
        "feedforward": rep(c, pi=rep(c.pi, feedforward=True)),
        "v1": rep(c, pi=rep(c.pi, robust_gain=0.1)),
        "filter gain 100": rep(c, filter=pc.FilterParams(gain=100.0)),
        "no network": rep(c, compensator=rep(c.compensator, use_nn=False)),
    }


def main() -> int:
    warnings.simplefilter("ignore", UnboundedRunWarning)
    t0 = time.perf_counter()
    rows = []

    def run(label, cfg, mode, ref, **kw):
        r = pc.simulate(cfg, mode, ref, DURATION, on_unbounded="ignore", **kw)
        rows.append((r.max_abs_w / r.w_bound, label, mode, ref, r.bounded))

    for name, cfg in variants().items():
        for mode in pc.MODES:
            for ref in ("sine", "square"):
                run(name, cfg, mode, ref)
    c = pc.PaperConfig()
    for sc in fault_scenarios(c, DURATION):
        for ref in ("sine", "square"):
            for mode in ("pwl", "nn"):
                run(sc["fault"], c, mode, ref, **sc["kwargs"])
    for i, cfg in enumerate(random_configs(20, seed=2024)):
        for ref in ("sine", "square"):
            for mode in ("pwl", "nn"):
                run(f"random {i}", cfg, mode, ref)
    ratios = np.array([r[0] for r in rows])
    rows.sort(key=lambda r: -r[0])
    print(f"{len(rows)} healthy runs of {DURATION:g} s in {time.perf_counter() - t0:.0f} s")
    print(f"max |w| / linear bound: max {ratios.max():.4f}, 99th percentile "
          f"{np.percentile(ratios, 99):.4f}, median {np.median(ratios):.4f}")
    print(f"flagged by simulate (> {BOUND_FACTOR:g} x): {sum(not r[4] for r in rows)}")
    print("the closest ten:")
    for ratio, label, mode, ref, _ in rows[:10]:
        print(f"  {ratio:.4f}  {label}, {mode}, {ref}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
