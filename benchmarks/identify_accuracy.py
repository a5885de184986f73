"""Issue 21's accuracy table for pwlcomp.identify_actuator: every target, measured on seeds.

Prints one line per case, the worst over the seeds (10 for the (u, T) cases and the
closed-loop one, 5 for the rest); ``tests/identification/`` checks each target on fewer
seeds. About five minutes on one core.

    python benchmarks/identify_accuracy.py
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pwlcomp as pc  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SIX = pc.load_config(ROOT / "examples" / "six_segments.toml")
MAPS = {"paper": pc.PiecewiseLinear.from_paper(), "six": SIX.actuator,
        "dead zone": pc.DeadZone(-0.15, 0.2), "saturation": pc.Saturation(-0.5, 0.5)}


def data(P, seed, noise, n=2000):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-2.0, 2.0, n)
    T = np.asarray(P(u), dtype=float)
    return u, T + noise * np.max(np.abs(T)) * rng.standard_normal(n)


def edges(P):
    return np.array([a for a, _, _ in P.segments[1:]])


def uniform_cases():
    for name in ("paper", "six"):
        P, eb, es = MAPS[name], 0.0, 0.0
        for s in range(10):
            f = pc.identify_actuator(*data(P, s, 0.01), segments=len(P.slopes), seed=s)
            eb = max(eb, np.max(np.abs(np.array(f.breakpoints) - P.breakpoints)))
            es = max(es, np.max(np.abs(np.array(f.slopes) - P.slopes)))
        print(f"1 %, count given, {name}: max |Δb| {eb:.4f}, max |Δs| {es:.4f}", flush=True)
    for name, P in MAPS.items():
        found = [(f.segments, f.kind) for f in
                 (pc.identify_actuator(*data(P, s, 0.01)) for s in range(10))]
        print(f"1 %, auto, {name}: {found.count(found[0])} of 10 seeds give {found[0]}; "
              f"all: {sorted(set(found))}", flush=True)
    for name, P in MAPS.items():
        rms, eb = 0.0, 0.0
        scale = np.max(np.abs(P(np.linspace(-2, 2, 4001))))
        for s in range(10):
            f = pc.identify_actuator(*data(P, s, 0.05))
            x = np.linspace(*f.covered, 4001)
            rms = max(rms, float(np.sqrt(np.mean((f.actuator(x) - P(x)) ** 2))) / scale)
            if len(f.breakpoints) == len(edges(P)):
                eb = max(eb, np.max(np.abs(np.array(f.breakpoints) - edges(P))))
        print(f"5 %, auto, {name}: max map rms {100 * rms:.3f} % of max |T|; max breakpoint "
              f"error where the count is right {eb:.4f}", flush=True)


def closed_loop_cases():
    cfg = pc.PaperConfig()
    run = pc.simulate(cfg, "nn", "sine", 20.0)
    u, T = run.outputs["u"], run.outputs["T"]
    counts, eb = [], 0.0
    for s in range(10):
        rng = np.random.default_rng(s)
        f = pc.identify_actuator(u, T + 0.01 * np.max(np.abs(T)) * rng.standard_normal(len(T)))
        counts.append(f.segments)
        expected = (-0.6, 0.0) if f.segments == 3 else (-0.6, 0.0, 0.7)[:len(f.breakpoints)]
        eb = max(eb, np.max(np.abs(np.array(f.breakpoints) - expected)))
    print(f"closed loop, 1 %: covered {f.covered[0]:.4f} … {f.covered[1]:.4f}; counts {counts}; "
          f"max |Δb| {eb:.4f}; warning: {[w for w in f.warnings if 'above' in w][0]!r}",
          flush=True)
    lin, pwl = pc.simulate(cfg, "linear", "sine", 20.0), pc.simulate(cfg, "pwl", "sine", 20.0)
    ratios = []
    for s in range(5):
        rng = np.random.default_rng(s)
        f = pc.identify_actuator(u, T + 0.05 * np.max(np.abs(T)) * rng.standard_normal(len(T)))
        inv = pc.simulate(cfg, "inverse", "sine", 20.0, inverse_model=f.actuator)
        ratios.append(pc.metrics(inv, lin)["rms_deviation"] / pc.metrics(pwl, lin)["rms_deviation"])
    print(f"round trip, 5 %: inverse / pwl rms deviation {100 * min(ratios):.2f} … "
          f"{100 * max(ratios):.2f} %", flush=True)


def speed_cases():
    cfg = pc.PaperConfig()
    run = pc.simulate(cfg, "nn", "sine", 20.0, dt=1e-3)
    u, T, w = (run.outputs[k] for k in ("u", "T", "w"))
    plant = cfg.plant
    for seg in (3, "auto"):
        ref = pc.identify_actuator(u, T, segments=seg)
        for factor in (1.0, 1.05):
            db, ds = [], []
            for s in range(5):
                wn = w + 1e-3 * np.random.default_rng(s).standard_normal(len(w))
                f = pc.identify_actuator(u, w=wn, dt=1e-3, segments=seg,
                                         plant=pc.PlantParams(M=plant.M, B=factor * plant.B))
                if f.segments == ref.segments:
                    db.append(np.max(np.abs(np.array(f.breakpoints) - ref.breakpoints)))
                    ds.append(np.array(f.slopes) / ref.slopes - 1)
            ds = np.array(ds)
            print(f"speed only, 1 kHz, segments={seg} ({ref.segments} from the torque), B × "
                  f"{factor:.2f}: count right {len(db)}/5, max |Δb| {max(db):.4f}, slope ratio − 1 "
                  f"per segment {np.round(100 * ds.min(axis=0), 2)} … "
                  f"{np.round(100 * ds.max(axis=0), 2)} %", flush=True)


def staircase(P, plant, seed, levels, hold=50, dt=1e-3):
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.uniform(-2.0, 2.0, levels), hold)
    T = np.asarray(P(u), dtype=float)
    w, a = np.zeros(len(u)), math.exp(-plant.B * dt / plant.M)
    for k in range(len(u) - 1):
        w[k + 1] = T[k] / plant.B + (w[k] - T[k] / plant.B) * a
    return u, w + 1e-3 * rng.standard_normal(len(u))


def staircase_cases():
    for name, P, plant in (("paper", MAPS["paper"], pc.PlantParams()),
                           ("six", SIX.actuator, SIX.plant)):
        for levels in (40, 400):
            counts, eb, es = [], 0.0, 0.0
            for s in range(5):
                us, ws = staircase(P, plant, s, levels)
                f = pc.identify_actuator(us, w=ws, dt=1e-3, plant=plant)
                counts.append(f.segments)
                if f.segments == len(P.slopes):
                    eb = max(eb, np.max(np.abs(np.array(f.breakpoints) - P.breakpoints)))
                    es = max(es, np.max(np.abs(np.array(f.slopes) / P.slopes - 1)))
            print(f"staircase, {name}, {levels} levels ({50 * levels} samples): counts {counts}; "
                  f"where right: max |Δb| {eb:.4f}, max slope error {100 * es:.2f} %",
                  flush=True)


if __name__ == "__main__":
    uniform_cases()
    closed_loop_cases()
    speed_cases()
    staircase_cases()
