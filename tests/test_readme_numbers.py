"""The README's tables of measured numbers are what the code computes now.

Each table between ``<!-- readme-table: NAME -->`` and ``<!-- /readme-table -->`` is
regenerated here by ``tools/readme_tables.py`` from fresh runs — ``pwlcomp reproduce``'s
``metrics.json`` (in-process, ≈ 5 s), ``pwlcomp deploy``'s ``deploy.json`` (the default
sample times, ≈ 10 s), the full ``pwlcomp bench``'s ``leaderboard.json`` (all 29 cases: the
headline is a median over them, which no subset reproduces; ≈ 20 s on two cores) and the
observer's runs (≈ 10 s) — and compared with the README's text by the tutorials' rule
(``tests/_numbers.py``): the same words, each number within one unit of its last printed
digit, because a run on another CPU may round to the neighbouring digit (simulate's rtol
1e-6 moves the smallest deviations by about 1 % from CPU to CPU, less than one unit of the
second significant digit the continuous-time tables print; the sampled loops are fixed-step
and repeat to the last bit). A few prose sentences that restate a table's numbers are
checked the same way. Timings are not checked here (they are benchmarks). After a change
that moves a number: ``python tools/readme_tables.py --write``.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
from _numbers import NUM, same_text

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "tools" /
                                               "readme_tables.py")
rt = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rt)

README = (ROOT / "README.md").read_text()
#: the README with every run of white space one space (prose is wrapped anywhere)
_FLAT = re.sub(r"\s+", " ", README)


@pytest.fixture(scope="module")
def metrics():
    return rt.reproduce_data()


@pytest.fixture(scope="module")
def deploy():
    return rt.deploy_data()


@pytest.fixture(scope="module")
def board():
    return rt.leaderboard_data()


@pytest.fixture(scope="module")
def observer():
    return rt.observer_data()


def _differences(saved: str, fresh: str) -> str:
    lines = []
    for a, b in zip(saved.splitlines(), fresh.splitlines(), strict=False):
        if not same_text(a, b):
            lines += [f"README: {a}", f"now:    {b}"]
    if len(saved.splitlines()) != len(fresh.splitlines()):
        lines.append(f"{len(saved.splitlines())} lines in the README, "
                     f"{len(fresh.splitlines())} now")
    return "\n".join(lines)


def _check(name: str, fresh: str):
    saved = rt.blocks(README).get(name)
    assert saved is not None, f"README has no <!-- readme-table: {name} --> block"
    assert same_text(saved, fresh), (
        f"README's {name!r} table is stale (python tools/readme_tables.py --write):\n"
        + _differences(saved, fresh))


def _prose(template: str):
    """The README's sentence of which ``template`` is a fresh version (numbers as wildcards)."""
    template = re.sub(r"\s+", " ", template)
    pattern = NUM.pattern.join(re.escape(p) for p in NUM.split(template))
    found = re.search(pattern, _FLAT)
    assert found, f"README no longer says {template!r} (numbers aside)"
    assert same_text(found[0], template), f"README: {found[0]!r}\nnow:    {template!r}"


def test_every_block_is_generated_here():
    assert set(rt.blocks(README)) == set(rt.NAMES)


def test_splice_replaces_only_the_named_block():
    text = ("a\n<!-- readme-table: deploy -->\n| old |\n\n<!-- /readme-table -->\nb\n"
            "<!-- readme-table: headline -->\n| keep |\n\n<!-- /readme-table -->\n")
    out = rt.splice(text, {"deploy": "| new |"})
    assert out == text.replace("| old |", "| new |")
    assert rt.blocks(out) == {"deploy": "| new |", "headline": "| keep |"}
    with pytest.raises(ValueError, match="no block"):
        rt.splice(text, {"beyond": "| x |"})


def test_exponents_are_short():
    assert rt.exp(3.4523e-4) == "3.5e-4" and rt.exp(40766.48) == "4.1e4"


@pytest.mark.parametrize("x, n, text", [(0.0159, 2, "0.016"),
                                        (5.0151, 2, "5.0"), (362.4, 2, "362"),
                                        (52.55, 2, "53"), (0.76398, 3, "0.764"),
                                        (1.2, 3, "1.20")])
def test_formats_keep_their_digits(x, n, text):
    assert rt.sig(x, n) == text


def test_reproduction_table(metrics):
    _check("reproduction", rt.reproduction_table(metrics))
    ablation = {(r["reference"], r["variant"]): r for r in metrics["ablation"]}
    worse = [ablation[ref, "without v2 (use_robust=False)"]["deviation_ratio_to_pwl"]
             for ref in ("sine", "square")]
    _prose(f"the compensator is {worse[0]:.0f}× (sine) and {worse[1]:.0f}×")


