"""A user's first run after ``pip install .``, with and without the build's compilation.

For each variant, in a new virtual environment: ``pip install`` of a copy of
this working tree (timed), the first ``pwlcomp reproduce`` (timed), then
``--warm`` more (their median is "warm"). The variants:

- ``precompiled``: as shipped; setup.py compiles the fused loops into the
  wheel (numba's cache, see ``pwlcomp/_precompile.py``);
- ``compile on first use``: ``PWLCOMP_PRECOMPILE=0`` at install, so the
  first run compiles (what every install did before).

The issue's target is first run ≤ 2× warm. pip's wheel cache is shared by
both variants (the first may download what the second reuses: run it twice
for install times that compare). Usage::

    python benchmarks/bench_cold_start.py [--warm 3] [--only precompiled|first-use]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: variant -> (PWLCOMP_PRECOMPILE at install, the row's label)
VARIANTS = {"precompiled": ("1", "precompiled"), "first-use": ("0", "compile on first use")}


def _copy_tree(dest: Path) -> None:
    """The working tree's tracked and untracked-but-not-ignored files (no build/, no venvs)."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                           check=True, capture_output=True, text=True).stdout.split()
    for rel in files:
        src = ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)


def _timed(cmd, env, cwd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def measure(name: str, flag: str, warm: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        _copy_tree(base / "src")
        subprocess.run([sys.executable, "-m", "venv", str(base / "venv")], check=True)
        bindir = base / "venv" / "bin"
        env = {k: v for k, v in os.environ.items()
               if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH", "VIRTUAL_ENV")}
        env["PATH"] = os.pathsep.join([str(bindir), env.get("PATH", "")])
        env["PWLCOMP_PRECOMPILE"] = flag
        env["MPLBACKEND"] = "Agg"
        install = _timed([str(bindir / "python"), "-m", "pip", "install", "-q", "."], env,
                         base / "src")
        run = [str(bindir / "pwlcomp"), "reproduce", "--quiet", "--out", str(base / "out")]
        first = _timed(run, env, base)
        warms = [_timed(run, env, base) for _ in range(warm)]
    w = statistics.median(warms)
    return {"variant": name, "install": install, "first": first, "warm": w,
            "warm_range": (min(warms), max(warms)), "ratio": first / w}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warm", type=int, default=3, help="warm runs per variant (default 3)")
    ap.add_argument("--only", choices=sorted(VARIANTS), help="one variant only")
    args = ap.parse_args(argv)
    if args.warm < 1:
        ap.error(f"--warm must be >= 1, got {args.warm}")
    rows = [measure(label, flag, args.warm) for name, (flag, label) in VARIANTS.items()
            if args.only in (None, name)]
    print(f"{'':24s} {'pip install':>12s} {'first run':>10s} {'warm (median)':>22s} "
          f"{'first/warm':>10s} {'install + first':>16s}")
    for r in rows:
        lo, hi = r["warm_range"]
        print(f"{r['variant']:24s} {r['install']:10.1f} s {r['first']:8.1f} s "
              f"{r['warm']:6.2f} s ({lo:.2f}-{hi:.2f}) {r['ratio']:9.2f}x "
              f"{r['install'] + r['first']:14.1f} s")


if __name__ == "__main__":
    main()
