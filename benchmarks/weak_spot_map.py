"""Where the compensator without its robustifying term v2 runs away: a map.

Run from the repository root::

    python benchmarks/weak_spot_map.py               # about 3 minutes on one core
    python benchmarks/weak_spot_map.py --quick       # K_b in {0.4, 4}, slope scale 1 only
    python benchmarks/weak_spot_map.py --json map.json

``CompensatorParams(use_robust=False)`` drops ``v2`` of Eq. (32) and leaves
``u̇_hat = K_b T̃ + dT_des - Ŵᵀσ̂`` (Eq. 27): the only restoring action on ``T̃``
is ``K_b`` times the actuator's local slope, while the network's output term,
whose weights start at zero and learn from ``T̃``, can feed ``u_hat`` in the
wrong direction. The map runs that design (and, for contrast, the full one)
over

* ``K_b`` of Eq. (27),
* the actuator's slopes, all multiplied by ``scale`` (the slope range the
  compensator must cover),
* the filter gain (the paper's literal ``s/(s+100)``, gain 1, against a
  unit-slope derivative, gain 100),

on the paper's loop and on tutorial 03's (``examples/six_segments.toml``:
M = 0.05, B = 0.4, six segments), with both references, 20 s each.

Each cell gives, for the worse of the two references, ``rms |w_nn - w_linear|``
over ``rms |w_pwl - w_linear|`` (below 1: better than no compensation), and
marks

* ``R`` a *runaway*: ``max |w|`` beyond :data:`pwlcomp.analysis.bounds.BOUND_FACTOR`
  times the most the linear loop can produce (:func:`pwlcomp.analysis.bounds.linear_bound`),
  which is what ``simulate`` warns about (``UnboundedRunWarning``);
* ``↑`` a deviation still growing at the end (the peak of ``|w - w_linear|``
  over the last quarter of the run is more than 1.5 times that over the second
  quarter): a runaway in the making that 20 s does not show yet.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import pwlcomp as pc  # noqa: E402
from pwlcomp.analysis.bounds import BOUND_FACTOR, BOUND_FLOOR  # noqa: E402
from pwlcomp.errors import UnboundedRunWarning  # noqa: E402
from pwlcomp.params.toml import load_config  # noqa: E402

KBS = (0.1, 0.4, 1.0, 4.0, 10.0, 40.0)
SCALES = (0.5, 1.0, 2.0)
GAINS = (1.0, 100.0)
REFERENCES = ("sine", "square")
GROWTH = 1.5


def loops() -> dict:
    return {"paper": pc.PaperConfig(),
            "tutorial 03": load_config(ROOT / "examples" / "six_segments.toml")}


def scaled(cfg, scale, gain):
    act = cfg.actuator
    act = pc.PiecewiseLinear(act.breakpoints, tuple(m * scale for m in act.slopes))
    return dataclasses.replace(cfg, actuator=act,
                               filter=dataclasses.replace(cfg.filter, gain=gain))


def cell(cfg, Kb, robust, duration, base, pwl_dev):
    """Worst (over the references) ratio to pwl, runaway and growth flags."""
    comp = dataclasses.replace(cfg.compensator, Kb=Kb, use_robust=robust)
    sub = dataclasses.replace(cfg, compensator=comp)
    worst = {"ratio": 0.0, "runaway": False, "growing": False, "bound_ratio": 0.0}
    for ref in REFERENCES:
        try:
            r = pc.simulate(sub, "nn", ref, duration, on_unbounded="ignore")
        except pc.SimulationError as exc:  # reached the 1e6 divergence stop
            worst.update(runaway=True, ratio=np.inf, error=str(exc))
            continue
        t = r.time
        dev = np.abs(r.outputs["w"] - base[ref].outputs["w"])
        q2 = dev[(t >= duration / 4) & (t < duration / 2)].max()
        q4 = dev[t >= 3 * duration / 4].max()
        ratio = float(np.sqrt(np.mean(dev ** 2)) / pwl_dev[ref])
        bound = (r.w_limit - BOUND_FLOOR) / BOUND_FACTOR
        worst["ratio"] = max(worst["ratio"], ratio)
        worst["runaway"] |= not r.bounded
        worst["growing"] |= bool(q4 > GROWTH * q2)
        worst["bound_ratio"] = max(worst["bound_ratio"], float(r.max_abs_w / bound))
    return worst


def text(c) -> str:
    if not np.isfinite(c["ratio"]):
        return "R (1e6 stop)"
    flags = ("R " if c["runaway"] else "") + ("↑" if c["growing"] and not c["runaway"] else "")
    return f"{flags}{c['ratio']:.2g}".strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--quick", action="store_true", help="K_b 0.4 and 4, scale 1 only")
    ap.add_argument("--json", type=Path, help="also write every cell as JSON")
    args = ap.parse_args(argv)
    kbs, scales = ((0.4, 4.0), (1.0,)) if args.quick else (KBS, SCALES)
    warnings.simplefilter("ignore", UnboundedRunWarning)
    t0 = time.perf_counter()
    out = []
    for name, cfg0 in loops().items():
        print(f"\n### {name} loop (M = {cfg0.plant.M:g}, B = {cfg0.plant.B:g}, slopes "
              f"{list(cfg0.actuator.slopes)} x scale), worst of sine and square, "
              f"{args.duration:g} s\n")
        cols = [(s, g) for s in scales for g in GAINS]
        head = " | ".join(f"scale {s:g}, gain {g:g}" for s, g in cols)
        print(f"| design | K_b | {head} |")
        print("|---|---|" + "---|" * len(cols))
        bases = {}
        for s, g in cols:
            sub = scaled(cfg0, s, g)
            base = {ref: pc.simulate(sub, "linear", ref, args.duration) for ref in REFERENCES}
            pwl = {ref: float(np.sqrt(np.mean(
                (pc.simulate(sub, "pwl", ref, args.duration).outputs["w"]
                 - base[ref].outputs["w"]) ** 2))) for ref in REFERENCES}
            bases[s, g] = (sub, base, pwl)
        for robust in (False, True):
            for Kb in kbs:
                cells = []
                for s, g in cols:
                    sub, base, pwl = bases[s, g]
                    c = cell(sub, Kb, robust, args.duration, base, pwl)
                    cells.append(text(c))
                    out.append({"loop": name, "use_robust": robust, "Kb": Kb, "scale": s,
                                "filter_gain": g, **c})
                design = "full (v2)" if robust else "without v2"
                print(f"| {design} | {Kb:g} | " + " | ".join(cells) + " |", flush=True)
    print(f"\n{len(out)} cells in {time.perf_counter() - t0:.0f} s. Cell: rms deviation "
          "from the linear loop over that of PI alone (worse reference); R = runaway "
          f"(max |w| > {BOUND_FACTOR:g} x linear bound), ↑ = still growing.")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