def test_beyond_the_paper_table(metrics):
    _check("beyond", rt.beyond_table(metrics))


def test_deploy_table(deploy):
    _check("deploy", rt.deploy_table(deploy))
    rows = {(r["Ts"], r["reference"], r["settings"]): r["ratio"] for r in deploy["rows"]}
    big = deploy["largest_Ts"]
    _prose(f"The largest sample time that keeps the sine within 1 % is "
           f"{1e3 * big['as configured']:g} ms with the paper's settings and "
           f"{1e3 * big['designed']:g} ms with the designed ones")
    p = {k: f"{100 * v:.6f}" for k, v in rows.items()}
    _prose(f"without it\n(`use_nn=False`) the ratio is {p[1e-3, 'sine', 'designed, without NN']} "
           f"% instead of {p[1e-3, 'sine', 'designed']} % (sine, 1 ms) and "
           f"{p[1e-3, 'square', 'designed, without NN']} % instead of "
           f"{p[1e-3, 'square', 'designed']} %")
    _prose(f"at 0.1 ms it doubles the sine's,\n{p[1e-4, 'sine', 'designed']} % → "
           f"{p[1e-4, 'sine', 'designed, quantised']} %")


def test_leaderboard_headline(board):
    _check("headline", rt.headline_table(board))
    rank = {(g["sampling"], g["compensator"]): g["median_ratio"] for g in board["ranking"]}
    sampled, observed = board["samplings"][1], board["samplings"][2]
    _prose(f"the paper's NN ({100 * rank[observed, 'NN (paper)']:.6f} %) and v2 alone "
           f"({100 * rank[observed, 'NN without network']:.6f} %) beat it "
           f"({100 * rank[observed, 'torque loop']:.6f} %)")
    _prose(f"(median {100 * rank[sampled, 'torque loop']:.6f} % vs\n"
           f"{100 * rank[sampled, 'NN (paper)']:.6f} %)")
    runaway = sum(not r["bounded"] for r in board["rows"]
                  if r["compensator"] == "NN without v2" and r["sampling"] == "continuous")
    _prose(f"without v2 the network runs away in {runaway} of {len(board['cases'])} cases")


def test_leaderboard_prose_on_the_paper_s_sine(board):
    """Their mean to two digits: the two ratios are 0.3 % apart here (3.44e-4, 3.45e-4),
    0.9 % apart the other way round with OpenBLAS's Sandy Bridge kernels on the same machine
    (3.51e-4, 3.48e-4) and 1.4 % with its SkylakeX ones (3.44e-4, 3.49e-4), so a third
    digit, and which is ahead, depend on the CPU (README, "Performance"); "within 2 %" is
    the sentence's claim for every case (test_v2_alone_against_the_nn_in_each_column)."""
    row = {(r["case"], r["sampling"], r["compensator"]): r for r in board["rows"]}
    sine = "configured actuator, sine"
    v2, nn = (row[sine, "continuous", c]["ratio"] for c in ("NN without network", "NN (paper)"))
    _prose(f"both about {(v2 + nn) / 2:.6e} on the paper's sine; which of the two is ahead")
    assert abs(v2 / nn - 1.0) < 0.02


def test_observer_tables(observer):
    _check("observer-tau", rt.observer_tau_table(observer))
    _check("observer-sensing", rt.observer_sensing_table(observer))


def test_v2_alone_against_the_nn_in_each_column(board):
    """"The network is not worth it here": v2 alone's ratio over the NN's, case by case,
    in each column (counts exact; percentages to the README's whole digits)."""
    ratio = {}
    for r in board["rows"]:
        ratio.setdefault((r["case"], r["sampling"]), {})[r["compensator"]] = r["ratio"]
    q = {s: [v["NN without network"] / v["NN (paper)"] for (c, ss), v in ratio.items()
             if ss == s and v.get("NN without network") and v.get("NN (paper)")]
         for s in board["samplings"]}
    cont, khz, obs = (q[s] for s in board["samplings"])
    assert len(cont) == 29 and max(abs(x - 1) for x in cont) < 0.02  # "within 2 % on all 29"
    assert sum(x > 1 for x in khz) == 1                               # "10 % worse on one"
    _prose(f"1 kHz better on {sum(x < 1 for x in khz)} of them (by up to "
           f"{100 * (1 - min(khz)):.1f} %) and {100 * (max(khz) - 1):.1f} % worse on one random "
           f"loop, without a torque sensor better on {sum(x < 1 for x in obs)} (that loop "
           f"{100 * (max(obs) - 1):.1f} % worse)")
