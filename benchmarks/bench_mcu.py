"""The controller on a microcontroller: the float32 export on an emulated Cortex-M4F.

For each exported controller (the paper's loop with ``design_for_sampling`` at
1 kHz, delay 1; the v2-alone build with ``use_nn=False``; the rivals; PI alone)
this script

* exports it in float32 and builds it twice: for this machine with ``cc`` and for
  a Cortex-M4F with ``arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard
  -mfpu=fpv4-sp-d16 -O2`` (and the strict warnings), linked with newlib's libm
  into a bare image;
* runs the 20 s closed loop (the simulated plant of ``pwlcomp.export.drive``)
  once with the emulated step (Unicorn, its Cortex-M4 model's FPU on) and once
  with the host float build, and checks that ``u`` and ``w`` are **bit for
  bit** the same;
* counts the instructions of every emulated step (mean and worst), the
  ``VDIV``/``VSQRT`` among them, reports flash (the controller's object, and the
  image with what it takes from libm), RAM (the state, libm's data, the stack
  measured) and a cycle budget at 170 MHz (``pwlcomp.export.mcu.cycle_estimate``:
  one cycle per instruction, 14 per ``VDIV``/``VSQRT``; up to 1.5x that with
  loads, stores and taken branches), and checks that ``nm`` of the float32
  image shows no ``__aeabi_d*`` (no software double);
* prints float32 against double on the host (20 s, sine and square, the
  designed and the paper's settings: max |dw|, max |du|, the deviation ratio);
* for comparison, the double export on the same M4F (software double).

Regression gates (exit status 1 when one fails): the nn step <= 3000 instructions,
the v2-alone step <= 1500 (worst step of the run), every closed loop bit for bit,
no ``__aeabi_d*`` in a float32 image.

Tools (the script says which are missing and exits 0 without them)::

    apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi   # Debian / Ubuntu
    pip install "pwlcomp[bench]"                                 # unicorn

    python benchmarks/bench_mcu.py [--quick] [--json FILE]

``--quick`` emulates 2 s instead of 20 s (about 30 s instead of 3 minutes; the
host's float32-against-double runs are 20 s either way).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pwlcomp as pc  # noqa: E402
from pwlcomp.export import CController, compile_c, drive, export_c  # noqa: E402
from pwlcomp.export.mcu import (  # noqa: E402
    CLOCK_HZ,
    M4FController,
    build_m4f,
    cycle_estimate,
    missing_tools,
)
from pwlcomp.studies.measure import rms  # noqa: E402

#: instructions per step the worst step of a run may take (the issue's targets)
GATES = {"nn": 3000, "v2 alone": 1500}
DESIGNED = pc.design_for_sampling(None, 1e-3)
V2_ALONE = pc.design_for_sampling(dataclasses.replace(
    pc.PaperConfig(), compensator=pc.CompensatorParams(use_nn=False)), 1e-3)
#: name -> (config, mode, references run)
CONTROLLERS = {
    "nn": (DESIGNED, "nn", ("sine", "square")),
    "v2 alone": (V2_ALONE, "nn", ("sine", "square")),
    "torque_loop": (DESIGNED, "torque_loop", ("sine",)),
    "adaptive_inverse": (DESIGNED, "adaptive_inverse", ("sine",)),
    "inverse": (DESIGNED, "inverse", ("sine",)),
    "pwl (PI alone)": (DESIGNED, "pwl", ("sine",)),
}


def measure(name, cfg, mode, references, duration, precision, work):
    """One controller on the M4F: counts, sizes, and the bit-for-bit check."""
    folder = Path(tempfile.mkdtemp(dir=work))
    src = export_c(cfg, folder, mode=mode, precision=precision)[1]
    build = build_m4f(src, folder, precision)
    host = CController(compile_c(src), precision)
    emu = M4FController(build)
    same = True
    for ref in references:
        emu.reset()
        host.reset()
        a = drive(cfg, emu.step, ref, duration, mode=mode)
        b = drive(cfg, host.step, ref, duration, mode=mode)
        same &= bool(np.array_equal(a["u"], b["u"]) and np.array_equal(a["w"], b["w"]))
    ins, slow = np.array(emu.instructions), np.array(emu.slow)
    cycles = cycle_estimate(float(ins.mean()), float(slow.mean()))
    s = build.sizes
    return {"controller": name, "mode": mode, "precision": precision,
            "references": list(references), "steps": int(ins.size),
            "instructions_mean": float(ins.mean()), "instructions_max": int(ins.max()),
            "vdiv_vsqrt_mean": float(slow.mean()), "cycles_estimate": cycles,
            "us_at_170MHz": cycles / CLOCK_HZ * 1e6,
            "share_of_1ms": cycles / CLOCK_HZ / 1e-3,
            "flash_object": s["object_text"] + s["object_data"],
            "flash_image": s["text"] + s["data"],
            "ram_state": emu.state_size, "ram_data_bss": s["data"] + s["bss"],
            "ram_stack": emu.stack_bytes(), "soft_double": build.soft_double,
            "bit_for_bit_with_host": same}


def float32_vs_double(duration):
    """Host builds, 20 s closed loops: max |dw|, max |du| and the deviation ratios."""
    rows = []
    cases = {"designed": DESIGNED, "paper's delta": pc.PaperConfig(sampling=pc.SamplingParams(
        1e-3))}
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore", pc.PwlcompWarning)  # the paper's delta: unstable
        for case, cfg in cases.items():
            c = {p: CController(compile_c(export_c(cfg, Path(tmp) / f"{case}{p}",
                                                   precision=p)[1]), p)
                 for p in ("double", "float32")}
            for ref in ("sine", "square"):
                runs = {}
                for p, ctl in c.items():
                    ctl.reset()
                    runs[p] = drive(cfg, ctl.step, ref, duration)
                lin = pc.simulate(cfg, "linear", ref, duration).outputs["w"]
                pwl = pc.simulate(cfg, "pwl", ref, duration).outputs["w"]
                pct = {p: 100 * rms(r["w"] - lin) / rms(pwl - lin) for p, r in runs.items()}
                rows.append({"settings": case, "reference": ref,
                             "max_dw": float(np.max(np.abs(runs["float32"]["w"]
                                                           - runs["double"]["w"]))),
                             "max_du": float(np.max(np.abs(runs["float32"]["u"]
                                                           - runs["double"]["u"]))),
                             "ratio_double_pct": pct["double"],
                             "ratio_float32_pct": pct["float32"]})
    return rows


def _table(rows):
    out = ["| controller | precision | instructions/step, mean (worst) | VDIV/VSQRT | cycles "
           "(est.) | µs at 170 MHz | of 1 ms | flash: object / image (B) | RAM: state + "
           "data + stack (B) | bit for bit |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['controller']} | {r['precision']} | {r['instructions_mean']:.0f} "
                   f"({r['instructions_max']}) | {r['vdiv_vsqrt_mean']:.0f} | "
                   f"{r['cycles_estimate']:.0f} | {r['us_at_170MHz']:.1f} | "
                   f"{100 * r['share_of_1ms']:.1f} % | {r['flash_object']} / "
                   f"{r['flash_image']} | {r['ram_state']} + {r['ram_data_bss']} + "
                   f"{r['ram_stack']} | {'yes' if r['bit_for_bit_with_host'] else 'NO'} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 s runs instead of 20 s")
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    args = ap.parse_args(argv)
    missing = missing_tools()
    if missing:
        print(f"bench_mcu: skipped, missing {', '.join(missing)} (see the docstring: "
              "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi; pip install "
              "\"pwlcomp[bench]\")")
        return 0
    duration = 2.0 if args.quick else 20.0
    t0 = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for name, (cfg, mode, refs) in CONTROLLERS.items():
            rows.append(measure(name, cfg, mode, refs, duration, "float32", work))
            print(f"  {name}: {rows[-1]['instructions_mean']:.0f} instructions/step",
                  file=sys.stderr, flush=True)
        for name in ("nn", "v2 alone"):  # software double, for comparison (0.5 s: slow)
            cfg, mode, _ = CONTROLLERS[name]
            rows.append(measure(name, cfg, mode, ("sine",), 0.5, "double", work))
    f32 = float32_vs_double(20.0)  # host builds: cheap, and a 2 s ratio means nothing
    print(f"## The controller on a Cortex-M4F (emulated, {duration:g} s at 1 kHz, delay 1)\n")
    print(_table(rows))
    print("\ncycles (est.) = instructions + 13 per VDIV/VSQRT (one cycle per instruction from "
          "zero-wait-state memory, 14 per divide/square root); loads, stores and taken branches "
          "cost more: budget up to 1.5x.\n")
    print("## float32 against double (host, closed loop)\n")
    print("| settings | reference | max abs dw | max abs du | ratio double | ratio float32 |")
    print("|---|---|---|---|---|---|")
    for r in f32:
        print(f"| {r['settings']} | {r['reference']} | {r['max_dw']:.2g} | {r['max_du']:.2g} | "
              f"{r['ratio_double_pct']:.4f} % | {r['ratio_float32_pct']:.4f} % |")
    failures = []
    for r in rows:
        gate = GATES.get(r["controller"])
        if r["precision"] == "float32" and gate is not None and r["instructions_max"] > gate:
            failures.append(f"{r['controller']}: {r['instructions_max']} > {gate} instructions")
        if not r["bit_for_bit_with_host"]:
            failures.append(f"{r['controller']} ({r['precision']}): the emulated loop differs "
                            "from the host build")
        if r["precision"] == "float32" and r["soft_double"]:
            failures.append(f"{r['controller']}: soft double {r['soft_double']}")
    for r in f32:
        if (r["max_dw"] > 1e-5 or r["max_du"] > 1e-4
                or abs(r["ratio_double_pct"] - r["ratio_float32_pct"]) > 0.01):
            failures.append(f"float32 vs double, {r['settings']} {r['reference']}: {r}")
    if args.json:
        Path(args.json).write_text(json.dumps({"duration": duration, "m4f": rows,
                                               "float32_vs_double": f32}, indent=2) + "\n")
    print(f"\n{time.perf_counter() - t0:.0f} s; " + (
        "gates: all met" if not failures else "FAILED: " + "; ".join(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
