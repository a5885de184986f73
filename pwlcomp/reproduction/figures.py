"""The reproduction's figures: Figs. 6-8 of the paper, the faults, beyond the paper.

Each function returns a ``matplotlib.figure.Figure`` on the Agg canvas (pyplot
is never touched); :func:`pwlcomp.reproduction.write_reproduction` renders and
writes them.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..signals.references import make_reference
from ..studies.plots import MODE_LABEL, MODE_STYLE, REFERENCE_TEXT, UNITS, new_figure, output
from .settings import REFERENCES

__all__ = ["comparison_figure", "fault_figure", "beyond_figure"]


def comparison_figure(responses: dict, reference: str, modes, signal: str, title: str) -> Figure:
    """Two panels: ``signal`` of several modes (and the reference), and their
    deviation from the linear loop.

    Parameters
    ----------
    responses : dict
        ``(reference, mode) -> TimeResponseData``; must hold mode ``"linear"``.
    reference : str
        Which reference's runs to draw.
    modes : sequence of str
        The modes to draw, in legend order.
    signal : {'w', 'T'}
        The output to draw.
    title : str
        Figure title (the reference is appended in parentheses).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax, axd) = new_figure(2)
    base = responses[reference, "linear"]
    t = np.asarray(base.time)
    unit = UNITS[signal]
    if signal == "w":
        ax.plot(t, output(base, "w_d"), color="black", lw=1.0, ls=":",
                label="reference w_d")
    for mode in modes:
        r = responses[reference, mode]
        ax.plot(t, output(r, signal), label=MODE_LABEL[mode], **MODE_STYLE[mode])
        if mode != "linear":
            axd.plot(t, output(r, signal) - output(base, signal), **MODE_STYLE[mode])
    name = "velocity w" if signal == "w" else "actuator output T"
    ax.set_ylabel(f"{name} ({unit})")
    axd.axhline(0.0, color="black", lw=0.6)
    axd.set_ylabel(f"{signal} − {signal}_linear ({unit})")
    axd.set_title("deviation from the linear loop (same colours)", fontsize=9)
    if "linear" in modes and "nn" in modes:
        gap = np.max(np.abs(output(responses[reference, "nn"], signal) - output(base, signal)))
        span = np.ptp(output(base, signal))
        if span > 0 and gap < 0.01 * span:
            ax.text(0.01, 0.03, "the NN-compensated curve lies on the linear one "
                    "(their difference is in the lower panel)", transform=ax.transAxes,
                    fontsize=7.5, color="0.3", va="bottom")
    breaks = make_reference(reference).breaks(float(t[-1]))
    if signal == "T" and breaks and "linear" in modes:
        axd.text(0.01, 0.02, "spikes at the reference jumps: the linear loop's T jumps with "
                 "w_d at once,\nthe compensated T follows a state (one 0.01 s sample each)",
                 transform=axd.transAxes, fontsize=7.5, color="0.3", va="bottom")
    fig.legend(loc="outside lower center", ncols=len(modes) + (signal == "w"), fontsize=8.5,
               frameon=False)
    fig.suptitle(f"{title} ({REFERENCE_TEXT.get(reference, reference + ' reference')})")
    return fig


