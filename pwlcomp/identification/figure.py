"""The figure of a fit: the data and the map, the residuals, the BIC of every count."""

from __future__ import annotations

import math

import numpy as np

from .identify import BIC_EVIDENCE

__all__ = ["identify_figure"]

#: at most this many samples are drawn as points (a long log is thinned evenly)
MAX_POINTS = 4000


def _thin(u, T):
    step = max(1, math.ceil(len(u) / MAX_POINTS))
    return u[::step], T[::step]


def _map_panel(ax, fit, u, T) -> None:
    lo, hi = fit.covered
    pad = 0.08 * (hi - lo)
    x = np.linspace(lo - pad, hi + pad, 801)
    y = np.asarray(fit.actuator(x), dtype=float)
    ax.axvspan(lo, hi, color="tab:green", alpha=0.08, lw=0, label="covered by the data")
    us, Ts = _thin(u, T)
    ax.plot(us, Ts, ".", ms=2, color="0.55", alpha=0.5, label=f"data ({len(u)} samples)")
    inside = (x >= lo) & (x <= hi)
    ax.plot(x[inside], y[inside], color="tab:blue", lw=2, label=f"fitted {fit.kind}")
    for side in (x < lo, x > hi):
        ax.plot(x[side], y[side], color="tab:blue", lw=2, ls=":")
    for b, e in zip(fit.breakpoints, fit.breakpoint_stderr, strict=True):
        ax.axvline(b, color="tab:red", lw=0.8, ls="--")
        se = "" if not math.isfinite(e) else f" ± {e:.2g}"
        ax.annotate(f"{b:.3f}{se}", (b, 1.0), xycoords=("data", "axes fraction"),
                    xytext=(2, -2), textcoords="offset points", rotation=90, va="top",
                    fontsize=7, color="tab:red")
    edges = np.concatenate(([lo], [b for b in fit.breakpoints if lo < b < hi], [hi]))
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        mid = (a + b) / 2
        ax.annotate(f"slope {float(fit.actuator.slope(mid)):.3g}", (mid, float(fit.actuator(mid))),
                    xytext=(0, -14), textcoords="offset points", ha="center", fontsize=8,
                    color="tab:blue")
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel("u (command)")
    ax.set_ylabel("T (actuator output)")
    ax.set_title(f"{fit.kind}, {fit.segments} segment(s); T {fit.reconstruction}; dotted: "
                 "extrapolated, not identified", fontsize=9)
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.grid(alpha=0.3)


def _residual_panel(ax, fit, u, T) -> None:
    r = T - np.asarray(fit.actuator(u), dtype=float)
    us, rs = _thin(u, r)
    ax.plot(us, rs, ".", ms=2, color="0.4", alpha=0.5)
    ax.axhline(0.0, color="tab:blue", lw=1)
    for b in fit.breakpoints:
        ax.axvline(b, color="tab:red", lw=0.8, ls="--")
    ax.set_xlim(*fit.covered)
    ax.set_xlabel("u")
    ax.set_ylabel("T − P(u)")
    ax.set_title(f"residuals: rms {fit.rms_residual:.3g}", fontsize=9)
    ax.grid(alpha=0.3)


def _bic_panel(ax, fit) -> None:
    values = list(fit.bic.values()) + list(fit.kind_bic.values())
    best = min(values) if values else 0.0
    if fit.bic:
        counts = sorted(fit.bic)
        ax.plot(counts, [fit.bic[k] - best for k in counts], "o-", color="tab:blue",
                label="PiecewiseLinear")
    for (kind, value), (marker, color) in zip(sorted(fit.kind_bic.items()),
                                              (("s", "tab:purple"), ("^", "tab:brown")),
                                              strict=False):
        ax.plot([3], [value - best], marker, ms=9, mfc="none", mew=1.5, color=color, label=kind)
    chosen = fit.kind_bic.get(fit.kind, fit.bic.get(fit.segments))  # a kind, or a count
    if chosen is not None:
        ax.plot([fit.segments], [chosen - best], "*", ms=16, color="tab:orange",
                label=f"chosen: {fit.kind}, {fit.segments}")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("segments")
    ax.set_ylabel("BIC − lowest BIC")
    ax.axhline(BIC_EVIDENCE, color="0.5", lw=0.8, ls=":")
    ax.set_title(f"model choice: the simplest within {BIC_EVIDENCE:g} (dotted) of the lowest\n"
                 "BIC (lower is better; the penalty is 2 ln n a segment)", fontsize=9)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.legend(fontsize=8, frameon=False)
    ax.grid(alpha=0.3)


def identify_figure(fit, u, T):
    """The data and the fitted map (covered range shaded), the residuals, the BIC curve.

    Drawn on an Agg canvas (no pyplot state).

    Parameters
    ----------
    fit : ActuatorFit
        The fit.
    u, T : array_like
        The ``(u, T)`` pairs it was fitted to (for a speed log: the reconstructed ``T``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    u, T = np.asarray(u, dtype=float), np.asarray(T, dtype=float)
    fig = Figure(figsize=(10, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2, height_ratios=(1.6, 1))
    _map_panel(fig.add_subplot(grid[0, :]), fit, u, T)
    _residual_panel(fig.add_subplot(grid[1, 0]), fit, u, T)
    _bic_panel(fig.add_subplot(grid[1, 1]), fit)
    return fig
