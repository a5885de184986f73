"""Which sample time, which settings: the study behind ``pwlcomp deploy``.

For each sample time and reference, the compensator with the configuration's
settings as they are (the paper's ``δ``) and with
:func:`pwlcomp.design_for_sampling`, each against the *sampled* linear loop
(the same sample time, delay and quantisation, ideal actuator): the rms
deviation of ``w`` and its ratio to the uncompensated one, the control effort
(max ``|u|``), its chattering (total variation of ``u`` per second) and
whether the run stayed bounded. The designed settings are also run with
quantised measurements and without the network (``use_nn=False``), so that the
network's own contribution at those settings is measured, whatever it shows.
With a torque observer (``pwlcomp deploy --observer-tau``, or
``[sampling.observer]`` in the configuration) the designed settings are run
without the torque sensor as well (:data:`OBSERVED`), and ``deploy.md`` sets
the two sensings side by side.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Executor

import numpy as np

from .. import _validate as _v
from ..compensators.design import design_for_sampling, rule_delta
from ..errors import PwlcompWarning, SimulationError
from ..params.paper import PaperConfig, as_config, sampling_of
from ..params.sampling import ObserverParams, SamplingParams
from ..params.toml import dumps_config
from ..simulation.driver import simulate
from ..simulation.fused.sampled import warm_up_sampled
from ..simulation.grid import _grid
from .measure import metrics, ratio, total_variation, why_not_judged
from .pool import map_jobs

__all__ = [
    "deploy_study",
    "deploy_markdown",
    "deploy_figure",
    "recommended_config",
    "SAMPLE_TIMES",
    "QUANTA",
    "TARGET",
    "SETTINGS",
    "OBSERVED",
    "observer_of",
    "observer_settings",
    "observer_markdown",
    "FILES",
    "drive_of",
]

#: the default sample times (s)
SAMPLE_TIMES = (1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3)
#: measurement quanta of the quantised runs: (w in rad/s, T in N·m)
QUANTA = (1e-3, 1e-3)
#: the ratio a sample time must keep on the sine to count as good enough
TARGET = 0.01
#: the settings compared, in the tables' order
SETTINGS = ("as configured", "designed", "designed, quantised", "designed, without NN")
#: the setting without a torque sensor (run when the study has an observer)
OBSERVED = "designed, observer (no torque sensor)"

#: the files ``pwlcomp deploy`` writes (``recommended.toml`` only when a sample time
#: meets the target): one set, a previous run's that the new one lacks removed
FILES = ("deploy.md", "deploy.json", "deploy.png", "recommended.toml")


def drive_of(config: PaperConfig, delay: int | None = None) -> dict:
    """Everything of the drive but ``Ts``: the configuration's ``[sampling]``, or the defaults.

    Parameters
    ----------
    config : PaperConfig
        Its ``sampling`` (if any) gives the delay, the method and the quanta.
    delay : int, optional
        Samples of computation delay; ``None``: the configuration's (1 without
        ``[sampling]``). One that differs from the configuration's is refused.

    Returns
    -------
    dict
        ``delay``, ``method``, ``w_quantum``, ``T_quantum``.

    Raises
    ------
    ValueError, TypeError
        For a bad ``delay``, or one that conflicts with ``config.sampling.delay``.

    Examples
    --------
    >>> drive_of(PaperConfig())
    {'delay': 1, 'method': 'euler', 'w_quantum': 0.0, 'T_quantum': 0.0}
    """
    s = config.sampling
    if delay is not None:
        delay = _v.integer("delay", delay, minimum=0)
        if s is not None and delay != s.delay:
            raise ValueError(f"delay = {delay} conflicts with the configuration's "
                             f"sampling.delay = {s.delay}; leave delay out (None) to use the "
                             "configuration's, or change it there")
    if s is None:
        return {"delay": 1 if delay is None else delay, "method": "euler", "w_quantum": 0.0,
                "T_quantum": 0.0}
    return {"delay": s.delay, "method": s.method, "w_quantum": s.w_quantum,
            "T_quantum": s.T_quantum}


def _settings(cfg: PaperConfig, Ts: float, drive: dict) -> dict[str, PaperConfig]:
    d = drive
    designed = design_for_sampling(cfg, Ts, d["delay"], method=d["method"],
                                   w_quantum=d["w_quantum"], T_quantum=d["T_quantum"],
                                   observer=False)
    no_nn = dataclasses.replace(designed, compensator=dataclasses.replace(
        designed.compensator, use_nn=False))
    wq, Tq = _quanta(drive)
    return {
        "as configured": dataclasses.replace(cfg, sampling=SamplingParams(
            Ts, d["delay"], d["w_quantum"], d["T_quantum"], d["method"])),
        "designed": designed,
        "designed, quantised": design_for_sampling(cfg, Ts, d["delay"], method=d["method"],
                                                   w_quantum=wq, T_quantum=Tq, observer=False),
        "designed, without NN": no_nn,
    }


def _quanta(drive: dict) -> tuple[float, float]:
    """The quantised setting's quanta: the configuration's where it has them, else QUANTA."""
    return drive["w_quantum"] or QUANTA[0], drive["T_quantum"] or QUANTA[1]


def deploy_study(config: PaperConfig | None = None, sample_times: Sequence[float] = SAMPLE_TIMES,
                 *, delay: int | None = None, duration: float = 20.0,
                 references: Sequence[str] = ("sine", "square"),
                 progress: Callable[[str], None] | None = None,
                 observer: ObserverParams | None = None,
                 executor: Executor | None = None) -> dict:
    """Simulate every sample time, reference and setting of :data:`SETTINGS`.

    With a torque observer (``observer``, or the configuration's
    ``[sampling.observer]``) the designed settings are also run without the
    torque sensor (:data:`OBSERVED`, :func:`observer_settings`), beside the
    measured-``T`` ones.

    Parameters
    ----------
    config : PaperConfig, optional
        The design. Its ``sampling``, if any, gives everything of the drive but
        ``Ts`` (the delay, the method, the measurement quanta: :func:`drive_of`);
        ``Ts`` is each of ``sample_times``.
    sample_times : sequence of float
        Sample times (s); each must divide ``duration``. One given twice runs once.
    delay : int, optional
        Samples of computation delay; by default the configuration's (1 without
        a ``sampling``). One that conflicts with ``config.sampling.delay`` is refused.
    duration : float
        Length of every run (s).
    references : sequence of str
        ``'sine'`` and/or ``'square'``.
    progress : callable, optional
        Called with one line after each sample time and reference (in the
        order they finish).
    observer : ObserverParams, optional
        The torque observer of the :data:`OBSERVED` rows; by default the
        configuration's ``sampling.observer`` (none: no such rows).
    executor : concurrent.futures.Executor, optional
        Where the runs go, one job per sample time and reference
        (:func:`pwlcomp.studies.pool.local_pool`; ``None``: this process). The
        rows are the same, in the same order, either way.

    Returns
    -------
    dict
        ``rows`` (one per sample time, reference and setting: ``Ts``,
        ``reference``, ``settings``, ``delta``, ``rms_deviation``,
        ``rms_deviation_uncompensated``, ``ratio``, ``max_abs_u``, ``tv_u``,
        ``bounded`` (``None``: the linear bound was unknown), ``error``,
        ``not_judged``), ``largest_Ts`` (per setting, the largest sample time
        whose sine ratio is judged and at most :data:`TARGET`, or ``None``),
        ``delta_kept`` (the sample times where the designed ``δ`` is the
        configuration's, larger than the rule's: :func:`design_for_sampling`
        never lowers it), and the run settings (``drive``: :func:`drive_of`; with an
        observer: ``observer``, its ``tau`` and model plant).

    Raises
    ------
    ValueError, TypeError
        For a bad argument, before any run.

    Warns
    -----
    PwlcompWarning
        Once, when rows are not judged (PI alone does not deviate by
        :data:`~pwlcomp.studies.measure.MIN_DEVIATION`: their ratio is ``None``,
        as in ``pwlcomp reproduce`` and ``pwlcomp bench``), and once when the
        configuration's ``δ`` was kept above the rule's.
    """
    cfg = as_config(config)
    duration = _v.real("duration", duration, positive=True)
    drive = drive_of(cfg, delay)
    if isinstance(sample_times, (str, bytes)) or not len(sample_times):
        raise ValueError(f"sample_times must be a non-empty sequence, got {sample_times!r}")
    sample_times = list(dict.fromkeys(_v.real(f"sample_times[{i}]", Ts, positive=True)
                                      for i, Ts in enumerate(sample_times)))  # each once
    if isinstance(references, (str, bytes)) or not len(references):
        raise ValueError(f"references must be a non-empty sequence, got {references!r}")
    for ref in references:
        _v.choice("reference", ref, ("sine", "square"))
    obs = observer_of(cfg, observer)
    for Ts in sample_times:  # every bad Ts, and duration against each, before the first run
        _grid(_settings(cfg, Ts, drive)["designed"], duration, None)
        observer_settings(cfg, Ts, drive, obs)  # (tau against each Ts)
    t0 = time.perf_counter()
    # one job per sample time and reference (its settings share their baselines), the
    # shortest sample time (the longest job) first
    jobs = [(cfg, Ts, ref, drive, obs, duration) for Ts in sample_times for ref in references]

    def done(i, job_rows):
        if progress is not None:
            progress(f"Ts = {jobs[i][1]:g} s, {jobs[i][2]}: ratio " + ", ".join(
                f"{r['settings']} {_pct(r['ratio'])}" for r in job_rows)
                + f" ({time.perf_counter() - t0:.0f} s)")

    if executor is not None:  # load the compiled loop here, once, not in every worker
        warm_up_sampled()
    rows = [r for job_rows in map_jobs(_study_job, jobs, executor=executor, on_result=done)
            for r in job_rows]
    largest = {}
    for name in SETTINGS + ((OBSERVED,) if obs is not None else ()):
        good = [r["Ts"] for r in rows if r["settings"] == name and r["reference"] == "sine"
                and r["bounded"] is not False and r["ratio"] is not None
                and r["ratio"] <= TARGET]
        largest[name] = max(good) if good else None
    kept = _delta_kept(cfg, sample_times, drive)
    _warn(rows, kept, cfg)
    return {"rows": rows, "largest_Ts": largest, "target": TARGET, "delay": drive["delay"],
            "duration": duration, "quanta": list(_quanta(drive)), "sample_times": sample_times,
            "drive": drive, "delta_kept": kept, "config": cfg.to_dict(),
            "seconds": time.perf_counter() - t0,
            **({} if obs is None else {"observer": dataclasses.asdict(obs)})}


def observer_of(config: PaperConfig, observer: ObserverParams | None = None
                ) -> ObserverParams | None:
    """The observer a study runs: ``observer``, else the configuration's, else ``None``.

    Parameters
    ----------
    config : PaperConfig
        The configuration (its ``sampling.observer``, if any).
    observer : ObserverParams, optional
        Given explicitly (``pwlcomp deploy --observer-tau``).

    Returns
    -------
    ObserverParams or None
    """
    if observer is not None:
        return _v.instance("observer", observer, ObserverParams)
    return None if config.sampling is None else config.sampling.observer


def observer_settings(cfg: PaperConfig, Ts: float, drive: dict,
                      observer: ObserverParams | None) -> dict[str, PaperConfig]:
    """``{OBSERVED: the designed settings without a torque sensor}``, empty without an observer.

    Parameters
    ----------
    cfg : PaperConfig
        The continuous design.
    Ts : float
        Sample time (s).
    drive : dict
        The drive but ``Ts`` (:func:`drive_of`: delay, method, quanta).
    observer : ObserverParams or None
        The torque observer.

    Returns
    -------
    dict
    """
    if observer is None:
        return {}
    d = drive
    return {OBSERVED: design_for_sampling(cfg, Ts, d["delay"], method=d["method"],
                                          w_quantum=d["w_quantum"], T_quantum=d["T_quantum"],
                                          observer=observer)}


def observer_markdown(result: dict) -> list[str]:
    """``deploy.md``'s lines for the two sensings side by side (none without an observer).

    Parameters
    ----------
    result : dict
        From :func:`deploy_study`.

    Returns
    -------
    list of str
    """
    obs = result.get("observer")
    if obs is None:
        return []
    rows = {(r["Ts"], r["reference"], r["settings"]): r for r in result["rows"]}
    plant = ("the configuration's plant" if obs["plant"] is None else
             f"M̂ = {obs['plant']['M']:g}, B̂ = {obs['plant']['B']:g}")
    L = ["", f"## Measured T against the torque observer (τ = {1e3 * obs['tau']:g} ms)\n",
         "The designed settings with a torque sensor (*measured T*) and without one: the "
         f"observer estimates T from the measured speed ({plant}; README, \"Without a torque "
         "sensor\"), and `design_for_sampling` lowers the inner-loop gain for its lag.\n",
         "| Ts (s) | reference | δ, measured T | ratio, measured T | δ, observer | "
         "ratio, observer | bounded |", "|---|---|---|---|---|---|---|"]
    for (Ts, ref, name), r in rows.items():
        if name != "designed":
            continue
        o = rows[Ts, ref, OBSERVED]
        b = "yes" if r["bounded"] and o["bounded"] else "**no**"
        L.append(f"| {Ts:g} | {ref} | {r['delta']:.3g} | {_pct(r['ratio'])} | "
                 f"{o['delta']:.3g} | {_pct(o['ratio'])} | {b} |")
    return L


def _delta_kept(cfg, sample_times, drive) -> list[dict]:
    """Where the designed δ is the configuration's because the rule's is smaller."""
    if drive["method"] != "euler":
        return []
    d0 = cfg.compensator.delta
    out = []
    for Ts in sample_times:
        rule = rule_delta(cfg, Ts, drive["delay"], observer=False)
        if rule < d0:
            out.append({"Ts": Ts, "delta": d0, "rule_delta": rule})
    return out


def _designed_for(cfg) -> float | None:
    """The sample time ``cfg`` was made by :func:`design_for_sampling` for, or ``None``.

    The rule is idempotent (its own output designed again at the same sample
    time is unchanged), so a configuration whose ``δ`` is the rule's at its own
    ``[sampling]`` is one it made (``recommended.toml``, say).
    """
    s = cfg.sampling
    if s is None or s.method != "euler":
        return None
    try:
        rule = rule_delta(cfg, s.Ts, s.delay)
    except ValueError:  # no positive slope: nothing was designed
        return None
    return s.Ts if math.isclose(rule, cfg.compensator.delta, rel_tol=1e-9) else None


def _warn(rows, kept, cfg) -> None:
    """The two things said once: rows not judged, and a designed δ kept above the rule's."""
    out = [r for r in rows if r["not_judged"]]
    if out:
        worst = max(out, key=lambda r: r["rms_deviation_uncompensated"])
        warnings.warn(f"{len(out)} of {len(rows)} rows are not judged (ratio null in "
                      f"deploy.json, no sample time recommended from them): "
                      f"{worst['not_judged']}", PwlcompWarning, stacklevel=3)
    made_for = _designed_for(cfg)
    if kept and made_for is not None:
        ts = ", ".join(f"{k['Ts']:g}" for k in kept)
        rules = ", ".join(f"{k['rule_delta']:.3g}" for k in kept)
        warnings.warn(f"the configuration was designed for Ts = {made_for:g} s (its delta = "
                      f"{kept[0]['delta']:.3g} is design_for_sampling's there), and the "
                      f"designed settings keep that delta at Ts = {ts} s, where the rule gives "
                      f"{rules}: design_for_sampling never lowers delta below the "
                      "configuration's; deploy the continuous design (its own delta, no "
                      "[sampling]) to let it fall", PwlcompWarning, stacklevel=3)


