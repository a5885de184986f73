"""Write examples/identify_log.csv: a seeded log of the six-segment servo for ``pwlcomp identify``.

The servo of ``examples/six_segments.toml`` (M = 0.05, B = 0.4, six-segment actuator),
driven open loop by a staircase command: 400 levels drawn uniformly on [-2, 2], each
held 50 ms, logged every 10 ms (2000 rows). The plant is stepped in closed form (a
constant torque over each sample: ``w_{k+1} = T/B + (w_k - T/B) exp(-B dt/M)``); the
logged torque has Gaussian noise of 1 % of its largest value, the logged speed
1e-3 rad/s. Columns ``t, u, T, w``, so both of these work::

    pwlcomp identify --data examples/identify_log.csv --columns u,T --out results/identify
    pwlcomp identify --data examples/identify_log.csv --columns u,w \\
        --config examples/six_segments.toml --out results/identify_speed

    python examples/make_identify_log.py        # rewrites the file (same seed, same bytes)
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import pwlcomp as pc  # noqa: E402

SEED, LEVELS, HOLD, DT = 2026, 400, 5, 0.01


def make_log() -> str:
    """The CSV text of the log."""
    cfg = pc.load_config(HERE / "six_segments.toml")
    M, B = cfg.plant.M, cfg.plant.B
    rng = np.random.default_rng(SEED)
    u = np.repeat(rng.uniform(-2.0, 2.0, LEVELS), HOLD)
    T = np.asarray(cfg.actuator(u), dtype=float)
    a = math.exp(-B * DT / M)
    w = np.zeros(len(u))
    for k in range(len(u) - 1):
        w[k + 1] = T[k] / B + (w[k] - T[k] / B) * a
    T_log = T + 0.01 * np.max(np.abs(T)) * rng.standard_normal(len(u))
    w_log = w + 1e-3 * rng.standard_normal(len(u))
    rows = ["t,u,T,w"] + [f"{k * DT:.2f},{u[k]:.6f},{T_log[k]:.6f},{w_log[k]:.6f}"
                          for k in range(len(u))]
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    path = HERE / "identify_log.csv"
    path.write_text(make_log())
    print(f"wrote {path} ({path.stat().st_size} bytes)")
