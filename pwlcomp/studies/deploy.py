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
from collections.abc import Callable, Sequence

import numpy as np

from .. import _validate as _v
from ..compensators.design import design_for_sampling
from ..errors import SimulationError
from ..params.paper import PaperConfig, as_config, sampling_of
from ..params.sampling import ObserverParams, SamplingParams
from ..params.toml import dumps_config
from ..simulation.driver import simulate
from ..simulation.grid import _grid
from .measure import metrics, ratio, total_variation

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


def _settings(cfg: PaperConfig, Ts: float, delay: int) -> dict[str, PaperConfig]:
    designed = design_for_sampling(cfg, Ts, delay, observer=False)
    no_nn = dataclasses.replace(designed, compensator=dataclasses.replace(
        designed.compensator, use_nn=False))
    return {
        "as configured": dataclasses.replace(cfg, sampling=SamplingParams(Ts, delay)),
        "designed": designed,
        "designed, quantised": design_for_sampling(cfg, Ts, delay, w_quantum=QUANTA[0],
                                                   T_quantum=QUANTA[1], observer=False),
        "designed, without NN": no_nn,
    }


def deploy_study(config: PaperConfig | None = None, sample_times: Sequence[float] = SAMPLE_TIMES,
                 *, delay: int = 1, duration: float = 20.0,
                 references: Sequence[str] = ("sine", "square"),
                 progress: Callable[[str], None] | None = None,
                 observer: ObserverParams | None = None) -> dict:
    """Simulate every sample time, reference and setting of :data:`SETTINGS`.

    With a torque observer (``observer``, or the configuration's
    ``[sampling.observer]``) the designed settings are also run without the
    torque sensor (:data:`OBSERVED`, :func:`observer_settings`), beside the
    measured-``T`` ones.

    Parameters
    ----------
    config : PaperConfig, optional
        The continuous design (its ``sampling``, if any, is replaced).
    sample_times : sequence of float
        Sample times (s); each must divide ``duration``. One given twice runs once.
    delay : int
        Samples of computation delay.
    duration : float
        Length of every run (s).
    references : sequence of str
        ``'sine'`` and/or ``'square'``.
    progress : callable, optional
        Called with one line after each sample time and reference.
    observer : ObserverParams, optional
        The torque observer of the :data:`OBSERVED` rows; by default the
        configuration's ``sampling.observer`` (none: no such rows).

    Returns
    -------
    dict
        ``rows`` (one per sample time, reference and setting: ``Ts``,
        ``reference``, ``settings``, ``delta``, ``rms_deviation``,
        ``rms_deviation_uncompensated``, ``ratio``, ``max_abs_u``, ``tv_u``,
        ``bounded``, ``error``), ``largest_Ts`` (per setting, the largest
        sample time whose sine ratio is at most :data:`TARGET`, or ``None``),
        and the run settings (with an observer: ``observer``, its ``tau`` and
        model plant).

    Raises
    ------
    ValueError, TypeError
        For a bad argument, before any run.
    """
    cfg = as_config(config)
    duration = _v.real("duration", duration, positive=True)
    delay = _v.integer("delay", delay, minimum=0)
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
        _grid(_settings(cfg, Ts, delay)["designed"], duration, None)
        observer_settings(cfg, Ts, delay, obs)  # (tau against each Ts)
    t0 = time.perf_counter()
    rows: list[dict] = []
    cache: dict = {}
    for Ts in sample_times:
        settings = _settings(cfg, Ts, delay) | observer_settings(cfg, Ts, delay, obs)
        for ref in references:
            for name, c in settings.items():
                rows.append(_row(c, name, ref, duration, cache))
            if progress is not None:
                done = [r for r in rows if r["Ts"] == Ts and r["reference"] == ref]
                progress(f"Ts = {Ts:g} s, {ref}: ratio " + ", ".join(
                    f"{r['settings']} {_pct(r['ratio'])}" for r in done)
                    + f" ({time.perf_counter() - t0:.0f} s)")
    largest = {}
    for name in SETTINGS + ((OBSERVED,) if obs is not None else ()):
        good = [r["Ts"] for r in rows if r["settings"] == name and r["reference"] == "sine"
                and r["bounded"] and r["ratio"] <= TARGET]
        largest[name] = max(good) if good else None
    return {"rows": rows, "largest_Ts": largest, "target": TARGET, "delay": delay,
            "duration": duration, "quanta": list(QUANTA), "sample_times": sample_times,
            "config": cfg.to_dict(), "seconds": time.perf_counter() - t0,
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


def observer_settings(cfg: PaperConfig, Ts: float, delay: int,
                      observer: ObserverParams | None) -> dict[str, PaperConfig]:
    """``{OBSERVED: the designed settings without a torque sensor}``, empty without an observer.

    Parameters
    ----------
    cfg : PaperConfig
        The continuous design.
    Ts : float
        Sample time (s).
    delay : int
        Samples of computation delay.
    observer : ObserverParams or None
        The torque observer.

    Returns
    -------
    dict
    """
    if observer is None:
        return {}
    return {OBSERVED: design_for_sampling(cfg, Ts, delay, observer=observer)}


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


def _row(cfg, name, ref, duration, cache):
    """One setting's runs: its linear and uncompensated baselines (shared) and nn."""
    s = sampling_of(cfg)
    key = (s, cfg.plant, cfg.pi, cfg.actuator, ref)
    if key not in cache:  # the baselines do not depend on the compensator
        cache[key] = (simulate(cfg, "linear", ref, duration),
                      simulate(cfg, "pwl", ref, duration, on_unbounded="ignore"))
    lin, pwl = cache[key]
    row = {"Ts": s.Ts, "reference": ref, "settings": name, "delta": cfg.compensator.delta,
           "rms_deviation_uncompensated": metrics(pwl, lin)["rms_deviation"]}
    try:
        nn = simulate(cfg, "nn", ref, duration, on_unbounded="ignore")
    except SimulationError as exc:
        return row | {"rms_deviation": math.nan, "ratio": math.nan, "max_abs_u": math.nan,
                      "tv_u": math.nan, "bounded": False, "error": str(exc)}
    u = np.asarray(nn.outputs["u"], dtype=float)
    dev = metrics(nn, lin)["rms_deviation"]
    return row | {"rms_deviation": dev, "ratio": ratio(dev, row["rms_deviation_uncompensated"]),
                  "max_abs_u": float(np.max(np.abs(u))), "tv_u": total_variation(u, duration),
                  "bounded": bool(nn.bounded), "error": None}


def _pct(x) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{100 * x:.3g} %"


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
        ``None`` when no sample time of the study met the target.
    """
    Ts = result["largest_Ts"]["designed"]
    if Ts is None:
        return None
    return design_for_sampling(as_config(config), Ts, result["delay"], observer=False)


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
    L = ["# pwlcomp deploy: the compensator on a digital drive\n",
         f"Sampled loop (zero-order hold, {result['delay']} sample(s) of computation delay, "
         f"{result['duration']:g} s runs). Deviation = rms of w - w_linear at the samples, "
         "against the *sampled* linear loop (same sample time, delay and quantisation, ideal "
         "actuator); ratio = deviation / that of PI alone. *Designed* = "
         "`pwlcomp.design_for_sampling` (δ chosen from Ts, README \"On a digital drive\"); "
         f"*quantised* = measurements in steps of {QUANTA[0]:g} rad/s and {QUANTA[1]:g} N·m. "
         "TV(u) = total variation of u per second (chattering).\n"]
    for ref in dict.fromkeys(r["reference"] for r in result["rows"]):
        L += [f"## {ref} reference\n",
              "| Ts (s) | settings | δ | rms dev. (rad/s) | ratio | max abs(u) | TV(u) (1/s) "
              "| bounded |", "|---|---|---|---|---|---|---|---|"]
        for r in result["rows"]:
            if r["reference"] != ref:
                continue
            b = "yes" if r["bounded"] else ("**no**" if r["error"] is None else "**failed**")
            L.append(f"| {r['Ts']:g} | {r['settings']} | {r['delta']:.3g} | "
                     f"{r['rms_deviation']:.3g} | {_pct(r['ratio'])} | {r['max_abs_u']:.3g} | "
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

    refs = list(dict.fromkeys(r["reference"] for r in result["rows"]))
    fig = Figure(figsize=(10.0, 4.6), layout="constrained")
    axes = fig.subplots(1, len(refs), squeeze=False, sharey=True)[0]
    styles = {"as configured": dict(color="tab:red", marker="o"),
              "designed": dict(color="tab:green", marker="s"),
              "designed, quantised": dict(color="tab:blue", marker="^", ls="--"),
              "designed, without NN": dict(color="0.4", marker="x", ls=":"),
              OBSERVED: dict(color="tab:purple", marker="D", ls="-.")}
    for ax, ref in zip(axes, refs, strict=True):
        for name, st in styles.items():
            rows = [r for r in result["rows"] if r["reference"] == ref and r["settings"] == name
                    and math.isfinite(r["ratio"]) and r["ratio"] > 0]
            ax.loglog([r["Ts"] * 1e3 for r in rows], [100 * r["ratio"] for r in rows],
                      label=name, **st)
        ax.axhline(100 * result["target"], color="black", lw=0.7, ls=":")
        ax.set_title(f"{ref} reference, delay {result['delay']}", fontsize=10)
        ax.set_xlabel("sample time Ts (ms)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("rms deviation / PI alone's (%)")
    axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle("The NN compensator on a digital drive: the paper's settings vs "
                 "design_for_sampling (dotted: the 1 % target)")
    return fig