def _study_job(job) -> list[dict]:
    """The rows of one sample time and reference, every setting (a top-level function,
    for process pools)."""
    cfg, Ts, ref, drive, obs, duration = job
    settings = _settings(cfg, Ts, drive) | observer_settings(cfg, Ts, drive, obs)
    cache: dict = {}
    return [_row(c, name, ref, duration, cache) for name, c in settings.items()]


def _row(cfg, name, ref, duration, cache):
    """One setting's runs: its linear and uncompensated baselines (shared) and nn (their
    outputs only: a 0.1 ms run's states are 100 MB, and no row reads them)."""
    s = sampling_of(cfg)
    key = (s, cfg.plant, cfg.pi, cfg.actuator, ref)
    if key not in cache:  # the baselines do not depend on the compensator
        cache[key] = (simulate(cfg, "linear", ref, duration, on_unbounded="ignore",
                               states=False),
                      simulate(cfg, "pwl", ref, duration, on_unbounded="ignore", states=False))
    lin, pwl = cache[key]
    base = metrics(pwl, lin)["rms_deviation"]
    why = why_not_judged(base, cfg.actuator, baseline="the sampled linear loop")
    row = {"Ts": s.Ts, "reference": ref, "settings": name, "delta": cfg.compensator.delta,
           "rms_deviation_uncompensated": base}
    try:
        nn = simulate(cfg, "nn", ref, duration, on_unbounded="ignore", states=False)
    except SimulationError as exc:
        return row | {"rms_deviation": math.nan, "ratio": math.nan, "max_abs_u": math.nan,
                      "tv_u": math.nan, "bounded": False, "error": str(exc),
                      "not_judged": why}
    u = np.asarray(nn.outputs["u"], dtype=float)
    dev = metrics(nn, lin)["rms_deviation"]
    return row | {"rms_deviation": dev, "ratio": None if why else ratio(dev, base),
                  "max_abs_u": float(np.max(np.abs(u))), "tv_u": total_variation(u, duration),
                  "bounded": None if nn.bounded is None else bool(nn.bounded), "error": None,
                  "not_judged": why}


