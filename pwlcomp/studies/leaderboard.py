"""Is the NN worth it? The leaderboard of ``pwlcomp bench``.

Every compensator of :data:`COMPENSATORS` on every case of :func:`cases`, in
continuous time and sampled at 1 kHz with one sample of delay, each measured
against its own case's ideal-actuator loop under the same conditions (the same
faults, the same sampling): the rms deviation of ``w``, its ratio to PI
alone's, the rms control effort, the total variation of ``u`` per second
(chattering), max ``|u|`` and whether the run stayed bounded.

What each compensator is, and how it is set (no compensator is tuned per case):

* ``PI only`` — the uncompensated loop (mode ``pwl``).
* ``PI, gain-matched`` — PI alone with ``(Kp, Ki)`` scaled until its rms
  tracking error matches the paper's NN's in the same case: the paper's claim
  that PI alone "requires much higher gain" made concrete (scale in the row).
* ``fixed inverse`` / ``fixed inverse, 20 % slope error`` — mode
  ``inverse`` with the exact actuator model, and with every slope 20 % too
  steep (``n/a`` where the model cannot be scaled: dead zone, saturation).
* ``adaptive inverse``, ``torque loop`` — :mod:`pwlcomp.compensators` with their
  documented rules.
* ``NN (paper)``, ``NN without v2``, ``NN without network`` — the paper's
  compensator, and its two ablations (``use_robust=False``; ``use_nn=False``,
  v2 alone).

Sampled at 1 kHz every controller uses the sample-time rules of pwlcomp: the
NN variants :func:`pwlcomp.design_for_sampling`, the torque loop's gain and the
adaptive inverse's rate the same inner-loop limit (:mod:`pwlcomp.compensators`).
The third column is the same drive without a torque sensor
(:mod:`pwlcomp.studies.observer_column`): every compensator that reads ``T``
reads the torque observer's estimate (τ = 2 ms), its gain by the observer's
rule; its step-load case is measured against the no-load linear loop (each of
its rows says which, ``baseline``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import _validate as _v
from ..compensators.design import design_for_sampling
from ..errors import OutputGridWarning, SimulationError
from ..nonlinearity import Backlash, DeadZone, PiecewiseLinear, Saturation
from ..params.loop import PlantParams
from ..params.paper import PaperConfig, as_config
from ..signals.faults import ActuatorChange, MeasurementNoise, StepDisturbance
from ..simulation.driver import simulate
from .measure import MIN_DEVIATION, metrics, pi_gain_match, ratio, scaled_pi, total_variation
from .observer_column import (
    NO_LOAD,
    OBSERVED,
    linear_faults,
    observer_note,
    observer_of,
    with_baseline,
)
from .pool import map_jobs
from .sweeps import random_configs

__all__ = [
    "COMPENSATORS",
    "SAMPLINGS",
    "COLUMNS",
    "cases",
    "leaderboard",
    "ranking",
    "leaderboard_markdown",
    "leaderboard_figure",
    "run_case",
    "ROW_KEYS",
]

#: the compensators, in the tables' order: name -> (mode, what changes)
COMPENSATORS: dict[str, tuple[str, dict[str, Any]]] = {
    "PI only": ("pwl", {}),
    "PI, gain-matched": ("pwl", {"match": True}),
    "fixed inverse": ("inverse", {}),
    "fixed inverse, 20 % slope error": ("inverse", {"slope_error": 1.2}),
    "adaptive inverse": ("adaptive_inverse", {}),
    "torque loop": ("torque_loop", {}),
    "NN (paper)": ("nn", {}),
    "NN without v2": ("nn", {"compensator": {"use_robust": False}}),
    "NN without network": ("nn", {"compensator": {"use_nn": False}}),
}
#: the columns: continuous time, a digital drive, and the drive without a torque sensor
SAMPLINGS = ("continuous", "1 kHz, delay 1", OBSERVED)
#: ... by their short names (``pwlcomp bench --columns``)
COLUMNS = dict(zip(("continuous", "sampled", "observer"), SAMPLINGS, strict=True))
#: every row of leaderboard.json has these keys
ROW_KEYS = ("case", "compensator", "sampling", "ratio", "rms_deviation", "rms_u", "tv_u",
            "max_abs_u", "bounded")
#: the reference compensator of the ratios
BASELINE = "PI only"
#: PI gain-scale search: range and bisection steps (as the reproduction's claim 6)
SCALE_RANGE, SCALE_STEPS = (1.0, 16.0), 8
#: the run length (s) and the fault time of the fault cases (mid half-period of the square)
DURATION, FAULT_TIME = 20.0, 8.0
#: the random loops of a full and a quick leaderboard
N_RANDOM, N_RANDOM_QUICK = 20, 4

_SIX_PLANT = PlantParams(M=0.05, B=0.4)
_SIX_ACTUATOR = PiecewiseLinear((-1.0, -0.4, -0.1, 0.3, 0.9), (0.4, 1.6, 0.6, 1.2, 2.5, 0.8))


def cases(config: PaperConfig | None = None, *, quick: bool = False) -> list[dict]:
    """The leaderboard's cases: ``{"case", "config", "reference", "faults"}`` each.

    The configured actuator on both references; the six-segment servo
    (``examples/six_segments.toml``); a dead zone, a backlash and a saturation
    in the configured loop; actuator wear (slopes × 0.6 at 8 s), sensor noise
    (0.01 on w and T) and a 0.3 N·m step load; and the reliability suite's
    random loops (:func:`pwlcomp.studies.sweeps.random_configs`). ``quick``: the
    configured actuator, the six-segment servo, the dead zone, the noise and
    four random loops.

    Parameters
    ----------
    config : PaperConfig, optional
        The loop the cases are built on (the paper's by default).
    quick : bool
        The subset.

    Returns
    -------
    list of dict
    """
    cfg = as_config(config)
    cfg = dataclasses.replace(cfg, sampling=None)
    act = cfg.actuator
    out: list[dict[str, Any]] = [
        {"case": "configured actuator, sine", "config": cfg, "reference": "sine", "faults": {},
         "claim": True},
        {"case": "configured actuator, square", "config": cfg, "reference": "square",
         "faults": {}, "claim": True},
        {"case": "six-segment servo",
         "config": dataclasses.replace(cfg, plant=_SIX_PLANT, actuator=_SIX_ACTUATOR),
         "reference": "sine", "faults": {}},
        {"case": "dead zone", "config": dataclasses.replace(cfg, actuator=DeadZone(-0.15, 0.2)),
         "reference": "sine", "faults": {}},
        {"case": "backlash", "config": dataclasses.replace(cfg, actuator=Backlash(0.1)),
         "reference": "sine", "faults": {}},
        {"case": "saturation", "config": dataclasses.replace(cfg, actuator=Saturation(-0.5, 0.5)),
         "reference": "sine", "faults": {}},
        {"case": "sensor noise", "config": cfg, "reference": "sine",
         "faults": {"noise": MeasurementNoise(0.01, 0.01, seed=0, sample_time=0.05)}},
        {"case": "step load", "config": cfg, "reference": "sine",
         "faults": {"disturbance": StepDisturbance(FAULT_TIME, 0.3)}},
    ]
    try:
        wear = ActuatorChange.scaled(act, FAULT_TIME, 0.6)
        out.insert(6, {"case": "actuator wear", "config": cfg, "reference": "sine",
                       "faults": {"actuator_change": wear}})
    except TypeError:  # an actuator that cannot be scaled has no wear case
        pass
    n = N_RANDOM_QUICK if quick else N_RANDOM
    out += [{"case": f"random loop {i + 1}", "config": c, "reference": "sine", "faults": {}}
            for i, c in enumerate(random_configs(n))]
    if quick:
        keep = {"configured actuator, sine", "configured actuator, square", "six-segment servo",
                "dead zone", "sensor noise"}
        out = [c for c in out if c["case"] in keep or c["case"].startswith("random")]
    return out


def _sampled(cfg: PaperConfig, sampling: str) -> PaperConfig:
    return cfg if sampling == "continuous" else dataclasses.replace(
        cfg, sampling=design_for_sampling(cfg, 1e-3, 1, observer=observer_of(sampling)).sampling)


def _variant(cfg: PaperConfig, name: str, sampling: str):
    """``(config, mode, simulate kwargs)`` of compensator ``name``, or None where n/a."""
    mode, change = COMPENSATORS[name]
    kwargs = {}
    if "compensator" in change:
        cfg = dataclasses.replace(cfg, compensator=dataclasses.replace(cfg.compensator,
                                                                       **change["compensator"]))
    if "slope_error" in change:
        try:
            kwargs["inverse_model"] = cfg.actuator.scaled(change["slope_error"])
        except TypeError:
            return None
    if mode == "nn" and sampling != "continuous":
        cfg = design_for_sampling(cfg, 1e-3, 1, observer=observer_of(sampling))
    else:
        cfg = _sampled(cfg, sampling)
    return cfg, mode, kwargs


def _deviation(run, lin) -> float:
    """The rms deviation on the study's grid; what that grid resolves is said once, in
    leaderboard.md (not as metrics' OutputGridWarning from every worker's every row)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "the output grid", OutputGridWarning)
        return metrics(run, lin)["rms_deviation"]


