"""The README's tables of measured numbers, generated from what the commands write.

Each table sits in README.md between two HTML comments (invisible when rendered)::

    <!-- readme-table: NAME -->
    | ... the generated table ... |

    <!-- /readme-table -->

and is generated here from the JSON of the command that measures it:

- ``reproduction``, ``beyond``: ``pwlcomp reproduce`` → ``metrics.json``
- ``deploy``: ``pwlcomp deploy`` → ``deploy.json`` (the default sample times)
- ``headline``: ``pwlcomp bench`` → ``leaderboard.json`` (all 29 cases)
- ``observer-tau``, ``observer-sensing``: no command writes them; :func:`observer_data`
  runs them (about 10 s) and returns the same kind of plain data.

Usage (from the repository root)::

    python tools/readme_tables.py                     # run everything, print the tables
    python tools/readme_tables.py --write             # ... and rewrite README.md's tables
    python tools/readme_tables.py --metrics results/metrics.json --deploy results/deploy.json \\
        --leaderboard results/bench/leaderboard.json --write   # from files already written

Without a file option, that part is computed in-process (reproduce ≈ 5 s, deploy ≈ 10 s,
bench ≈ 20–40 s on two cores). ``tests/test_readme_numbers.py`` checks that README.md holds
what this script generates, to one unit in the last printed digit.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"
NAMES = ("reproduction", "beyond", "deploy", "headline", "observer-tau", "observer-sensing")
_BLOCK = re.compile(r"(<!-- readme-table: (?P<name>[a-z-]+) -->\n)(?P<body>.*?)"
                    r"(\n<!-- /readme-table -->)", re.S)
_SUPER = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


# ---------------------------------------------------------------------------
# number formats: every cell is printed with the digits it is computed to
# ---------------------------------------------------------------------------
def sig(x: float, n: int = 2) -> str:
    """``n`` significant digits, trailing zeros kept; integers from ``10**n`` on, no exponent."""
    if abs(x) >= 10 ** (n - 1):
        return f"{x:.0f}"
    text = f"{x:#.{n}g}"
    if "e" in text:
        return exp(x, n)
    return text.rstrip(".")


def exp(x: float, n: int = 2) -> str:
    """``3.5e-4``: ``n`` significant digits, the exponent without sign padding."""
    mantissa, e = f"{x:.{n - 1}e}".split("e")
    return f"{mantissa}e{int(e)}"


def pct(x: float, n: int = 3) -> str:
    """A ratio as a percentage with ``n`` significant digits (``deploy.md``'s own format)."""
    return f"{sig(100 * x, n)} %"


def _minus(label: str) -> str:
    return label.replace("[-", "[−").replace(" -", " −")


# ---------------------------------------------------------------------------
# the tables
# ---------------------------------------------------------------------------
def reproduction_table(metrics: dict) -> str:
    """"What the reproduction shows": the six claims, from ``metrics.json``."""
    c = {x["id"]: x for x in metrics["claims"]}
    m = {i: c[i]["measured"] for i in c}

    def verdict(i, extra=""):
        return ("holds" if c[i]["holds"] else "does not hold") + extra

    kb, bound, t_max = m[4]["Kb"], m[4]["eq49_bound"], m[4]["max_T_tilde_ss"]
    loose = round(math.log10(m[4]["bound_over_measured_min"]))
    edge = metrics["run_settings"]["edge_skip"]
    rows = [
        ("the nonlinearity degrades tracking (Fig. 6)",
         f"rms error pwl/linear {m[1]['sine']['ratio']:.2f} (sine), "
         f"{m[1]['square']['ratio']:.2f} (square)", verdict(1)),
        ("NN compensation restores the linear loop (Fig. 7)",
         f"rms deviation of w, nn/pwl: {exp(m[2]['sine']['ratio'])} (sine), "
         f"{exp(m[2]['square']['ratio'])} (square)", verdict(2)),
        ("T with compensation converges to T without nonlinearity (Fig. 8)",
         f"last half, nn/pwl: {exp(m[3]['sine']['ratio_ss'])} (sine), "
         f"{exp(m[3]['square']['ratio_ss'])} (square, {edge:g} s after each jump left out)",
         verdict(3)),
        ("the bound (49) on T̃ shrinks as K_b grows",
         f"{exp(bound[0])} → {sig(bound[-1])} N·m for K_b {kb[0]:g} → {kb[-1]:g}; "
         f"measured max \\|T̃\\| ≈ {exp(t_max[0])} N·m",
         verdict(4, f", but the bound is ~10{str(loose).translate(_SUPER)}× loose")),
        ("T̃ can be made arbitrarily small by raising K_b",
         f"×{kb[-1] / kb[0]:g} in K_b changes max \\|T̃\\| by ×{m[5]['shrink_factor']:.2f} "
         "(v2 already holds it at its floor)", verdict(5, " as measured")),
        ("PI alone \"requires much higher gain for the same performance\"",
         f"scaling (Kp, Ki) by {m[6]['sine']['scale']:.2f} (sine) / "
         f"{m[6]['square']['scale']:.2f} (square) matches the nn loop's rms error", verdict(6)),
    ]
    return "\n".join(["| claim of the paper | measured | verdict |", "|---|---|---|",
                      *(f"| {a} | {b} | {v} |" for a, b, v in rows)])


def _small(x: float) -> str:
    """A deviation or ratio: three decimals from 1e-3 up (two for a ratio), else ``6.6e-5``."""
    return f"{x:.3f}" if x >= 1e-3 else exp(x)


def beyond_table(metrics: dict) -> str:
    """"Beyond the paper": dead zone, backlash, saturation on the sine, from ``metrics.json``."""
    L = ["| actuator | rms deviation PI only | with NN | ratio | fixed inverse |",
         "|---|---|---|---|---|"]
    for r in metrics["beyond_the_paper"]:
        if r["reference"] != "sine":
            continue
        dev = r["rms_deviation"]
        ratio = r["ratio_nn_pwl"]
        if r["kind"] == "Saturation":
            inverse = "cannot exceed the limits"
        elif r["kind"] == "DeadZone" and dev["inverse"] < 1e-8:
            # the right-inverse: the linear loop to the integration noise of two runs
            # (tests/reproduction/test_beyond_the_paper.py: < 1e-8)
            inverse = "exact (right-inverse)"
        elif 3e-7 <= dev["inverse"] < 3e-6:
            # the backlash's inverse: 8.0e-7 here, 9.1e-7 with OpenBLAS's SkylakeX kernels
            # (and 3.9e-7 at rtol 1e-8): an order of magnitude, not two digits
            inverse = "~1e-6"
        else:
            inverse = exp(dev["inverse"])
        L.append(f"| {_minus(r['actuator'])} | {_small(dev['pwl'])} | {_small(dev['nn'])} | "
                 f"{sig(ratio) if ratio >= 0.01 else exp(ratio)} | {inverse} |")
    return "\n".join(L)


def deploy_table(deploy: dict) -> str:
    """"On a digital drive": the paper's δ against the designed one per sample time.

    Three significant digits, as ``deploy.md`` prints them; the designed settings at the
    largest sample time meeting the 1 % target (``recommended.toml``) in bold.
    """
    rows = {(r["Ts"], r["reference"], r["settings"]): r for r in deploy["rows"]}
    best = deploy["largest_Ts"]["designed"]
    L = ["| Ts | sine, paper's δ | sine, designed (δ) | square, paper's δ | square, designed "
         "| TV(u) sine, paper's δ / designed |", "|---|---|---|---|---|---|"]
    for Ts in deploy["sample_times"]:
        def cell(ref, name, Ts=Ts):
            text = pct(rows[Ts, ref, name]["ratio"])
            return f"**{text}**" if name == "designed" and Ts == best else text

        d = rows[Ts, "sine", "designed"]
        tv = (rows[Ts, "sine", "as configured"]["tv_u"], d["tv_u"])
        L.append(f"| {1e3 * Ts:g} ms | {cell('sine', 'as configured')} | "
                 f"{cell('sine', 'designed')} ({d['delta']:.3g}) | "
                 f"{cell('square', 'as configured')} | {cell('square', 'designed')} | "
                 f"{tv[0]:.3g} / {tv[1]:.3g} s⁻¹ |")
    return "\n".join(L)


#: the headline's columns: (its header, the leaderboard's compensator)
HEADLINE = (("fixed inverse (exact model)", "fixed inverse"),
            ("v2 alone", "NN without network"), ("paper's NN", "NN (paper)"),
            ("torque loop", "torque loop"), ("adaptive inverse", "adaptive inverse"),
            ("fixed inverse, 20 % slope error", "fixed inverse, 20 % slope error"),
            ("PI, gain-matched", "PI, gain-matched"), ("NN without v2", "NN without v2"))
#: the compensators that need no model of the actuator (the best of them in bold)
MODEL_FREE = ("NN without network", "NN (paper)", "torque loop")


def headline_table(board: dict) -> str:
    """"Which compensator?": median ratio to PI alone per compensator and sampling.

    Two significant digits (integers from 10 % up): the continuous medians move by about
    1 % from CPU to CPU (simulate's rtol 1e-6), well inside one unit of the second digit.
    The best model-free compensator of each sampled row in bold.
    """
    rank = {(g["sampling"], g["compensator"]): g for g in board["ranking"]}
    L = ["| | " + " | ".join(h for h, _ in HEADLINE) + " |",
         "|---|" + "---|" * len(HEADLINE)]
    for sampling in board["samplings"]:
        best = min(MODEL_FREE, key=lambda k: rank[sampling, k]["median_ratio"])
        cells = []
        for _, name in HEADLINE:
            g = rank[sampling, name]
            med = g["median_ratio"]
            text = "~0" if med < 1e-6 else pct(med, 2)
            if sampling != "continuous" and name == best:
                text = f"**{text}**"
            if g["bounded"] < 1:
                text += f" ({100 * (1 - g['bounded']):.0f} % unbounded)"
            cells.append(text)
        L.append(f"| {sampling} | " + " | ".join(cells) + " |")
    return "\n".join(L)


def observer_tau_table(obs: dict) -> str:
    """"Without a torque sensor": the rule's gain, margin and result per observer τ."""
    L = ["| τ | rule's g (s⁻¹) | its GM | NN's δ | nn, sine | nn, sine, the sensor's g = "
         f"{obs['sensor_g']:.0f} s⁻¹ (PM) |", "|---|---|---|---|---|---|"]
    for r in obs["tau_rows"]:
        tau = "0 (a sensor)" if r["tau"] == 0 else f"{1e3 * r['tau']:g} ms"
        if r["tau"] == 0:
            other = "—"
        else:
            other = pct(r["ratio_sensor_g"])
            if r["ratio_sensor_g"] < r["ratio"]:
                other = f"**{other}**"
            other += f" ({r['phase_margin_sensor_g']:.3g}°)"
        L.append(f"| {tau} | {r['g']:.0f} | {r['gain_margin']:.3g} | {r['delta']:.3g} | "
                 f"{pct(r['ratio'])} | {other} |")
    return "\n".join(L)


#: the sensing table's rows: (its label, the leaderboard's compensator)
SENSING = (("paper's NN", "NN (paper)"), ("v2 alone", "NN without network"),
           ("torque loop", "torque loop"), ("adaptive inverse", "adaptive inverse"),
           ("fixed inverse (reads no T)", "fixed inverse"))
SENSING_COLUMNS = ("sine", "square", "sine, speed noise", "square, speed noise")


def observer_sensing_table(obs: dict) -> str:
    """"Measured T against the observer": four compensators, both sensings, ± speed noise."""
    cells = {(r["compensator"], r["sensing"], r["column"]): r["ratio"]
             for r in obs["sensing_rows"]}
    L = ["| compensator | sensing | " + " | ".join(SENSING_COLUMNS) + " |",
         "|---|---|" + "---|" * len(SENSING_COLUMNS)]
    for label, name in SENSING:
        got = {s: [cells[name, s, c] for c in SENSING_COLUMNS] for s in ("measured", "observer")}
        if all(v < 1e-6 for vs in got.values() for v in vs):
            L.append(f"| {label} | either | " + " | ".join("~0" for _ in SENSING_COLUMNS) + " |")
            continue
        for sensing, first in (("measured", label), ("observer", "")):
            texts = [pct(v) for v in got[sensing]]
            if name == "NN (paper)" and sensing == "observer":  # the section's subject
                texts = [f"**{t}**" for t in texts]
            label_cell = f" {first} " if first else " "
            L.append(f"|{label_cell}| {'measured T' if sensing == 'measured' else 'observer'} | "
                     + " | ".join(texts) + " |")
    return "\n".join(L)


# ---------------------------------------------------------------------------
# the data: read from the commands' JSON, or computed in-process
# ---------------------------------------------------------------------------
def _plain(doc):
    """The JSON a command would write (non-finite floats as ``null``), read back."""
    from pwlcomp._io import json_text

    return json.loads(json_text(doc))


def reproduce_data() -> dict:
    """``metrics.json`` of ``pwlcomp reproduce`` with the paper's values."""
    from pwlcomp.reproduction import metrics_document, reproduce

    return _plain(metrics_document(reproduce()))


def deploy_data(**kwargs) -> dict:
    """``deploy.json`` of ``pwlcomp deploy`` (the default sample times, 20 s)."""
    from pwlcomp.studies.deploy import deploy_study

    return _plain(deploy_study(**kwargs))


def leaderboard_data(workers: int | None = None) -> dict:
    """``leaderboard.json`` of ``pwlcomp bench`` (every case, on every core)."""
    import os
    from concurrent.futures import ProcessPoolExecutor

    from pwlcomp.studies.leaderboard import leaderboard

    with ProcessPoolExecutor(workers or os.cpu_count() or 1) as pool:
        return _plain(leaderboard(executor=pool, progress=False))


TAUS = (0.0, 2e-3, 5e-3, 10e-3, 20e-3)
#: the speed noise of the sensing table's last two columns
NOISE = {"w_std": 1e-3, "seed": 0, "sample_time": 1e-3}


def observer_data() -> dict:
    """The observer tables' numbers (1 ms, delay 1, the paper's loop; ≈ 10 s).

    ``tau_rows``: per τ, the rule's gain ``g`` (:func:`pwlcomp.design_for_sampling` with the
    observer), its gain margin, the NN's δ and the nn loop's sine ratio to PI alone's
    deviation, and the same loop with the torque sensor's gain instead (its ratio and phase
    margin). ``sensing_rows``: the leaderboard's compensators (:func:`run_case`) on the paper's
    loop with a measured T and with the observer (τ = 2 ms), with and without :data:`NOISE`.
    """
    import dataclasses

    import pwlcomp as pc
    from pwlcomp.compensators.design import inner_loop_gain
    from pwlcomp.compensators.inner_loop import inner_loop_margins
    from pwlcomp.studies.leaderboard import cases, run_case
    from pwlcomp.studies.observer_column import OBSERVED

    Ts, delay, cfg = 1e-3, 1, pc.PaperConfig()
    m_max = max(cfg.actuator.segment_slopes())
    sensor = pc.design_for_sampling(cfg, Ts, delay, observer=False)
    g_sensor = inner_loop_gain(sensor)
    lin = pc.simulate(sensor, "linear", "sine", 20.0)
    base = pc.metrics(pc.simulate(sensor, "pwl", "sine", 20.0), lin)["rms_deviation"]

    def ratio(c):
        return pc.metrics(pc.simulate(c, "nn", "sine", 20.0), lin)["rms_deviation"] / base

    tau_rows = []
    for tau in TAUS:
        obs = pc.ObserverParams(tau) if tau else False
        designed = pc.design_for_sampling(cfg, Ts, delay, observer=obs)
        g = inner_loop_gain(designed)
        row = {"tau": tau, "g": g,
               "gain_margin": inner_loop_margins(g, m_max, Ts, delay, tau)["gain_margin"],
               "delta": designed.compensator.delta, "ratio": ratio(designed)}
        if tau:
            with_sensor_g = dataclasses.replace(sensor, sampling=dataclasses.replace(
                sensor.sampling, observer=obs))
            row |= {"ratio_sensor_g": ratio(with_sensor_g), "phase_margin_sensor_g":
                    inner_loop_margins(g_sensor, m_max, Ts, delay, tau)["phase_margin"]}
        tau_rows.append(row)
    by_name = {c["case"]: c for c in cases()}
    noise = {"noise": pc.MeasurementNoise(**NOISE)}
    sensing_rows = []
    for column in SENSING_COLUMNS:
        ref = column.split(",")[0]
        case = by_name[f"configured actuator, {ref}"]
        if "noise" in column:  # on every loop of the case, the linear one too
            case = dict(case, case=f"{case['case']}, speed noise", faults=noise)
        for _, name in SENSING:
            for sensing, sampling in (("measured", "1 kHz, delay 1"), ("observer", OBSERVED)):
                sensing_rows.append({"compensator": name, "sensing": sensing, "column": column,
                                     "ratio": run_case((case, sampling, name, None))["ratio"]})
    return _plain({"sensor_g": g_sensor, "tau_rows": tau_rows, "sensing_rows": sensing_rows})


def tables(metrics: dict | None = None, deploy: dict | None = None,
           board: dict | None = None, observer: dict | None = None) -> dict[str, str]:
    """The generated tables of the data given (a name for each, as in :data:`NAMES`)."""
    out = {}
    if metrics is not None:
        out["reproduction"] = reproduction_table(metrics)
        out["beyond"] = beyond_table(metrics)
    if deploy is not None:
        out["deploy"] = deploy_table(deploy)
    if board is not None:
        out["headline"] = headline_table(board)
    if observer is not None:
        out["observer-tau"] = observer_tau_table(observer)
        out["observer-sensing"] = observer_sensing_table(observer)
    return out


# ---------------------------------------------------------------------------
# the README's blocks
# ---------------------------------------------------------------------------
def blocks(text: str) -> dict[str, str]:
    """The README's generated blocks, by name (the table, without its trailing blank line)."""
    found: dict[str, str] = {}
    for m in _BLOCK.finditer(text):
        if m["name"] in found:
            raise ValueError(f"README has two blocks named {m['name']!r}")
        found[m["name"]] = m["body"].rstrip("\n")
    return found


def splice(text: str, new: dict[str, str]) -> str:
    """``text`` with the blocks named in ``new`` replaced (every one must be there)."""
    missing = set(new) - set(blocks(text))
    if missing:
        raise ValueError(f"README has no block {sorted(missing)} (<!-- readme-table: NAME -->)")

    def sub(m):
        if m["name"] not in new:
            return m[0]
        # a blank line before the closing comment keeps it out of the table (a line right
        # after a table's last row would be read as one more row)
        return f"{m[1]}{new[m['name']]}\n{m[4]}"

    return _BLOCK.sub(sub, text)


def _load(path):
    return None if path is None else json.loads(Path(path).read_text())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--metrics", help="metrics.json of pwlcomp reproduce (else run it)")
    p.add_argument("--deploy", help="deploy.json of pwlcomp deploy (else run it)")
    p.add_argument("--leaderboard", help="leaderboard.json of pwlcomp bench (else run it)")
    p.add_argument("--only", nargs="+", choices=("reproduce", "deploy", "bench", "observer"),
                   help="generate only these groups of tables")
    p.add_argument("--write", action="store_true", help="rewrite README.md's blocks")
    args = p.parse_args(argv)
    want = set(args.only or ("reproduce", "deploy", "bench", "observer"))
    data = {
        "metrics": (_load(args.metrics) or reproduce_data()) if "reproduce" in want else None,
        "deploy": (_load(args.deploy) or deploy_data()) if "deploy" in want else None,
        "board": (_load(args.leaderboard) or leaderboard_data()) if "bench" in want else None,
        "observer": observer_data() if "observer" in want else None,
    }
    new = tables(**data)
    if args.write:
        README.write_text(splice(README.read_text(), new))
        print(f"rewrote {', '.join(new)} in {README}")
    else:
        for name, text in new.items():
            print(f"<!-- readme-table: {name} -->\n{text}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