def _pct(x, target: float = TARGET) -> str:
    """``x`` in per cent (3 digits), with more where needed to show which side of
    ``target`` it is on (1.0002 % is not printed "1 %" beside a verdict that it misses
    1 %, nor 0.99996 % "1 %")."""
    if x is None or not math.isfinite(x):
        return "n/a"
    for digits in range(3, 10):
        text = f"{100 * x:.{digits}g}"
        shown = float(text) / 100
        if (shown <= target) == (x <= target) and (shown != target or x == target):
            break
    return f"{text} %"


def recommended_config(result: dict, config: PaperConfig | None = None) -> PaperConfig | None:
    """The designed configuration at the largest sample time that meets :data:`TARGET`.

    Parameters
    ----------
    result : dict
        From :func:`deploy_study`.
    config : PaperConfig, optional
        The configuration the study ran on.

    Returns
    -------
    PaperConfig or None
        ``None`` when no sample time of the study met the target. Its sampling
        is the study's drive (:func:`drive_of`: delay, method, quanta) at that
        sample time.
    """
    Ts = result["largest_Ts"]["designed"]
    if Ts is None:
        return None
    d = result.get("drive", {"delay": result["delay"], "method": "euler", "w_quantum": 0.0,
                             "T_quantum": 0.0})
    return design_for_sampling(as_config(config), Ts, d["delay"], method=d["method"],
                               w_quantum=d["w_quantum"], T_quantum=d["T_quantum"],
                               observer=False)