def _row(case, name, sampling, run, lin, base_dev, extra=None):
    u = np.asarray(run.outputs["u"], dtype=float)
    dev = _deviation(run, lin)
    # where PI alone does not deviate there is nothing to compensate: no ratio, and the
    # row is left out of the ranking ("n/a", as a compensator that does not apply)
    judged = base_dev >= MIN_DEVIATION
    note = None if judged else (f"n/a: PI alone deviates by {base_dev:.3g} rad/s, below "
                                f"MIN_DEVIATION = {MIN_DEVIATION:g}")
    return {"case": case, "compensator": name, "sampling": sampling,
            "ratio": ratio(dev, base_dev) if judged else None, "rms_deviation": dev,
            "rms_u": float(math.sqrt(np.mean(u * u))), "tv_u": total_variation(u, DURATION),
            "max_abs_u": float(np.max(np.abs(u))),
            "bounded": None if run.bounded is None else bool(run.bounded),
            "rms_error": metrics(run)["rms_error"], "error": note} | (extra or {})


def _failed(case, name, sampling, error, extra=None):
    nan = math.nan
    return {"case": case, "compensator": name, "sampling": sampling, "ratio": nan,
            "rms_deviation": nan, "rms_u": nan, "tv_u": nan, "max_abs_u": nan,
            "bounded": False, "rms_error": nan, "error": error} | (extra or {})


