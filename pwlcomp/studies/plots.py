"""Figures of single runs and of the linear analysis (``pwlcomp simulate --plot``,
``pwlcomp analyze --plot``), and the colours and labels every pwlcomp figure shares.

Figures are ``matplotlib.figure.Figure`` objects on the Agg canvas: nothing here
touches pyplot's global state, and matplotlib is imported only when a figure is
drawn.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..params.paper import as_config

__all__ = [
    "run_figure",
    "analysis_figure",
    "adaptation_figure",
    "MODE_LABEL",
    "MODE_STYLE",
    "UNITS",
    "REFERENCE_TEXT",
    "new_figure",
    "output",
]

#: units of each loop signal
UNITS = {"w": "rad/s", "w_d": "rad/s", "e": "rad/s", "T": "N·m", "T_des": "N·m",
          "u": "N·m"}
#: legend label of each mode
MODE_LABEL = {
    "linear": "linear (no nonlinearity)",
    "pwl": "PWL actuator, PI only",
    "inverse": "PWL actuator + fixed inverse",
    "nn": "PWL actuator + NN compensator",
}
#: line style of each mode
MODE_STYLE = {
    "linear": dict(color="tab:blue", lw=1.6),
    "pwl": dict(color="tab:red", lw=1.3),
    "inverse": dict(color="tab:purple", lw=1.3),
    "nn": dict(color="tab:green", lw=1.3, ls="--"),
}
#: how a figure title names each reference
REFERENCE_TEXT = {"sine": "sine reference w_d = sin t",
             "square": "square reference w_d = ±1, period 10 s"}




def output(resp, name) -> np.ndarray:
    """``resp.outputs[name]`` as a float array.

    Parameters
    ----------
    resp : control.TimeResponseData
        A run (from :func:`pwlcomp.simulate`).
    name : str
        An output signal's name (``"w"``, ``"T"``, ...).

    Returns
    -------
    numpy.ndarray
        The signal on the run's time grid.
    """
    return np.asarray(resp.outputs[name], dtype=float)


def new_figure(nrows, height=6.2):
    """A figure of ``nrows`` stacked panels sharing the time axis.

    Parameters
    ----------
    nrows : int
        Number of panels.
    height : float
        Figure height in inches (the width is 9 inches).

    Returns
    -------
    (matplotlib.figure.Figure, numpy.ndarray of Axes)
        The figure (constrained layout, not attached to pyplot) and its
        panels, top to bottom, with a grid and the last one's time label.
    """
    from matplotlib.figure import Figure  # noqa: PLC0415 - only when drawing

    fig = Figure(figsize=(9.0, height), layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t (s)")
    return fig, axes


def run_figure(resp, baseline=None, title: str | None = None):
    """One run: velocity and reference, tracking error, actuator output.

    Parameters
    ----------
    resp : TimeResponseData
        From :func:`pwlcomp.simulate`.
    baseline : TimeResponseData, optional
        The linear loop on the same grid; drawn thin for comparison.
    title : str, optional
        Figure title (default: mode and reference).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax, axe, axT) = new_figure(3, height=7.5)
    t = np.asarray(resp.time)
    mode = getattr(resp, "mode", "?")
    ref = getattr(resp, "reference", "?")
    ax.plot(t, output(resp, "w_d"), color="black", lw=1.0, ls=":", label="reference w_d")
    if baseline is not None and mode != "linear":
        ax.plot(t, output(baseline, "w"), label=MODE_LABEL["linear"], **MODE_STYLE["linear"])
        axT.plot(t, output(baseline, "T"), label=MODE_LABEL["linear"], **MODE_STYLE["linear"])
    style = MODE_STYLE.get(mode, {"color": "tab:green"})
    label = MODE_LABEL.get(mode, mode)
    ax.plot(t, output(resp, "w"), label=label, **style)
    axe.plot(t, output(resp, "e"), label=label, **style)
    axT.plot(t, output(resp, "T"), label=f"T: {label}", **style)
    axT.plot(t, output(resp, "T_des"), color="gray", lw=0.8, label="T_des (PI output)")
    ax.set_ylabel("velocity w (rad/s)")
    axe.set_ylabel("error e = w_d − w (rad/s)")
    axT.set_ylabel("actuator output T (N·m)")
    for a in (ax, axe, axT):
        a.legend(loc="best", fontsize=8, framealpha=0.85)
    fig.suptitle(title or f"pwlcomp simulate: mode {mode} "
                 f"({REFERENCE_TEXT.get(ref, str(ref) + ' reference')})")
    return fig