def deploy_markdown(result: dict, config: PaperConfig | None = None) -> str:
    """``deploy.md``: the tables per reference, the largest sample times, the network's share.

    Parameters
    ----------
    result : dict
        From :func:`deploy_study`.
    config : PaperConfig, optional
        The configuration the study ran on (for the recommended TOML).

    Returns
    -------
    str
    """
    drive = result.get("drive", {"method": "euler", "w_quantum": 0.0, "T_quantum": 0.0})
    wq, Tq = result.get("quanta", QUANTA)
    measured = ("exact measurements" if not (drive["w_quantum"] or drive["T_quantum"]) else
                f"measurements in steps of {drive['w_quantum']:g} rad/s and "
                f"{drive['T_quantum']:g} N·m")
    L = ["# pwlcomp deploy: the compensator on a digital drive\n",
         f"Sampled loop (zero-order hold, {result['delay']} sample(s) of computation delay, "
         f"method {drive['method']}, {measured}, {result['duration']:g} s runs). "
         "Deviation = rms of w - w_linear at the samples, "
         "against the *sampled* linear loop (same sample time, delay and quantisation, ideal "
         "actuator); ratio = deviation / that of PI alone. *Designed* = "
         "`pwlcomp.design_for_sampling` (δ chosen from Ts, README \"On a digital drive\"); "
         f"*quantised* = measurements in steps of {wq:g} rad/s and {Tq:g} N·m. "
         "TV(u) = total variation of u per second (chattering).\n"]
    out = [r for r in result["rows"] if r.get("not_judged")]
    if out:
        L.append(f"**Not judged** ({len(out)} of {len(result['rows'])} rows, ratio "
                 f"\"not judged\"): {out[0]['not_judged']}.\n")
    for k in result.get("delta_kept", []):
        L.append(f"At Ts = {k['Ts']:g} s the designed δ is the configuration's "
                 f"{k['delta']:.3g}, not the rule's {k['rule_delta']:.3g}: "
                 "`design_for_sampling` never lowers δ below the configuration's.\n")
    for ref in dict.fromkeys(r["reference"] for r in result["rows"]):
        L += [f"## {ref} reference\n",
              "| Ts (s) | settings | δ | rms dev. (rad/s) | ratio | max abs(u) | TV(u) (1/s) "
              "| bounded |", "|---|---|---|---|---|---|---|---|"]
        for r in result["rows"]:
            if r["reference"] != ref:
                continue
            b = ("not checked" if r["bounded"] is None and r["error"] is None
                 else "yes" if r["bounded"] else "**no**" if r["error"] is None else "**failed**")
            pct = "not judged" if r.get("not_judged") else _pct(r["ratio"])
            L.append(f"| {r['Ts']:g} | {r['settings']} | {r['delta']:.3g} | "
                     f"{r['rms_deviation']:.3g} | {pct} | {r['max_abs_u']:.3g} | "
                     f"{r['tv_u']:.3g} | {b} |")
        L.append("")
    L.append(f"## Largest sample time with ratio <= {_pct(result['target'])} (sine)\n")
    for name, Ts in result["largest_Ts"].items():
        L.append(f"- {name}: " + ("none of the sample times" if Ts is None else f"{Ts:g} s"))
    L += ["", "## What the network adds at the designed settings\n"]
    rows = {(r["Ts"], r["reference"], r["settings"]): r for r in result["rows"]}
    for (Ts, ref, name), r in rows.items():
        if name != "designed":
            continue
        off = rows[Ts, ref, "designed, without NN"]
        L.append(f"- Ts = {Ts:g} s, {ref}: ratio {_pct(r['ratio'])} with the network, "
                 f"{_pct(off['ratio'])} without it")
    L += observer_markdown(result)
    rec = recommended_config(result, config)
    L.append("")
    if rec is not None:
        L += ["## The recommended configuration\n",
              f"The designed settings at Ts = {sampling_of(rec).Ts:g} s "
              "(`recommended.toml`, beside this file). Export its controller as C with "
              "`pwlcomp export-c --config recommended.toml --out controller/`.\n",
              "```toml", dumps_config(rec).rstrip(), "```", ""]
    return "\n".join(L)