def _simulate_kwargs(faults: tuple) -> dict[str, Any]:
    """What every run of a case passes to simulate: its faults, no warning for an
    unbounded run (the row says so), and the outputs only (no row reads a state)."""
    return dict(faults, on_unbounded="ignore", states=False)


@functools.lru_cache(maxsize=64)
def _baselines(cfg, ref, faults: tuple, sampling):
    """The case's ideal-actuator loop, PI alone's run and its deviation (cached per process)."""
    sim = _simulate_kwargs(faults)
    base_cfg = _sampled(cfg, sampling)
    lin = simulate(base_cfg, "linear", ref, DURATION, **linear_faults(sampling, sim))
    pwl = simulate(base_cfg, "pwl", ref, DURATION, **sim)
    return base_cfg, lin, pwl, _deviation(pwl, lin)


def run_case(job) -> dict:
    """One compensator on one case in one sampling: its row (:func:`_run_case`).

    The observer column's rows say which linear loop they are measured against
    (:func:`~pwlcomp.studies.observer_column.with_baseline`).

    Parameters
    ----------
    job : tuple
        ``(case dict, sampling, compensator name, target rms error or None)``.

    Returns
    -------
    dict
    """
    return with_baseline(_run_case(job), job[0], job[1])


def _run_case(job) -> dict:
    """One compensator on one case in one sampling: its row.

    The worker of :func:`leaderboard` (a top-level function of plain-data
    arguments, so that it pickles to a process pool). A job ``(case,
    sampling, name, target)`` with ``target`` set is a second-phase job: PI
    alone with its gains scaled to reach the rms error ``target`` (the
    gain-matched PI, or the gain scale a compensator's error asks of PI).

    Parameters
    ----------
    job : tuple
        ``(case dict, sampling, compensator name, target rms error or None)``.

    Returns
    -------
    dict
        The row (:data:`ROW_KEYS` and ``rms_error``, ``error``; ``gain_scale``
        for the gain-matched PI, ``pi_gain_scale`` for a claim job).
    """
    case, sampling, name, target = job
    cfg, ref = case["config"], case["reference"]
    faults = tuple(sorted(case["faults"].items()))
    sim = _simulate_kwargs(faults)
    base_cfg, lin, pwl, base_dev = _baselines(cfg, ref, faults, sampling)
    label = case["case"]
    if name == "PI, gain-matched":
        return _gain_matched(label, base_cfg, ref, sim, lin, base_dev, target, sampling)
    if target is not None:  # the claim: the PI gain scale that reaches this compensator's error
        try:
            scale = _pi_scale(base_cfg, ref, sim, target)[0]
        except SimulationError:
            scale = None
        return {"case": label, "compensator": name, "sampling": sampling,
                "pi_gain_scale": scale}
    if name == BASELINE:
        return _row(label, name, sampling, pwl, lin, base_dev)
    variant = _variant(cfg, name, sampling)
    if variant is None:
        return _failed(label, name, sampling, "n/a: the model cannot be scaled")
    vcfg, mode, kwargs = variant
    try:
        run = simulate(vcfg, mode, ref, DURATION, **sim, **kwargs)
    except SimulationError as exc:
        return _failed(label, name, sampling, str(exc))
    return _row(label, name, sampling, run, lin, base_dev)


