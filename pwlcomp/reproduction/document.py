"""The reproduction's documents: ``metrics.json``, ``report.md``, the terminal summary.

:func:`write_reproduction` renders every figure and document in memory first
and only then writes them, each atomically (:mod:`pwlcomp._io`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from .._io import atomic_write_set, figure_bytes, json_text
from ..analysis.bounds import BOUND_FACTOR
from ..compensators.design import inner_loop_gain
from ..studies.measure import ratio
from ..studies.pool import local_pool, map_jobs
from .claims import claim_text, fmt, unmeasurable
from .figures import beyond_figure, comparison_figure, fault_figure
from .runs import Reproduction
from .settings import BEYOND_FIGURE, EDGE_SKIP, FAULT_FIGURE, RECOVERY_TARGET, REFERENCES

__all__ = ["write_reproduction", "metrics_document", "summary_table", "report_markdown",
           "loop_of"]


def write_reproduction(rep: Reproduction, out, *, executor=None,
                       workers: int | None = None) -> list[Path]:
    """Write the figures, ``metrics.json`` and ``report.md`` into ``out``.

    Every file is rendered in memory first and only then written, as one set
    (:func:`pwlcomp._io.atomic_write_set`): a failure while rendering writes
    nothing, and a failure or a Ctrl-C while writing leaves the previous set
    complete (never half written, never new figures beside an old report, no
    temporary file left).

    Parameters
    ----------
    rep : Reproduction
        From :func:`~pwlcomp.reproduction.reproduce`.
    out : str or os.PathLike
        Folder (created if needed).
    executor : concurrent.futures.Executor, optional
        Where the figures are drawn (each is a job); by default a process pool
        of ``workers``.
    workers : int, optional
        Processes for the default pool: every available core by default; 1
        draws them in this process. Ignored with ``executor``.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    OSError
        If the folder cannot be created or a file cannot be written.
    """
    out = Path(out)
    jobs = _figure_jobs(rep)
    # the slow figures first (the faults' six log panels take as long as the six
    # comparisons together), so that two workers finish together
    order = sorted(range(len(jobs)), key=lambda i: jobs[i][1][0] == "comparison")
    todo = [jobs[i][1] for i in order]
    if executor is None:
        pool = local_pool(workers) if len(jobs) > 1 else None
        if pool is None:
            drawn = map_jobs(_draw, todo)
        else:
            with pool:
                drawn = map_jobs(_draw, todo, executor=pool)
    else:
        drawn = map_jobs(_draw, todo, executor=executor)
    pngs = dict(zip(order, drawn, strict=True))
    # (name, bytes), all rendered before anything is written
    files = [(name, pngs[i]) for i, (name, _) in enumerate(jobs)]
    files.append(("metrics.json", json_text(metrics_document(rep)).encode("utf-8")))
    files.append(("report.md", report_markdown(rep).encode("utf-8")))
    out.mkdir(parents=True, exist_ok=True)
    return atomic_write_set(out, files)


def _figure_jobs(rep: Reproduction) -> list:
    """``(file name, job)`` of every figure; a job holds only the runs it draws."""
    jobs: list[tuple[str, tuple[str, tuple]]] = []
    figs = (
        ("fig6", ("linear", "pwl"), "w",
         "output with and without the piecewise-linear nonlinearity"),
        ("fig7", ("pwl", "nn"), "w", "output without and with NN compensation"),
        ("fig8", ("linear", "pwl", "nn"), "T", "control input T"),
    )
    for stem, modes, signal, title in figs:
        for panel, ref in zip("ab", REFERENCES, strict=True):
            label = f"Fig. {stem[3:]}({panel}): {title}"
            runs = {(ref, m): rep.responses[ref, m] for m in ("linear", *modes)}
            jobs.append((f"{stem}{panel}.png", ("comparison", (runs, ref, modes, signal, label))))
    if rep.faults:
        lean = replace(rep, responses={(r, "linear"): rep.responses[r, "linear"]
                                       for r in REFERENCES}, beyond={})
        jobs.append((FAULT_FIGURE, ("faults", (lean,))))
    if rep.beyond:
        jobs.append((BEYOND_FIGURE, ("beyond", (rep.beyond, "sine"))))
    return jobs


def _draw(job) -> bytes:
    """One figure of :func:`_figure_jobs`, as PNG bytes (a top-level function, for pools)."""
    kind, args = job
    draws: dict[str, Callable[..., Any]] = {
        "comparison": comparison_figure, "faults": fault_figure, "beyond": beyond_figure}
    draw = draws[kind]
    return figure_bytes(draw(*args))


def metrics_document(rep: Reproduction) -> dict:
    """The content of ``metrics.json`` (before :func:`~pwlcomp._io.to_jsonable`).

    Parameters
    ----------
    rep : Reproduction
        From :func:`~pwlcomp.reproduction.reproduce`.

    Returns
    -------
    dict
        Keys: ``config`` (:meth:`PaperConfig.to_dict
        <pwlcomp.PaperConfig.to_dict>`), ``run_settings`` (``loop``: which loop
        every number comes from, :func:`loop_of`), ``runs``,
        ``kb_sweep``, ``gain_scale``, ``ablation``, ``theorem2``, ``claims``
        (each ``{"id", "claim", "paper", "criterion", "measured", "holds",
        "not_judged"}``), ``faults`` (``{"criterion", "holds", "rows"}``: per
        fault and reference), ``weak_spot`` (``{"bound_factor", "rows"}``: the
        compensator without v2) and ``beyond_the_paper`` (the rows of
        :func:`~pwlcomp.reproduction.beyond.study`). A verdict (``holds``) or a
        ratio is ``null`` where the run gives nothing to judge, with the reason
        in ``not_judged`` (:func:`~pwlcomp.reproduction.claims.unmeasurable`).
    """
    from .._version import __version__  # noqa: PLC0415

    return {
        "config": rep.config.to_dict(),
        "run_settings": {"duration": rep.duration, "backend": rep.backend, "method": rep.method,
                         "references": list(REFERENCES), "edge_skip": EDGE_SKIP,
                         "simulations": rep.simulations, "seconds": rep.seconds,
                         "pwlcomp_version": __version__, "loop": loop_of(rep.config)},
        "runs": rep.runs,
        "kb_sweep": rep.kb_sweep,
        "gain_scale": rep.gain_scale,
        "ablation": rep.ablation,
        "theorem2": rep.theorem2,
        "claims": rep.claims,
        "faults": {"criterion": _FAULT_CRITERION, "holds": _faults_hold(rep.faults),
                   "rows": rep.faults},
        "weak_spot": {"bound_factor": BOUND_FACTOR, "rows": rep.weak_spot},
        "beyond_the_paper": rep.beyond.get("rows", []),
    }


def loop_of(config) -> dict:
    """Which loop every run of the reproduction is: continuous, or sampled and how.

    Parameters
    ----------
    config : PaperConfig
        The reproduction's configuration.

    Returns
    -------
    dict
        ``kind`` (``"continuous"`` or ``"sampled"``) and the compensator's
        ``delta``; for a sampled loop also ``Ts``, ``delay``, ``method``,
        ``w_quantum``, ``T_quantum``.

    Examples
    --------
    >>> from pwlcomp import PaperConfig
    >>> loop_of(PaperConfig())
    {'kind': 'continuous', 'delta': 0.01}
    """
    s = config.sampling
    out = {"kind": "continuous" if s is None else "sampled"}
    if s is not None:
        out.update(Ts=s.Ts, delay=s.delay, method=s.method, w_quantum=s.w_quantum,
                   T_quantum=s.T_quantum)
    out["delta"] = config.compensator.delta
    return out


def _loop_words(config) -> str:
    """The loop of :func:`loop_of` in a sentence."""
    s = config.sampling
    delta = config.compensator.delta
    if s is None:
        return f"the continuous loop (no sampling), compensator δ = {delta:g}"
    measured = ("exact measurements" if not (s.w_quantum or s.T_quantum) else
                f"measurements in steps of {s.w_quantum:g} rad/s and {s.T_quantum:g} N·m")
    return (f"the **sampled** loop: Ts = {s.Ts:g} s, {s.delay} sample(s) of computation "
            f"delay, method {s.method}, {measured}, compensator δ = {delta:.3g}")


_FAULT_CRITERION = (
    "under each fault and reference, the NN-compensated run is bounded (simulate's check: "
    f"max |w| <= {BOUND_FACTOR:g} x the linear loop's bound) and its rms |w - w_linear| "
    "after the fault starts (linear loop under the same fault) is at most "
    f"{1 - RECOVERY_TARGET:.0%} of PI-alone's, i.e. recovery >= {RECOVERY_TARGET:.0%}")


def _faults_hold(rows):
    """False if a judged fault run fails, None if none is judged, else True."""
    judged = [r["holds"] for r in rows if r["holds"] is not None]
    return None if not judged else all(judged)


def _verdict(holds, yes="holds", no="does not hold", none="not judged") -> str:
    return none if holds is None else (yes if holds else no)


def _percent(x) -> str:
    return "—" if x is None else f"{100 * x:.1f} %"


#: simulate's bounded-ness verdict (None: the bound was unknown) in the report's words
_BOUNDED_WORD = {True: "bounded", False: "UNBOUNDED", None: "unchecked"}
_YES_NO = {True: "yes", False: "**no**", None: "not checked"}


def _slow_pole(config) -> float:
    """The slowest pole (rad/s) of the linearised PI loop with an ideal actuator."""
    import numpy as np  # noqa: PLC0415

    from ..analysis.linear import segment_loops  # noqa: PLC0415 - python-control only when writing

    return float(max(np.real(segment_loops(config, 1.0)[1].poles())))


def summary_table(rep: Reproduction) -> str:
    """The short terminal table: runs, then one line per claim and per fault run.

    Parameters
    ----------
    rep : Reproduction
        From :func:`~pwlcomp.reproduction.reproduce`.

    Returns
    -------
    str
        Plain text, one line per row (what ``pwlcomp reproduce`` prints).
    """
    lines = [f"loop: {_loop_words(rep.config).replace('**', '')}",
             f"{'reference':9s} {'mode':8s} {'rms_error':>10s} {'rms_dev':>10s} "
             f"{'rms_T_dev':>10s}"]
    for r in rep.runs:
        lines.append(f"{r['reference']:9s} {r['mode']:8s} {r['rms_error']:10.4f} "
                     f"{r['rms_deviation']:10.3g} {r['rms_actuator_deviation']:10.3g}")
    lines.append("")
    for c in rep.claims:
        verdict = _verdict(c["holds"], "HOLDS", "FAILS", "NOT JUDGED")
        lines.append(f"claim {c['id']}: {verdict:5s}  {c['claim']}")
    for r in rep.faults:
        recovery = ("not judged" if r["recovery"] is None
                    else f"{100 * r['recovery']:5.1f} %")
        lines.append(f"fault {r['fault']:16s} {r['reference']:6s} "
                     f"{_BOUNDED_WORD[r['bounded_nn']]:9s} recovery {recovery}")
    return "\n".join(lines)


def report_markdown(rep: Reproduction) -> str:
    """``report.md``: setup, runs table, claim by claim, K_b sweep, ablation.

    Then, when the reproduction has them, the faults, the weak spot, beyond
    the paper, and the list of figures.

    Parameters
    ----------
    rep : Reproduction
        From :func:`~pwlcomp.reproduction.reproduce`.

    Returns
    -------
    str
        Markdown text.
    """
    from .._version import __version__  # noqa: PLC0415

    cfg = rep.config
    L: list[str] = []
    w = L.append
    w("# pwlcomp reproduction report\n")
    w(f"Jang, *Neural Networks Compensation of Systems with Multi-segment Piecewise Linear "
      f"Nonlinearities*, Section 5, re-simulated with pwlcomp {__version__}: "
      f"{rep.simulations} simulations of {rep.duration:g} s each, backend `{rep.backend}`, "
      f"method {rep.method}, "
      f"{rep.seconds:.1f} s wall time. Every parameter is in `metrics.json` (`config`).\n")
    w(f"Plant M = {cfg.plant.M:g}, B = {cfg.plant.B:g}; PI Kp = {cfg.pi.Kp:g}, "
      f"Ki = {cfg.pi.Ki:g}; filter {cfg.filter.gain:g}·s/(s + {cfg.filter.pole:g}); actuator "
      f"{cfg.actuator.describe()}; "
      f"NN L = {cfg.compensator.hidden}, S = {cfg.compensator.S:g}, Q = {cfg.compensator.Q:g}, "
      f"k = {cfg.compensator.k:g}, K_b = {cfg.compensator.Kb:g}, K_Z = "
      f"({cfg.compensator.KZ1:g}, {cfg.compensator.KZ2:g}, {cfg.compensator.KZ3:g}), "
      f"Z_M = {cfg.compensator.ZM:g}.\n")
    w(f"*Loop:* every run of this report, the linear baselines included, is "
      f"{_loop_words(cfg)}; the K_b sweep, the ablation and the faults change only what "
      "they name." + (" A sampled loop's numbers are not the paper's continuous ones: "
                      "its δ and sample time set the robustifying term's gain on T~, "
                      "which decides claim 5 in particular." if cfg.sampled else "") + "\n")
    w("## Runs\n")
    w("Deviation = difference from the linear loop (ideal actuator, same PI) on the same "
      "grid. `_ss` = last half of the run without the first "
      f"{EDGE_SKIP:g} s after each jump of the reference (see the note under claim 3).\n")
    w("| reference | mode | rms error (rad/s) | max error (rad/s) | rms dev. w (rad/s) | "
      "max dev. w (rad/s) | rms dev. T (N·m) | rms dev. T, _ss (N·m) | max abs(T~), _ss (N·m) |")
    w("|---|---|---|---|---|---|---|---|---|")
    for r in rep.runs:
        w(f"| {r['reference']} | {r['mode']} | {fmt(r['rms_error'])} | {fmt(r['max_error'])} | "
          f"{fmt(r['rms_deviation'], 3)} | {fmt(r['max_deviation'], 3)} | "
          f"{fmt(r['rms_actuator_deviation'], 3)} | {fmt(r['rms_actuator_deviation_ss'], 3)} | "
          f"{fmt(r['max_T_tilde_ss'], 3)} |")
    w("")
    w("Note that the *linear* PI loop itself tracks `sin t` with an rms error of "
      f"{fmt(next(r['rms_error'] for r in rep.runs if r['mode'] == 'linear'), 3)} rad/s: its "
      f"slow closed-loop pole is at {_slow_pole(rep.config):.3g} rad/s (linearised, ideal "
      "actuator; see `pwlcomp analyze`). The compensator can "
      "at best give back this linear loop, so the claims below are about deviations from it.\n")
    w("## Claims\n")
    for c in rep.claims:
        w(f"### ({c['id']}) {c['claim']} — **{_verdict(c['holds'])}**\n")
        w(f"*Paper:* {c['paper']}.\n")
        w(f"*Criterion:* {c['criterion']}.\n")
        w(f"*Measured:* {claim_text(c)}\n")
        if c["id"] == 5 and cfg.sampled:
            w(f"*Loop:* measured on {_loop_words(cfg)}; there the robustifying term's gain "
              f"on T~ near 0 is g = K_b + K_Z1·Z_b + K_Z3·Z_b²/δ ≈ {inner_loop_gain(cfg):.3g} "
              "1/s (`pwlcomp.compensators.design.inner_loop_gain`), so the verdict belongs to "
              "this sampled loop, not to the paper's continuous one.\n")
        if c["holds"] is None:
            w(f"*Not judged:* {c['not_judged']}.\n")
    w("## K_b sweep (sine reference)\n")
    w("| design | K_b | max abs(T~), _ss (N·m) | Eq. (49) bound (N·m) | rms dev. w (rad/s) |")
    w("|---|---|---|---|---|")
    for r in rep.kb_sweep:
        w(f"| {r['design']} | {r['Kb']:g} | {fmt(r['max_T_tilde_ss'], 3)} | "
          f"{fmt(r['eq49_bound'], 3)} | {fmt(r['rms_deviation'], 3)} |")
    w("")
    c = rep.theorem2["constants"]
    w("Eq. (49) constants: " + ", ".join(f"{k} = {fmt(v)}" for k, v in c.items()) + ". "
      "Assumed where the paper is silent: " + "; ".join(rep.theorem2["assumptions"]) + ".\n")
    w("## Ablation\n")
    w("What each part of the compensator contributes (NN mode, the configuration's gains).\n")
    w("| reference | variant | rms error (rad/s) | rms dev. w (rad/s) | dev. ratio to pwl | "
      "rms dev. T, _ss (N·m) | max abs(T~), _ss (N·m) |")
    w("|---|---|---|---|---|---|---|")
    for r in rep.ablation:
        w(f"| {r['reference']} | {r['variant']} | {fmt(r['rms_error'])} | "
          f"{fmt(r['rms_deviation'], 3)} | {fmt(r['deviation_ratio_to_pwl'], 3)} | "
          f"{fmt(r['rms_actuator_deviation_ss'], 3)} | {fmt(r['max_T_tilde_ss'], 3)} |")
    w("")
    w(_ablation_text(rep))
    if rep.faults:
        w("")
        w(_faults_markdown(rep))
    if rep.weak_spot:
        w("")
        w(_weak_spot_markdown(rep))
    if rep.beyond:
        w("")
        w(_beyond_markdown(rep))
    w("\n## Figures\n")
    for stem, what in (("fig6", "output with/without the nonlinearity"),
                       ("fig7", "output without/with NN compensation"),
                       ("fig8", "control input T")):
        w(f"- {what}: [{stem}a.png]({stem}a.png) (sine), [{stem}b.png]({stem}b.png) (square)")
    if rep.faults:
        w(f"- faults: [{FAULT_FIGURE}]({FAULT_FIGURE})")
    if rep.beyond:
        w(f"- beyond the paper: [{BEYOND_FIGURE}]({BEYOND_FIGURE})")
    w("")
    return "\n".join(L)


def _beyond_markdown(rep: Reproduction) -> str:
    L = ["## Beyond the paper: other actuators\n",
         "The paper's conclusion says the scheme applies to other actuator nonlinearities. "
         "The same loop and gains, with the actuator replaced; deviation of w from the loop "
         "with an ideal actuator.\n",
         "| actuator | reference | rms dev. PI only (rad/s) | fixed inverse | with NN | "
         "NN / PI only | max abs(u), NN |",
         "|---|---|---|---|---|---|---|"]
    for r in rep.beyond["rows"]:
        d = r["rms_deviation"]
        L.append(f"| {r['actuator']} | {r['reference']} | {fmt(d['pwl'], 3)} | "
                 f"{fmt(d['inverse'], 3)} | {fmt(d['nn'], 3)} | {fmt(r['ratio_nn_pwl'], 3)} | "
                 f"{fmt(r['max_abs_u_nn'], 3)} |")
    for r in rep.beyond["rows"]:
        if "limits" in r:
            no_aw = r["max_abs_u_no_anti_windup"]
            no_aw = ("is stopped as divergent" if no_aw is None
                     else f"reaches max abs(u) = {fmt(no_aw, 3)}")
            L.append(f"\n{r['actuator']}: no compensator can deliver more than the limits, so "
                     f"the compensated deviation equals the uncompensated one; the anti-windup "
                     f"(T~ computed from clip(T_des)) keeps max abs(u) = "
                     f"{fmt(r['max_abs_u_nn'], 3)}, while the paper's law without it "
                     f"{no_aw}.")
    return "\n".join(L)


def _faults_markdown(rep: Reproduction) -> str:
    L = ["## Faults\n"]
    w = L.append
    holds = _faults_hold(rep.faults)
    w("Does the compensator stay bounded, and still do its job, when the world is not the "
      "paper's? Each loop runs under the fault and is compared with the **ideal-actuator "
      "(linear) loop under the same fault**: the compensator's job is to undo the actuator's "
      "nonlinearity, not the fault itself (the PI loop rejects a disturbance for the ideal "
      "actuator too), so that comparison isolates it. *Recovery* = 1 − dev(PI + NN) / "
      "dev(PI alone): the share of PI-alone's deviation that the compensator removes, with "
      "dev = rms |w − w_lin,fault| from the start of the fault on (the whole run for the "
      "noise). The last column is the fault's size: what it does to the linear loop.\n")
    for sc in dict.fromkeys((r["fault"], r["description"]) for r in rep.faults):
        w(f"- *{sc[0]}*: {sc[1]}")
    w("")
    w("| fault | reference | PI + NN bounded (max abs(w) / linear bound) | max abs(state), "
      "PI + NN | rms dev. PI alone (rad/s) | rms dev. PI + NN (rad/s) | recovery | "
      "recovery without the fault | the fault's effect on the linear loop (rad/s) |")
    w("|---|---|---|---|---|---|---|---|---|")
    for r in rep.faults:
        w(f"| {r['fault']} | {r['reference']} | {_YES_NO[r['bounded_nn']]} "
          f"({fmt(r['bound_ratio_nn'], 3)}) | {fmt(r['max_abs_state_nn'], 3)} | "
          f"{fmt(r['rms_deviation_pwl'], 3)} | {fmt(r['rms_deviation_nn'], 3)} | "
          f"{_percent(r['recovery'])} | {_percent(r['nominal_recovery'])} | "
          f"{fmt(r['fault_effect_on_linear'], 3)} |")
    w("")
    judged = [r for r in rep.faults if r["holds"] is not None]
    verdict = _verdict(holds, "Holds", "Does not hold", "Not judged")
    w(f"*Criterion:* {_FAULT_CRITERION}. **{verdict}**: holds for "
      f"{sum(bool(r['holds']) for r in judged)} of the {len(judged)} fault runs judged (of "
      f"{len(rep.faults)}). Figure: [{FAULT_FIGURE}]({FAULT_FIGURE}).")
    for r in rep.faults:
        if r["holds"] is None:
            w(f"\n*Not judged* ({r['fault']}, {r['reference']}): {r['not_judged']}.")
    return "\n".join(L)


def _weak_spot_markdown(rep: Reproduction) -> str:
    L = ["## Weak spot: the compensator without v2\n"]
    w = L.append
    w("Without its robustifying term (`CompensatorParams(use_robust=False)`) the only "
      "restoring action on T~ is K_b times the actuator's slope, and at small K_b the "
      "velocity can run away slowly, for tens of seconds, without reaching the 1e6 "
      "divergence stop. `pwlcomp.simulate` checks every run against the most the linear PI "
      "loop could produce for the same inputs (`linear_bound`: the L1 norm of its impulse "
      "response, for the ideal actuator and each segment slope) and flags a run whose "
      f"max |w| exceeds {BOUND_FACTOR:g} times it (`UnboundedRunWarning`, or a "
      "`SimulationError` with `on_unbounded='raise'`). The runs of this report without v2:\n")
    w("| K_b | reference | rms dev. / PI alone's | max abs(w) / linear bound | verdict |")
    w("|---|---|---|---|---|")
    for r in rep.weak_spot:
        if r["bounded"] is None:
            verdict = "not checked (the linear bound is unknown)"
        elif not r["bounded"]:
            verdict = "**runaway** (flagged by simulate)"
        elif r["ratio_to_pwl"] is None:
            verdict = "bounded; not judged against PI alone (it does not deviate measurably)"
        elif r["growing"]:
            verdict = "deviation still growing at the end"
        elif r["ratio_to_pwl"] > 1:
            verdict = "bounded, but worse than PI alone"
        else:
            verdict = "bounded"
        w(f"| {r['Kb']:g} | {r['reference']} | {fmt(r['ratio_to_pwl'], 3)} | "
          f"{fmt(r['bound_ratio'], 3)} | {verdict} |")
    w("")
    full = [r for r in (*rep.kb_sweep, *rep.ablation)
            if r.get("design", "") != "without v2" and "use_robust=False" not in
            r.get("variant", "")]
    worst = max((r["bound_ratio"] for r in full), default=math.nan)
    n_out = sum(r["bounded"] is False for r in full)
    design = ("With v2" if rep.config.compensator.use_robust else
              "This configuration has no v2 itself (use_robust=False): with its own design")
    w(f"{design}, {len(full) - n_out} of the {len(full)} other K_b-sweep and ablation runs "
      f"of this report are bounded (largest max abs(w) / linear bound: {fmt(worst, 3)}). "
      "The map over K_b, the actuator's slope range and the filter gain, on this loop and "
      "on tutorial 03's, is `python benchmarks/weak_spot_map.py` (README, \"Reliability\").")
    return "\n".join(L)


def _ablation_text(rep: Reproduction) -> str:
    """One line per reference and variant: what removing or changing a part does."""
    rows = {(r["reference"], r["variant"]): r for r in rep.ablation}
    variants = list(dict.fromkeys(r["variant"] for r in rep.ablation))
    by = {(r["reference"], r["mode"]): r for r in rep.runs}
    out = []
    for ref in REFERENCES:
        why = unmeasurable(by, [ref], rep.config.actuator)
        if why:
            out.append(f"- {ref}: not judged: {why}.")
            continue
        full = rows[ref, variants[0]]["rms_deviation"]
        for v in variants[1:]:
            r = rows[ref, v]
            f = ratio(r["rms_deviation"], full)
            if 0.8 <= f <= 1.25:
                verdict = "no measurable effect (within 25 %)"
            elif f > 1.25:
                verdict = f"the deviation grows {fmt(f, 3)}-fold"
            else:
                verdict = f"the deviation shrinks to {fmt(f, 3)} of the full design's"
            worse = (" — worse than no compensation at all" if r["deviation_ratio_to_pwl"] > 1
                     else "")
            out.append(f"- {ref}, {v}: {verdict} (rms deviation {fmt(r['rms_deviation'], 3)} "
                       f"vs {fmt(full, 3)} rad/s){worse}.")
    return "\n".join(out)