def deploy_figure(result: dict):
    """Ratio to PI alone against the sample time, log-log, per reference and setting.

    Parameters
    ----------
    result : dict
        From :func:`deploy_study`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure  # noqa: PLC0415 - only when drawing
    from matplotlib.ticker import LogLocator, NullLocator  # noqa: PLC0415

    refs = list(dict.fromkeys(r["reference"] for r in result["rows"]))
    ts_ms = sorted({r["Ts"] * 1e3 for r in result["rows"]})
    # fixed margins, not layout="constrained": its pass measures every tick label before
    # the drawing (0.35 of deploy's 0.55 s figure here), for margins these labels fix
    fig = Figure(figsize=(10.0, 4.6))
    fig.subplots_adjust(left=0.075, right=0.99, bottom=0.11, top=0.87, wspace=0.04)
    axes = fig.subplots(1, len(refs), squeeze=False, sharey=True)[0]
    styles = {"as configured": dict(color="tab:red", marker="o"),
              "designed": dict(color="tab:green", marker="s"),
              "designed, quantised": dict(color="tab:blue", marker="^", ls="--"),
              "designed, without NN": dict(color="0.4", marker="x", ls=":"),
              OBSERVED: dict(color="tab:purple", marker="D", ls="-.")}
    for ax, ref in zip(axes, refs, strict=True):
        ax.set_xscale("log")
        ax.set_yscale("log")
        for name, st in styles.items():
            rows = [r for r in result["rows"] if r["reference"] == ref and r["settings"] == name
                    and r["ratio"] is not None and math.isfinite(r["ratio"]) and r["ratio"] > 0]
            if not rows:  # a setting not run (no observer), or nothing judged: no legend entry
                continue
            ax.plot([r["Ts"] * 1e3 for r in rows], [100 * r["ratio"] for r in rows],
                    label=name, **st)
        ax.axhline(100 * result["target"], color="black", lw=0.7, ls=":")
        ax.set_title(f"{ref} reference, delay {result['delay']}", fontsize=10)
        ax.set_xlabel("sample time Ts (ms)")
        # the x ticks are the sample times run, labelled as numbers (log-axis minor labels
        # read "2 x 10^0" over a short range); y: minor ticks at 2 and 5 only (less than
        # half the drawing time of all eight)
        ax.set_xticks(ts_ms, [f"{v:g}" for v in ts_ms])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
        ax.grid(True, which="major", alpha=0.3)
    axes[0].set_ylabel("rms deviation / PI alone's (%)")
    if axes[0].get_legend_handles_labels()[0]:  # (nothing judged: nothing drawn)
        axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle("The NN compensator on a digital drive: the paper's settings vs "
                 "design_for_sampling (dotted: the 1 % target)")
    return fig