def _pi_scale(cfg, ref, sim, target):
    """The smallest scale of ``(Kp, Ki)`` at which PI alone's rms error is ``target``.

    Returns ``(scale, config)``; ``scale`` is ``None`` (and ``config`` the
    largest scale tried) when the search range does not reach it.
    """
    def err(s):
        return metrics(simulate(scaled_pi(cfg, s), "pwl", ref, DURATION, **sim))["rms_error"]

    lo, hi = SCALE_RANGE
    res = pi_gain_match(err, target, err(lo), lo, hi, SCALE_STEPS)
    return ((res["scale"], scaled_pi(cfg, res["scale"])) if res["reached"]
            else (None, scaled_pi(cfg, hi)))


def _gain_matched(label, cfg, ref, sim, lin, base_dev, target, sampling):
    """PI alone, its gains scaled until its rms error is the NN's (``target``)."""
    name = "PI, gain-matched"
    if target is None or not math.isfinite(target):
        return _failed(label, name, sampling, "n/a: no NN run to match", {"gain_scale": None})
    try:
        scale, scaled = _pi_scale(cfg, ref, sim, target)
        run = simulate(scaled, "pwl", ref, DURATION, **sim)
    except SimulationError as exc:
        return _failed(label, name, sampling, str(exc), {"gain_scale": None})
    return _row(label, name, sampling, run, lin, base_dev, {"gain_scale": scale})