def analysis_figure(config=None):
    """Bode plot of the loop gain and closed-loop step response, one line per segment.

    Drawn with ``control.bode_plot`` and ``control.step_response`` on the
    linearised PI-only loops of :func:`pwlcomp.analysis.linear.segment_loops`.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (the paper's by default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control as ct  # noqa: PLC0415

    from ..analysis.linear import analyzed_slopes, segment_loops  # noqa: PLC0415

    cfg = as_config(config)
    from matplotlib.figure import Figure  # noqa: PLC0415 - only when drawing

    fig = Figure(figsize=(9.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, squeeze=False)
    slopes = analyzed_slopes(cfg)  # equal slopes drawn once; too many refused
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
    for i, m in enumerate(slopes):
        ol, cl = segment_loops(cfg, m)
        color = colors[i % len(colors)]
        gm, pm, _, _, wgc, _ = ct.stability_margins(ol)
        ct.bode_plot(ol, omega_limits=(1e-2, 1e4), ax=axes[:2], color=color,
                     label=f"m = {m:g}: crossover {wgc:.3g} rad/s, PM {pm:.0f}°", title=False)
        sr = ct.step_response(cl[0, 0], T=np.linspace(0.0, 12.0, 1201))
        axes[2, 0].plot(sr.time, np.asarray(sr.outputs).ravel(), color=color,
                        label=f"m = {m:g}")
    axes[0, 0].set_ylabel("|L(jω)| (rad/s per rad/s)")
    axes[1, 0].set_ylabel("phase of L(jω) (deg)")
    axes[1, 0].text(0.01, 0.92, "the phase is the same for every m: m only scales |L|",
                    transform=axes[1, 0].transAxes, fontsize=8, color="0.3", va="top")
    axes[1, 0].set_xlabel("frequency ω (rad/s)")
    axes[0, 0].set_title("loop gain L = m·C(s)·P(s) of the PI-only loop, per actuator segment",
                         fontsize=9)
    axes[2, 0].axhline(1.0, color="black", lw=0.6, ls=":")
    axes[2, 0].set_xlabel("time t (s)")
    axes[2, 0].set_ylabel("w (rad/s) for a unit step of w_d")
    axes[2, 0].set_title("closed-loop step response w_d → w", fontsize=9)
    axes[2, 0].grid(True, alpha=0.3)
    for ax in (axes[0, 0], axes[2, 0]):  # the phase panel's lines are the same
        ax.legend(loc="best", fontsize=8)
    if axes[1, 0].get_legend() is not None:
        axes[1, 0].get_legend().remove()
    fig.suptitle("pwlcomp analyze: PI-only loop linearised on each actuator segment of "
                 f"slope m (Kp = {cfg.pi.Kp:g}, Ki = {cfg.pi.Ki:g})")
    return fig


def adaptation_figure(config=None, duration: float | None = None):
    """The adaptive inverse's slope estimates over time, against the true slopes.

    The configured loop on a sine of amplitude 1.5 (it visits every segment of
    the paper's actuator: persistent excitation), every estimate starting at
    1.4.

    Parameters
    ----------
    config : PaperConfig, optional
        The loop (the paper's by default).
    duration : float, optional
        Seconds simulated (``DURATION`` of
        :mod:`pwlcomp.studies.leaderboard` by default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure  # noqa: PLC0415 - only when drawing

    from ..params.compensators import AdaptiveInverseParams  # noqa: PLC0415
    from ..signals.references import Sine  # noqa: PLC0415
    from ..simulation.driver import simulate  # noqa: PLC0415 - plots import no loop
    from .leaderboard import DURATION  # noqa: PLC0415

    duration = DURATION if duration is None else duration

    cfg = dataclasses.replace(as_config(config), sampling=None, adaptive_inverse=(
        AdaptiveInverseParams(initial_slope=1.4)))
    run = simulate(cfg, "adaptive_inverse", Sine(1.5, 1.0), duration)
    labels = list(run.state_labels)
    slopes = cfg.actuator.segment_slopes()
    fig = Figure(figsize=(8.5, 4.2), layout="constrained")
    ax = fig.subplots()
    for j, m in enumerate(slopes):
        line, = ax.plot(run.time, run.states[labels.index(f"adaptive_theta[{j}]")],
                        label=f"estimate of slope {j} (true {m:g})")
        ax.axhline(m, color=line.get_color(), lw=0.8, ls=":")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("slope estimate")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("adaptive inverse: least-squares slope estimates (dotted: the true slopes), "
                 "w_d = 1.5 sin t", fontsize=9)
    return fig