def fault_figure(rep) -> Figure:
    """One panel per fault and reference: ``|w - w_linear|`` under the fault, PI
    alone against PI + NN, on a log scale (the two differ by orders of magnitude).

    Parameters
    ----------
    rep : Reproduction
        With its fault runs (``rep.faults``, ``rep.fault_responses``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(dict.fromkeys(r["fault"] for r in rep.faults))
    fig = Figure(figsize=(10.0, 2.5 * len(names) + 1.2), layout="constrained")
    axes = fig.subplots(len(names), len(REFERENCES), squeeze=False, sharex=True)
    rows = {(r["fault"], r["reference"]): r for r in rep.faults}
    floor = 1e-6
    for i, name in enumerate(names):
        for j, ref in enumerate(REFERENCES):
            ax = axes[i, j]
            resp = {m: rep.fault_responses[name, ref, m] for m in ("linear", "pwl", "nn")}
            t = np.asarray(resp["linear"].time, dtype=float)
            lin = output(resp["linear"], "w")
            effect = np.abs(lin - output(rep.responses[ref, "linear"], "w"))
            ax.semilogy(t, np.maximum(effect, floor), color="0.55", lw=0.9, ls=":",
                        label="the fault's effect on the linear loop |w_lin,fault − w_lin|")
            for m in ("pwl", "nn"):
                ax.semilogy(t, np.maximum(np.abs(output(resp[m], "w") - lin), floor),
                            label=f"{MODE_LABEL[m]}: |w − w_lin,fault|", **MODE_STYLE[m])
            r = rows[name, ref]
            if r["t_fault"] > 0:
                ax.axvline(r["t_fault"], color="black", lw=0.7, ls="--")
            verdict = {True: "bounded", False: "NOT bounded", None: "not checked"}[r["bounded_nn"]]
            removes = ("recovery not judged (PI alone does not deviate measurably)"
                       if r["recovery"] is None else
                       f"NN removes {100 * r['recovery']:.1f} % of PI-alone's deviation")
            ax.set_title(f"{name}, {ref}: {removes}, {verdict}", fontsize=8)
            if not np.any(effect > floor):
                ax.text(0.01, 0.03, "the ideal actuator does not wear: the linear loop is "
                        "unchanged", transform=ax.transAxes, fontsize=7, color="0.35")
            ax.set_ylim(floor, None)
            ax.grid(True, which="both", alpha=0.25)
            if j == 0:
                ax.set_ylabel("|Δw| (rad/s)")
        axes[-1, 0].set_xlabel("time t (s)")
        axes[-1, -1].set_xlabel("time t (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=8, frameon=False)
    fig.suptitle("Faults: deviation of w from the ideal-actuator loop under the same fault "
                 "(dashed line: fault starts)", fontsize=10)
    return fig


def beyond_figure(result: dict, reference: str = "sine"):
    """Deviation of ``w`` from the linear loop, one panel per actuator kind.

    Parameters
    ----------
    result : dict
        From :func:`pwlcomp.reproduction.beyond.study`.
    reference : str
        Which reference's cases to draw.

    Returns
    -------
    matplotlib.figure.Figure
    """
    idx = [i for i, row in enumerate(result["rows"]) if row["reference"] == reference]
    fig = Figure(figsize=(9.0, 2.3 * len(idx) + 0.8), layout="constrained")
    axes = fig.subplots(len(idx), 1, sharex=True, squeeze=False)[:, 0]
    styles = {"pwl": dict(color="tab:red", lw=1.1, label="PI only"),
              "inverse": dict(color="tab:purple", lw=1.0, ls=":", label="fixed inverse"),
              "nn": dict(color="tab:green", lw=1.2, ls="--", label="PI + NN compensator")}
    for ax, i in zip(axes, idx, strict=True):
        row = result["rows"][i]
        base = result["responses"][i, "linear"]
        t = np.asarray(base.time)
        for mode, st in styles.items():
            dw = np.asarray(result["responses"][i, mode].outputs["w"]) - np.asarray(
                base.outputs["w"])
            ax.plot(t, dw, **st)
        ax.axhline(0.0, color="black", lw=0.6)
        ax.set_ylabel("w − w_linear\n(rad/s)")
        title = (f"{row['actuator']}: rms deviation PI only "
                 f"{row['rms_deviation']['pwl']:.3g}, with NN "
                 f"{row['rms_deviation']['nn']:.3g} rad/s")
        if "limits" in row:  # nothing can exceed the limits: say what anti-windup buys
            no_aw = row["max_abs_u_no_anti_windup"]
            no_aw = "stopped as divergent" if no_aw is None else f"max |u| = {no_aw:.3g}"
            title += (f"\nno compensator exceeds the limits; anti-windup keeps "
                      f"max |u| = {row['max_abs_u_nn']:.3g} (without: {no_aw})")
        ax.set_title(title, fontsize=9.5)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t (s)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=3, frameon=False,
               fontsize=8.5)
    fig.suptitle(f"Beyond the paper: other actuator nonlinearities, {reference} reference")
    return fig