def leaderboard(config: PaperConfig | None = None, *, quick: bool = False,
                compensators: Sequence[str] | None = None, samplings: Sequence[str] = SAMPLINGS,
                only_cases: Sequence[str] | None = None, executor=None,
                progress: bool = True) -> dict:
    """Run the leaderboard: every case × compensator × sampling.

    Parameters
    ----------
    config : PaperConfig, optional
        The loop the cases are built on (:func:`cases`).
    quick : bool
        The quick subset of cases (about 10 s on two cores, the loops compiled).
    compensators : sequence of str, optional
        A subset of :data:`COMPENSATORS` (``PI only`` is always run: the
        ratios' reference; ``PI, gain-matched`` needs ``NN (paper)``).
    samplings : sequence of str
        A subset of :data:`SAMPLINGS`.
    only_cases : sequence of str, optional
        Only the cases of these names (of :func:`cases`).
    executor : concurrent.futures.Executor, optional
        Where the cases run (see :func:`pwlcomp.sweep`).
    progress : bool
        A progress bar (tqdm, if installed).

    Returns
    -------
    dict
        ``rows`` (one per case × compensator × sampling, with :data:`ROW_KEYS`),
        ``ranking`` (:func:`ranking`), ``cases`` (names), ``seconds``.

    Raises
    ------
    ValueError
        For an unknown compensator, sampling or case name.
    """
    names = list(COMPENSATORS) if compensators is None else list(compensators)
    for i, n in enumerate(names):
        if not isinstance(n, str) or n not in COMPENSATORS:
            raise ValueError(f"unknown compensator {n!r} (compensators[{i}]); use one of "
                             f"{', '.join(map(repr, COMPENSATORS))}")
    names = list(dict.fromkeys(names))  # each compensator once, in the order given
    if BASELINE not in names:
        names.insert(0, BASELINE)
    if "PI, gain-matched" in names and "NN (paper)" not in names:
        raise ValueError("compensator 'PI, gain-matched' matches 'NN (paper)': include it too")
    for i, s in enumerate(samplings):
        _v.choice(f"samplings[{i}]", s, SAMPLINGS)
    samplings = list(dict.fromkeys(samplings))
    t0 = time.perf_counter()
    all_cases = cases(config, quick=quick)
    if only_cases is not None:
        known = [c["case"] for c in all_cases]
        for i, n in enumerate(only_cases):
            if n not in known:
                raise ValueError(f"unknown case {n!r} (only_cases[{i}]); use one of "
                                 f"{', '.join(map(repr, known))}")
        all_cases = [c for c in all_cases if c["case"] in only_cases]
    first = [n for n in names if n != "PI, gain-matched"]
    jobs = [(c, s, n, None) for c in all_cases for s in samplings for n in first]
    rows = map_jobs(run_case, jobs, executor=executor, progress=progress, desc="bench")
    by = {(r["case"], r["sampling"], r["compensator"]): r for r in rows}
    second = []   # the gain-matched PI, and the gain scale each compensator's error asks of PI
    for c in all_cases:
        for s in samplings:
            nn = by[c["case"], s, "NN (paper)"] if "NN (paper)" in names else None
            if "PI, gain-matched" in names:
                second.append((c, s, "PI, gain-matched", None if nn is None or nn["error"]
                               else nn["rms_error"]))
            if c.get("claim"):
                second += [(c, s, n, by[c["case"], s, n]["rms_error"]) for n in first
                           if n != BASELINE and not by[c["case"], s, n]["error"]]
    done = map_jobs(run_case, second, executor=executor, progress=progress, desc="bench, PI gains")
    for r in done:
        if "pi_gain_scale" in r:
            by[r["case"], r["sampling"], r["compensator"]]["pi_gain_scale"] = r["pi_gain_scale"]
        else:
            rows.append(r)
    order = {n: i for i, n in enumerate(names)}
    index = {c["case"]: i for i, c in enumerate(all_cases)}
    rows.sort(key=lambda r: (index[r["case"]], SAMPLINGS.index(r["sampling"]),
                             order[r["compensator"]]))
    return {"rows": rows, "ranking": ranking(rows), "cases": [c["case"] for c in all_cases],
            "compensators": names, "samplings": list(samplings),
            "seconds": time.perf_counter() - t0, "quick": quick}


def ranking(rows: Sequence[dict]) -> list[dict]:
    """The overall ranking, computed from the rows: median ratio per compensator and sampling.

    Parameters
    ----------
    rows : sequence of dict
        Rows with :data:`ROW_KEYS` (as in ``leaderboard.json``).

    Returns
    -------
    list of dict
        ``sampling``, ``compensator``, ``median_ratio``, ``worst_ratio``,
        ``bounded`` (share of runs checked and bounded), ``cases`` (how many
        rows), best first within each sampling; a compensator that is unbounded
        or failed somewhere counts as ``inf`` there (a run whose bound was
        unknown, ``bounded`` ``None``, keeps its ratio).
    """
    out = []
    for sampling in dict.fromkeys(r["sampling"] for r in rows):
        group = []
        for name in dict.fromkeys(r["compensator"] for r in rows):
            rs = [r for r in rows if r["sampling"] == sampling and r["compensator"] == name
                  and not str(r.get("error") or "").startswith("n/a")]
            if not rs:
                continue
            vals = [r["ratio"] if r["bounded"] is not False and r["ratio"] is not None
                    and math.isfinite(r["ratio"]) else math.inf for r in rs]
            group.append({"sampling": sampling, "compensator": name,
                          "median_ratio": float(np.median(vals)), "worst_ratio": max(vals),
                          "bounded": sum(r["bounded"] is True for r in rs) / len(rs),
                          "cases": len(rs)})
        out += sorted(group, key=lambda g: (g["median_ratio"], g["worst_ratio"]))
    return out


#: a row's bounded-ness in the tables (None: the linear bound was unknown, not checked)
_BOUNDED_WORD = {True: "yes", False: "**no**", None: "not checked"}


def _pct(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—" if x is None or math.isnan(x) else "∞"
    return f"{100 * x:.3g} %"


def leaderboard_markdown(result: dict) -> str:
    """``leaderboard.md``: the ranking, the paper's gain claim, one table per case.

    Parameters
    ----------
    result : dict
        From :func:`leaderboard` (or ``leaderboard.json`` read back).

    Returns
    -------
    str
    """
    rows = result["rows"]
    L = ["# pwlcomp bench: which compensator?\n",
         f"{len(result['cases'])} cases × {len(result['compensators'])} compensators × "
         f"{len(result['samplings'])} samplings, {DURATION:g} s runs"
         + (" (`--quick` subset)" if result.get("quick") else "") + ". *Ratio* = rms deviation "
         "of w from the case's ideal-actuator loop (same faults, same sampling) / that of PI "
         "alone; TV(u) = total variation of u per second (chattering). Sampled: 1 kHz, one "
         "sample of computation delay, each controller with pwlcomp's sample-time rule. "
         "Compensators and settings: `pwlcomp.studies.leaderboard` (README, "
         "\"Which compensator?\"). In continuous time the deviations are on a 0.01 s grid, "
         "which samples the transient after a jump of the reference or the load (the "
         "square wave, the step load; time constant about 10 ms) without resolving it: there "
         "they depend on the grid (`pwlcomp.metrics` warns).\n",
         *observer_note(result["samplings"]),
         "## Overall ranking (median ratio over the cases; unbounded or failed = ∞)\n"]
    for sampling in result["samplings"]:
        ranked = [r for r in result["ranking"] if r["sampling"] == sampling]
        if not ranked:
            L += [f"### {sampling}\n", "No case to rank: PI alone does not deviate from the "
                  f"ideal-actuator loop in any (rms below {MIN_DEVIATION:g} rad/s), so there is "
                  "nothing to compensate.\n"]
            continue
        L += [f"### {sampling}\n", "| rank | compensator | median ratio | worst ratio | "
              "bounded | cases |", "|---|---|---|---|---|---|"]
        for i, g in enumerate(ranked):
            L.append(f"| {i + 1} | {g['compensator']} | {_pct(g['median_ratio'])} | "
                     f"{_pct(g['worst_ratio'])} | {100 * g['bounded']:.0f} % | {g['cases']} |")
        L.append("")
    claim = [r for r in rows if "pi_gain_scale" in r or "gain_scale" in r]
    if claim:
        L += ["## \"PI alone requires much higher gain\" — against every compensator\n",
              "The PI gain scale (Kp and Ki together) at which PI alone reaches each "
              "compensator's rms tracking error on the configured loop (search range "
              f"{SCALE_RANGE[0]:g}–{SCALE_RANGE[1]:g}; — = not reached).\n",
              "| case | sampling | compensator | its rms error | PI gain scale needed |",
              "|---|---|---|---|---|"]
        for r in claim:
            s = r.get("pi_gain_scale", r.get("gain_scale"))
            e = r["rms_error"]        # None in leaderboard.json where the run failed
            e_text = "—" if e is None or not math.isfinite(e) else f"{e:.4g}"
            L.append(f"| {r['case']} | {r['sampling']} | {r['compensator']} | "
                     f"{e_text} | {'—' if s is None else f'{s:.3g}'} |")
        L.append("")
    L.append("## Per case\n")
    for case in result["cases"]:
        L += [f"### {case}\n", "| sampling | compensator | ratio | rms dev. (rad/s) | rms u | "
              "TV(u) (1/s) | max abs(u) | bounded |", "|---|---|---|---|---|---|---|---|"]
        for r in rows:
            if r["case"] != case:
                continue
            if r["error"]:
                L.append(f"| {r['sampling']} | {r['compensator']} | — | — | — | — | — | "
                         f"{'n/a' if r['error'].startswith('n/a') else '**failed**'} |")
                continue
            mark = " †" if r.get("baseline") == NO_LOAD else ""
            L.append(f"| {r['sampling']}{mark} | {r['compensator']} | {_pct(r['ratio'])} | "
                     f"{r['rms_deviation']:.3g} | {r['rms_u']:.3g} | {r['tv_u']:.3g} | "
                     f"{r['max_abs_u']:.3g} | {_BOUNDED_WORD[r['bounded']]} |")
        L.append("")
    return "\n".join(L)


def leaderboard_figure(result: dict):
    """A heat map per sampling: cases × compensators, colour = log10 of the ratio.

    Parameters
    ----------
    result : dict
        From :func:`leaderboard`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import colormaps  # noqa: PLC0415 - only when drawing
    from matplotlib.colors import Normalize  # noqa: PLC0415
    from matplotlib.figure import Figure  # noqa: PLC0415

    comps, cases_ = result["compensators"], result["cases"]
    # at least 3.6 in tall: the colour bar and its label need it (one case run alone)
    fig = Figure(figsize=(4.2 + 2.6 * len(result["samplings"]),
                          max(3.6, 2.0 + 0.28 * len(cases_))), layout="constrained")
    axes = fig.subplots(1, len(result["samplings"]), squeeze=False, sharey=True)[0]
    norm = Normalize(-4, 1)
    cmap = colormaps["RdYlGn_r"].with_extremes(bad="0.85")
    im = None
    for ax, sampling in zip(axes, result["samplings"], strict=True):
        grid = np.full((len(cases_), len(comps)), np.nan)
        for r in result["rows"]:
            if r["sampling"] == sampling and not r["error"] and r["ratio"] and r["ratio"] > 0:
                v = math.log10(r["ratio"]) if r["bounded"] is not False else 1.0
                grid[cases_.index(r["case"]), comps.index(r["compensator"])] = v
        im = ax.imshow(grid, cmap=cmap, norm=norm, aspect="auto")
        for (i, j), v in np.ndenumerate(grid):
            if np.isfinite(v):
                ax.text(j, i, f"{10 ** v:.0e}" if v < -2 else f"{10 ** v:.2f}", ha="center",
                        va="center", fontsize=5.5, color="white" if v < -3 or v > 0.5 else "k",
                        in_layout=False)  # inside its cell: the layout need not measure it
        ax.set_xticks(range(len(comps)), comps, rotation=55, ha="right", fontsize=7.5)
        ax.set_yticks(range(len(cases_)), cases_, fontsize=7.5)
        ax.set_title(sampling, fontsize=9)
    cb = fig.colorbar(im, ax=list(axes), shrink=0.8)  # type: ignore[arg-type]  # (drawn)
    # two lines: one ran past the top of a short figure (--quick, a few --cases)
    cb.set_label("log10(rms deviation / PI alone's)\ngrey: n/a; top: unbounded", fontsize=8)
    fig.suptitle("pwlcomp bench: every compensator on every case", fontsize=10)
    return fig
