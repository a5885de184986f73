"""The reproduction of the paper: its runs, its claims checked, figures and report.

:func:`reproduce` simulates what the paper's Section 5 shows and what its
claims need, and returns a :class:`Reproduction`; :func:`write_reproduction`
writes its figures (``fig6a/b``, ``fig7a/b``, ``fig8a/b``), ``metrics.json``
and ``report.md``. Figures are ``matplotlib.figure.Figure`` objects drawn on
the Agg canvas: nothing here touches pyplot's global state. Every file is
written to a temporary name in the target folder and then renamed, so a
reader never sees half a file.

Windows. Full-run figures are :func:`pwlcomp.metrics` over the whole run.
"Steady-state" figures (``*_ss``) use the last half of the run *minus the
first* :data:`EDGE_SKIP` *seconds after each jump of the reference*: at a jump
of a square wave the ideal loop's ``T`` jumps at once (``T = T_des`` is
algebraic in ``w_d``) while any compensated actuator's ``T = P(u_hat)`` must
move a state, so one grid sample right at the edge shows a deviation of
``Kp·Δw_d`` that lasts far less than a sample; it would dominate an rms over
the grid without saying anything about convergence. Both numbers are kept.

Faults (:func:`fault_scenarios`): a load-torque step, seeded sensor noise on
``w`` and ``T``, and actuator wear (every slope × 0.6 mid-run). Each loop is
compared with the *ideal-actuator loop under the same fault*: the compensator's
job is to undo the actuator's nonlinearity, not the disturbance (which the PI
loop rejects, for the ideal actuator too), so that comparison isolates it. The
"recovery" is ``1 - dev_nn / dev_pwl``, the share of PI-alone's deviation
that the compensator removes, after the fault starts. ``fig_faults.png``
shows it.

The weak spot (the compensator without ``v2``) is read off runs already made:
the K_b sweep without ``v2`` (sine) and the ablation's ``use_robust=False``
variant (both references), each with :func:`pwlcomp.simulate`'s bounded-ness
check (``benchmarks/weak_spot_map.py`` maps it further).

Simulation count (paper's configuration): 8 main runs (2 references × 4
modes), 6 NN runs for the K_b sweeps (full design and without ``v2``), 5 NN
runs for the ablation, at most 2 × 9 cheap pwl runs for the gain-scale
bisection, and 18 fault runs (3 faults × 2 references × linear, pwl, nn).
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .analysis import eq49_bound, theorem2
from .beyond import figure as beyond_figure
from .beyond import study as beyond_study
from .faults import ActuatorChange, MeasurementNoise, StepDisturbance
from .loop import MODES
from .nonlinearity import Backlash, PiecewiseLinear
from .params import PaperConfig
from .references import make_reference
from .simulate import BOUND_FACTOR, metrics, simulate

__all__ = [
    "Reproduction",
    "reproduce",
    "write_reproduction",
    "resolve_backend",
    "summary_table",
    "run_figure",
    "comparison_figure",
    "analysis_figure",
    "save_figure",
    "atomic_write_bytes",
    "atomic_write_text",
    "to_jsonable",
    "json_text",
    "fault_figure",
    "fault_scenarios",
    "figure_bytes",
    "REFERENCES",
    "EDGE_SKIP",
    "FAULT_TIME",
    "RECOVERY_TARGET",
    "RATIO_TARGET",
    "MUCH_HIGHER",
]

#: the references of the paper's figures, in panel order (a), (b)
REFERENCES = ("sine", "square")
#: the figure of the "beyond the paper" section
BEYOND_FIGURE = "fig_beyond.png"
#: seconds after each reference jump left out of the steady-state window
EDGE_SKIP = 0.05
#: claims (2) and (3): the compensated deviation must be at most this share
#: of the uncompensated one (the issue's "at most 5 %")
RATIO_TARGET = 0.05
#: claim (6): "much higher gain" is read as "at least this factor"
MUCH_HIGHER = 2.0
#: the K_b sweep multiplies the configured K_b by these factors
KB_FACTORS = (1.0, 10.0, 100.0, 1000.0)
#: claim (5): the largest K_b must at least halve the steady |T~|
KB_SHRINK = 0.5
#: a step or wear fault starts at this fraction of the run (8 s of 20 s: mid
#: half-period of the square wave, whose edges are at 5, 10, 15 s)
FAULT_TIME = 0.4
#: the load-torque step (N·m): about a quarter of the peak T of the sine runs
FAULT_STEP = 0.3
#: actuator wear: every slope multiplied by this
FAULT_WEAR = 0.6
#: sensor noise: 1 % of the reference amplitude on w, 0.01 N·m on T, band-limited
#: (samples every 0.05 s; finer samples cost the solver a step per sample)
FAULT_NOISE = {"w_std": 0.01, "T_std": 0.01, "seed": 0, "sample_time": 0.05}
#: faults: the compensator must stay bounded and remove at least this share of
#: PI-alone's deviation (the robustness criterion of the reliability issue)
RECOVERY_TARGET = 0.8
#: a no-v2 run is "growing" when the peak |w - w_linear| of its last quarter
#: exceeds this many times that of its second quarter
GROWTH = 1.5
#: gain-scale search range and bisection steps (log-scale; 8 steps over a
#: factor 16 give the scale to about 1 %)
SCALE_RANGE = (1.0, 16.0)
SCALE_STEPS = 8

_UNITS = {"w": "rad/s", "w_d": "rad/s", "e": "rad/s", "T": "N·m", "T_des": "N·m",
          "u": "N·m"}
_MODE_LABEL = {
    "linear": "linear (no nonlinearity)",
    "pwl": "PWL actuator, PI only",
    "inverse": "PWL actuator + fixed inverse",
    "nn": "PWL actuator + NN compensator",
}
_MODE_STYLE = {
    "linear": dict(color="tab:blue", lw=1.6),
    "pwl": dict(color="tab:red", lw=1.3),
    "inverse": dict(color="tab:purple", lw=1.3),
    "nn": dict(color="tab:green", lw=1.3, ls="--"),
}
_REF_TEXT = {"sine": "sine reference w_d = sin t",
             "square": "square reference w_d = ±1, period 10 s"}


# ---------------------------------------------------------------------------
# backend choice
# ---------------------------------------------------------------------------
def resolve_backend(backend: str | None = None) -> str:
    """The simulation backend to use: ``"fused"`` when it imports, else ``"blocks"``.

    Parameters
    ----------
    backend : {None, 'auto', 'blocks', 'fused'}
        ``None``/``'auto'`` picks; a name is checked and returned.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For an unknown name, or ``'fused'`` when :mod:`pwlcomp.fused` cannot
        be imported.

    Examples
    --------
    >>> resolve_backend("blocks")
    'blocks'
    """
    if backend in (None, "auto"):
        return "fused" if _fused_available() else "blocks"
    if backend not in ("blocks", "fused"):
        raise ValueError(f"unknown backend {backend!r}; use auto, blocks or fused")
    if backend == "fused" and not _fused_available():
        raise ValueError("backend 'fused' is not available (pwlcomp.fused does not import)")
    return backend


def _fused_available() -> bool:
    try:
        import pwlcomp.fused  # noqa: F401
    except Exception:  # noqa: BLE001 - a half-built optional backend is "not available"
        return False
    return True


# ---------------------------------------------------------------------------
# the numbers
# ---------------------------------------------------------------------------
@dataclass
class Reproduction:
    """Everything :func:`reproduce` measured (see :func:`write_reproduction`).

    Attributes
    ----------
    config : PaperConfig
        The configuration of the main runs.
    duration : float
        Length of every run (s).
    backend : str
        The simulation backend used.
    responses : dict
        ``(reference, mode) -> TimeResponseData`` of the main runs.
    runs : list of dict
        One row per main run (``reference, mode, rms_error, max_error,
        rms_deviation, max_deviation, rms_actuator_deviation`` and the
        steady-state figures ``*_ss``).
    kb_sweep : list of dict
        One row per ``(design, Kb)``: measured steady ``max |T~|`` and the
        Eq. (49) bound.
    gain_scale : list of dict
        Per reference: the PI gain scale the uncompensated loop needs.
    ablation : list of dict
        Per reference and variant of the compensator.
    theorem2 : dict
        :func:`pwlcomp.analysis.theorem2` of the configuration.
    claims : list of dict
        ``{"id", "claim", "paper", "criterion", "measured", "holds"}``.
    faults : list of dict
        Per fault and reference (see :func:`fault_scenarios`): bounded-ness,
        deviations from the same-fault linear loop, recovery.
    weak_spot : list of dict
        The compensator without ``v2``: per K_b and reference, the ratio to
        PI alone and the bounded-ness verdict.
    fault_responses : dict
        ``(fault, reference, mode) -> TimeResponseData`` of the fault runs.
    beyond : dict
        :func:`pwlcomp.beyond.study` on the configuration's loop: dead zone,
        backlash and saturation instead of the configured actuator.
    simulations : int
        Number of simulations run.
    seconds : float
        Wall-clock time of :func:`reproduce`.
    """

    config: PaperConfig
    duration: float
    backend: str
    responses: dict = field(repr=False)
    runs: list
    kb_sweep: list
    gain_scale: list
    ablation: list
    theorem2: dict
    claims: list
    simulations: int
    seconds: float
    faults: list = field(default_factory=list)
    weak_spot: list = field(default_factory=list)
    fault_responses: dict = field(default_factory=dict, repr=False)
    beyond: dict = field(default_factory=dict, repr=False)


class _Runner:
    """Runs (and remembers) simulations, and reports progress."""

    def __init__(self, duration, backend, progress):
        self.duration, self.backend, self.progress = duration, backend, progress
        self.cache: dict = {}
        self.count = 0
        self.t0 = time.perf_counter()

    def __call__(self, cfg, mode, ref, what, **faults):
        key = (cfg, mode, ref, tuple(sorted(faults.items())))
        if key not in self.cache:
            t1 = time.perf_counter()
            # the bounded-ness verdict is recorded (resp.bounded) and reported
            self.cache[key] = simulate(cfg, mode, ref, self.duration, backend=self.backend,
                                       on_unbounded="ignore", **faults)
            self.count += 1
            if self.progress is not None:
                self.progress(
                    f"run {self.count:2d}: {mode:7s} {ref:6s} {what} "
                    f"({time.perf_counter() - t1:.1f} s, total "
                    f"{time.perf_counter() - self.t0:.0f} s)"
                )
        return self.cache[key]


def _ss_mask(resp, ref) -> np.ndarray:
    """Last half of the run, without the first EDGE_SKIP s after each jump."""
    t = np.asarray(resp.time, dtype=float)
    keep = t >= 0.5 * t[-1]
    for b in make_reference(ref).breaks(t[-1] + 1e-9):
        keep &= ~((t >= b - 1e-9) & (t < b + EDGE_SKIP))
    if not keep.any():  # pragma: no cover - only for absurdly short runs
        keep = t >= 0.5 * t[-1]
    return keep


def _rms(x) -> float:
    return float(math.sqrt(float(np.mean(np.square(x))))) if len(x) else float("nan")


def _out(resp, name) -> np.ndarray:
    return np.asarray(resp.outputs[name], dtype=float)


def _row(resp, base, ref, mode) -> dict:
    """Full-run :func:`metrics` plus the steady-state (``*_ss``) figures."""
    row = {"reference": ref, "mode": mode}
    row.update(metrics(resp, base))
    half = metrics(resp, base, t_min=0.5 * float(resp.time[-1]))
    row["rms_actuator_deviation_last_half"] = half["rms_actuator_deviation"]
    k = _ss_mask(resp, ref)
    row["rms_error_ss"] = _rms(_out(resp, "e")[k])
    row["rms_deviation_ss"] = _rms((_out(resp, "w") - _out(base, "w"))[k])
    row["rms_actuator_deviation_ss"] = _rms((_out(resp, "T") - _out(base, "T"))[k])
    row["max_T_tilde_ss"] = float(np.max(np.abs(_out(resp, "T_des") - _out(resp, "T"))[k]))
    row["max_abs_T"] = float(np.max(np.abs(_out(resp, "T"))))
    return row


def _replace(cfg, part, **changes):
    return dataclasses.replace(cfg, **{part: dataclasses.replace(getattr(cfg, part), **changes)})


def reproduce(
    config: PaperConfig | None = None,
    *,
    duration: float = 20.0,
    backend: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> Reproduction:
    """Run the paper's simulations and check its claims.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (the paper's by default).
    duration : float
        Length of every run in seconds (the paper's figures: 20 s).
    backend : {None, 'auto', 'blocks', 'fused'}
        Simulation backend (see :func:`resolve_backend`).
    progress : callable, optional
        Called with one line of text after each simulation.

    Returns
    -------
    Reproduction

    Raises
    ------
    ValueError, TypeError
        For bad arguments.
    pwlcomp.SimulationError
        If a simulation fails.
    """
    t_start = time.perf_counter()
    cfg = PaperConfig() if config is None else config
    if not isinstance(cfg, PaperConfig):
        raise TypeError(f"config must be a PaperConfig, got {cfg!r}")
    backend = resolve_backend(backend)
    run = _Runner(duration, backend, progress)

    # -- the paper's runs: Figs. 6-8 --------------------------------------
    responses, runs = {}, []
    for ref in REFERENCES:
        base = run(cfg, "linear", ref, "(main)")
        for mode in MODES:
            resp = run(cfg, mode, ref, "(main)")
            responses[ref, mode] = resp
            runs.append(_row(resp, base, ref, mode))
    by = {(r["reference"], r["mode"]): r for r in runs}

    # -- Theorem 2 and the K_b sweep (sine) --------------------------------
    th2 = theorem2(cfg)
    c = th2["constants"]
    kb_sweep = []
    for design, extra in (("full", {}), ("without v2", {"use_robust": False})):
        for f in KB_FACTORS:
            Kb = cfg.compensator.Kb * f
            sub = _replace(cfg, "compensator", Kb=Kb, **extra)
            resp = run(sub, "nn", "sine", f"(K_b = {Kb:g}, {design})")
            row = _row(resp, responses["sine", "linear"], "sine", "nn")
            kb_sweep.append({
                "design": design, "Kb": Kb, "reference": "sine",
                "max_T_tilde_ss": row["max_T_tilde_ss"],
                "rms_deviation": row["rms_deviation"],
                "eq49_bound": (eq49_bound(Kb, k=c["k"], ZM=c["Z_M"], C0=c["C0"], C1=c["C1"])
                               if c["k"] > 0 else float("inf")),
                **_boundedness(resp, responses["sine", "linear"]),
                "ratio_to_pwl": _ratio(row["rms_deviation"], by["sine", "pwl"]["rms_deviation"]),
            })

    # -- the ablation ----------------------------------------------------------
    gain_alt = 1.0 if cfg.filter.gain != 1.0 else cfg.filter.pole
    variants = (
        ("full compensator", cfg),
        ("without the NN term (use_nn=False)", _replace(cfg, "compensator", use_nn=False)),
        ("without v2 (use_robust=False)", _replace(cfg, "compensator", use_robust=False)),
        (f"filter gain {gain_alt:g} (instead of {cfg.filter.gain:g})",
         _replace(cfg, "filter", gain=gain_alt)),
    )
    ablation = []
    for ref in REFERENCES:
        for name, sub in variants:
            resp = run(sub, "nn", ref, "(ablation)")
            row = _row(resp, responses[ref, "linear"], ref, "nn")
            row["variant"] = name
            row["deviation_ratio_to_pwl"] = _ratio(row["rms_deviation"],
                                                   by[ref, "pwl"]["rms_deviation"])
            row.update(_boundedness(resp, responses[ref, "linear"]))
            ablation.append(row)

    # -- the weak spot: the compensator without v2, from the runs above ------
    weak_spot = [{"Kb": r["Kb"], "reference": "sine", "ratio_to_pwl": r["ratio_to_pwl"],
                  **{k: r[k] for k in ("bounded", "bound_ratio", "growing")}}
                 for r in kb_sweep if r["design"] == "without v2"]
    weak_spot += [{"Kb": cfg.compensator.Kb, "reference": r["reference"],
                   "ratio_to_pwl": r["deviation_ratio_to_pwl"],
                   **{k: r[k] for k in ("bounded", "bound_ratio", "growing")}}
                  for r in ablation if "use_robust=False" in r["variant"]
                  and r["reference"] != "sine"]

    # -- faults ----------------------------------------------------------------
    faults, fault_responses = _faults(cfg, float(duration), by, responses, run)

    # -- the PI gain the uncompensated loop needs ---------------------------
    gain_scale = [_gain_scale(cfg, ref, by[ref, "nn"]["rms_error"], by[ref, "pwl"]["rms_error"],
                              run) for ref in REFERENCES]

    # -- beyond the paper: other actuators in the same loop (sine) -------------
    beyond = beyond_study(cfg, duration, references=("sine",),
                          run=lambda c, mode, ref: run(c, mode, ref, "(beyond the paper)"))

    claims = _claims(cfg, by, kb_sweep, gain_scale, th2)
    return Reproduction(
        config=cfg, duration=float(duration), backend=backend, responses=responses,
        runs=runs, kb_sweep=kb_sweep, gain_scale=gain_scale, ablation=ablation,
        theorem2=th2, claims=claims, simulations=run.count,
        seconds=time.perf_counter() - t_start, faults=faults, weak_spot=weak_spot,
        fault_responses=fault_responses, beyond=beyond,
    )


def _boundedness(resp, base) -> dict:
    """simulate's verdict (``bounded``, ``max|w|`` over the linear bound) and growth."""
    t = np.asarray(resp.time, dtype=float)
    dev = np.abs(_out(resp, "w") - _out(base, "w"))
    q2 = dev[(t >= 0.25 * t[-1]) & (t < 0.5 * t[-1])]
    q4 = dev[t >= 0.75 * t[-1]]
    growing = bool(q2.size and q4.size and q4.max() > GROWTH * max(q2.max(), 1e-12))
    return {"bounded": bool(resp.bounded), "growing": growing,
            "bound_ratio": _ratio(resp.max_abs_w, resp.w_bound)}


def fault_scenarios(config: PaperConfig, duration: float) -> list[dict]:
    """The report's faults: name, description, start time and ``simulate`` keywords.

    A step of :data:`FAULT_STEP` N·m and actuator wear (slopes × :data:`FAULT_WEAR`)
    start at ``FAULT_TIME * duration``; sensor noise (:data:`FAULT_NOISE`) runs
    throughout. Wear is left out for actuators that :meth:`ActuatorChange.scaled`
    cannot scale (dead zone, saturation).

    Parameters
    ----------
    config : PaperConfig
    duration : float
        Length of the runs (s).

    Returns
    -------
    list of dict
        ``{"fault", "description", "t_fault", "kwargs"}``.

    Examples
    --------
    >>> [f["fault"] for f in fault_scenarios(PaperConfig(), 20.0)]
    ['step disturbance', 'sensor noise', 'actuator wear']
    """
    t_f = FAULT_TIME * float(duration)
    n = FAULT_NOISE
    out = [
        {"fault": "step disturbance", "t_fault": t_f,
         "description": f"load torque T_d = {FAULT_STEP:g} N·m from t = {t_f:g} s",
         "kwargs": {"disturbance": StepDisturbance(t_f, FAULT_STEP)}},
        {"fault": "sensor noise", "t_fault": 0.0,
         "description": f"Gaussian noise σ = {n['w_std']:g} rad/s on w and {n['T_std']:g} N·m "
                        f"on T, sampled every {n['sample_time']:g} s (seed {n['seed']})",
         "kwargs": {"noise": MeasurementNoise(**n)}},
    ]
    if isinstance(config.actuator, (PiecewiseLinear, Backlash)):
        out.append({"fault": "actuator wear", "t_fault": t_f,
                    "description": f"every actuator slope × {FAULT_WEAR:g} from t = {t_f:g} s",
                    "kwargs": {"actuator_change": ActuatorChange.scaled(config.actuator, t_f,
                                                                        FAULT_WEAR)}})
    return out


def _faults(cfg, duration, by, responses, run):
    """Per fault and reference: linear, pwl and nn under the fault, compared."""
    rows, resps = [], {}
    for sc in fault_scenarios(cfg, duration):
        for ref in REFERENCES:
            r = {m: run(cfg, m, ref, f"({sc['fault']})", **sc["kwargs"])
                 for m in ("linear", "pwl", "nn")}
            for m, x in r.items():
                resps[sc["fault"], ref, m] = x
            lin = r["linear"]
            t = np.asarray(lin.time, dtype=float)
            after = t >= sc["t_fault"]
            dev = {m: _rms((_out(r[m], "w") - _out(lin, "w"))[after]) for m in ("pwl", "nn")}
            effect = _rms((_out(lin, "w") - _out(responses[ref, "linear"], "w"))[after])
            nn = r["nn"]
            row = {
                "fault": sc["fault"], "description": sc["description"], "reference": ref,
                "t_fault": sc["t_fault"],
                "rms_deviation_pwl": dev["pwl"], "rms_deviation_nn": dev["nn"],
                "recovery": 1.0 - _ratio(dev["nn"], dev["pwl"]),
                "fault_effect_on_linear": effect,
                "nominal_recovery": 1.0 - _ratio(by[ref, "nn"]["rms_deviation"],
                                                 by[ref, "pwl"]["rms_deviation"]),
                "bounded_nn": bool(nn.bounded), "bounded_pwl": bool(r["pwl"].bounded),
                "bound_ratio_nn": _ratio(nn.max_abs_w, nn.w_bound),
                "max_abs_state_nn": float(np.max(np.abs(np.asarray(nn.states)))),
            }
            row["holds"] = row["bounded_nn"] and row["recovery"] >= RECOVERY_TARGET
            rows.append(row)
    return rows, resps


def _ratio(a, b) -> float:
    return float(a / b) if b > 0 else (0.0 if a == 0 else float("inf"))


def _gain_scale(cfg, ref, target, at_one, run) -> dict:
    """Smallest scale c of (Kp, Ki) with rms_error(pwl, c) <= target (bisection)."""
    lo, hi = SCALE_RANGE

    def err(s):
        sub = _replace(cfg, "pi", Kp=cfg.pi.Kp * s, Ki=cfg.pi.Ki * s)
        return metrics(run(sub, "pwl", ref, f"(gain scale {s:.3g})"))["rms_error"]

    out = {"reference": ref, "target_rms_error": target, "rms_error_at_1": at_one,
           "range": [lo, hi], "reached": True}
    if at_one <= target:
        out.update(scale=1.0, scale_interval=[1.0, 1.0], rms_error_at_scale=at_one)
        return out
    e_hi = err(hi)
    if e_hi > target:
        out.update(reached=False, scale=None, scale_interval=[hi, None],
                   rms_error_at_scale=e_hi)
        return out
    e_at = e_hi
    for _ in range(SCALE_STEPS):
        mid = math.sqrt(lo * hi)
        e = err(mid)
        if e <= target:
            hi, e_at = mid, e
        else:
            lo = mid
    out.update(scale=hi, scale_interval=[lo, hi], rms_error_at_scale=e_at)
    return out


def _claims(cfg, by, kb_sweep, gain_scale, th2) -> list[dict]:
    claims = []

    def add(cid, claim, paper, criterion, measured, holds):
        claims.append({"id": cid, "claim": claim, "paper": paper, "criterion": criterion,
                       "measured": measured, "holds": bool(holds)})

    # (1) the nonlinearity degrades tracking
    m = {ref: {"rms_error_linear": by[ref, "linear"]["rms_error"],
               "rms_error_pwl": by[ref, "pwl"]["rms_error"],
               "ratio": _ratio(by[ref, "pwl"]["rms_error"], by[ref, "linear"]["rms_error"])}
         for ref in REFERENCES}
    add(1, "The piecewise-linear nonlinearity degrades the tracking performance",
        "Section 5, Fig. 6: the nonlinearity degrades the system performance",
        "rms tracking error with the PWL actuator (PI only) > 1.01 x that of the "
        "linear loop, for both references",
        m, all(v["ratio"] > 1.01 for v in m.values()))

    # (2) NN compensation restores the linear loop
    m = {ref: {"rms_deviation_pwl": by[ref, "pwl"]["rms_deviation"],
               "rms_deviation_nn": by[ref, "nn"]["rms_deviation"],
               "ratio": _ratio(by[ref, "nn"]["rms_deviation"], by[ref, "pwl"]["rms_deviation"])}
         for ref in REFERENCES}
    add(2, "NN compensation restores the linear loop's response",
        "Section 5, Fig. 7: applying the NN compensator greatly reduces the tracking error",
        f"rms |w_nn - w_linear| <= {RATIO_TARGET:g} x rms |w_pwl - w_linear| over the "
        "whole run, for both references",
        m, all(v["ratio"] <= RATIO_TARGET for v in m.values()))

    # (3) T with compensation converges to T without the nonlinearity
    m = {}
    for ref in REFERENCES:
        nn, pwl, lin = by[ref, "nn"], by[ref, "pwl"], by[ref, "linear"]
        m[ref] = {
            "rms_actuator_deviation_ss_nn": nn["rms_actuator_deviation_ss"],
            "rms_actuator_deviation_ss_pwl": pwl["rms_actuator_deviation_ss"],
            "ratio_ss": _ratio(nn["rms_actuator_deviation_ss"],
                               pwl["rms_actuator_deviation_ss"]),
            "ratio_last_half_with_edges": _ratio(nn["rms_actuator_deviation_last_half"],
                                                 pwl["rms_actuator_deviation_last_half"]),
            "max_abs_T_linear": lin["max_abs_T"],
        }
    add(3, "The control input T with NN compensation converges to T without the nonlinearity",
        "Section 5, Fig. 8: T(t) with NN compensation, except oscillation, converges to the "
        "control input without the nonlinearity",
        f"over the last half of the run (without the {EDGE_SKIP:g} s after each reference "
        f"jump), rms |T_nn - T_linear| <= {RATIO_TARGET:g} x rms |T_pwl - T_linear|, for "
        "both references",
        m, all(v["ratio_ss"] <= RATIO_TARGET for v in m.values()))

    # (4) the Eq. (49) bound shrinks with K_b (and bounds what is measured)
    full = [r for r in kb_sweep if r["design"] == "full"]
    bounds = [r["eq49_bound"] for r in full]
    meas = [r["max_T_tilde_ss"] for r in full]
    add(4, "The bound on T~ shrinks as K_b grows",
        "Theorem 2, Eq. (49): |T~| <= (k a^2 + C0) / K_b",
        "the Eq. (49) bound decreases along the K_b sweep and lies above the measured "
        "steady-state max |T~| at every K_b (full design, sine reference)",
        {"Kb": [r["Kb"] for r in full], "eq49_bound": bounds, "max_T_tilde_ss": meas,
         "bound_over_measured_min": min(_ratio(b, x) for b, x in zip(bounds, meas, strict=True)),
         "constants": th2["constants"]},
        all(b2 < b1 for b1, b2 in zip(bounds, bounds[1:], strict=False))
        and all(b >= x for b, x in zip(bounds, meas, strict=True)))

    # (5) T~ can be made small by increasing K_b: measured
    no_v2 = [r for r in kb_sweep if r["design"] == "without v2"]
    shrink = _ratio(meas[-1], meas[0])
    add(5, "T~ can be made arbitrarily small by increasing K_b (measured)",
        "Theorem 2: the error T~ can be arbitrarily made small by increasing the gain K_b",
        f"steady-state max |T~| at the largest K_b ({full[-1]['Kb']:g}) <= {KB_SHRINK:g} x "
        f"that at K_b = {full[0]['Kb']:g} (full design, sine reference)",
        {"Kb": [r["Kb"] for r in full], "max_T_tilde_ss": meas, "shrink_factor": shrink,
         "without_v2": {"Kb": [r["Kb"] for r in no_v2],
                        "max_T_tilde_ss": [r["max_T_tilde_ss"] for r in no_v2],
                        "shrink_factor": _ratio(no_v2[-1]["max_T_tilde_ss"],
                                                no_v2[0]["max_T_tilde_ss"])}},
        shrink <= KB_SHRINK)

    # (6) PI without NN needs much higher gain for the same performance
    m = {g["reference"]: {k: g[k] for k in ("scale", "scale_interval", "target_rms_error",
                                            "rms_error_at_1", "rms_error_at_scale",
                                            "reached", "range")}
         for g in gain_scale}
    add(6, "PI without NN compensation requires much higher gain for the same performance",
        "Section 4 (after Eq. 50) and the abstract",
        "same performance = the same rms tracking error |w_d - w| over the run as the NN-"
        f"compensated loop with the nominal gains; 'much higher' = (Kp, Ki) scaled by at "
        f"least {MUCH_HIGHER:g}; holds if the scale needed is >= {MUCH_HIGHER:g} (or not "
        "reachable) for both references",
        m, all((not g["reached"]) or g["scale"] >= MUCH_HIGHER for g in gain_scale))
    return claims


# ---------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------
def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all (temporary file + rename).

    Parameters
    ----------
    path : str or os.PathLike
        Target file; its folder must exist.
    data : bytes
        The content.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OSError
        If the folder is missing or not writable (the target is untouched).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    """:func:`atomic_write_bytes` for UTF-8 text.

    Parameters
    ----------
    path : str or os.PathLike
        Target file; its folder must exist.
    text : str
        The content.

    Returns
    -------
    pathlib.Path
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj):
    """Plain JSON data: numpy scalars to Python, ``inf``/``nan`` to ``None``.

    JSON has no infinity or NaN; ``None`` (``null``) stands for "infinite or
    undefined" (an infinite gain margin, a crossover that does not exist).

    Examples
    --------
    >>> to_jsonable({"gm": float("inf"), "p": (np.float64(1.5), 2)})
    {'gm': None, 'p': [1.5, 2]}
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def json_text(obj) -> str:
    """Strict JSON text (no ``NaN``/``Infinity`` tokens) of :func:`to_jsonable` data.

    Parameters
    ----------
    obj : dict, list or scalar
        Plain data, possibly with numpy scalars and non-finite floats.

    Returns
    -------
    str
        Indented JSON with a final newline.

    Examples
    --------
    >>> json_text({"gain_margin": float("inf")})
    '{\\n  "gain_margin": null\\n}\\n'
    """
    return json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n"


def save_figure(fig: Figure, path, dpi: int = 110) -> Path:
    """Render ``fig`` in the format of ``path``'s suffix and write it atomically.

    Raises
    ------
    ValueError
        If matplotlib does not know the suffix.
    OSError
        If the file cannot be written.
    """
    path = Path(path)
    return atomic_write_bytes(path, figure_bytes(fig, path.suffix.lstrip(".").lower(), dpi))


def figure_bytes(fig: Figure, fmt: str = "png", dpi: int = 110) -> bytes:
    """``fig`` rendered in memory (nothing is written).

    Raises
    ------
    ValueError
        If matplotlib does not know ``fmt``.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------
def _new_figure(nrows, height=6.2):
    fig = Figure(figsize=(9.0, height), layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t (s)")
    return fig, axes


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
    fig, (ax, axd) = _new_figure(2)
    base = responses[reference, "linear"]
    t = np.asarray(base.time)
    unit = _UNITS[signal]
    if signal == "w":
        ax.plot(t, _out(base, "w_d"), color="black", lw=1.0, ls=":",
                label="reference w_d")
    for mode in modes:
        r = responses[reference, mode]
        ax.plot(t, _out(r, signal), label=_MODE_LABEL[mode], **_MODE_STYLE[mode])
        if mode != "linear":
            axd.plot(t, _out(r, signal) - _out(base, signal), **_MODE_STYLE[mode])
    name = "velocity w" if signal == "w" else "actuator output T"
    ax.set_ylabel(f"{name} ({unit})")
    axd.axhline(0.0, color="black", lw=0.6)
    axd.set_ylabel(f"{signal} − {signal}_linear ({unit})")
    axd.set_title("deviation from the linear loop (same colours)", fontsize=9)
    if "linear" in modes and "nn" in modes:
        gap = np.max(np.abs(_out(responses[reference, "nn"], signal) - _out(base, signal)))
        span = np.ptp(_out(base, signal))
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
    fig.suptitle(f"{title} ({_REF_TEXT.get(reference, reference + ' reference')})")
    return fig


def run_figure(resp, baseline=None, title: str | None = None) -> Figure:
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
    fig, (ax, axe, axT) = _new_figure(3, height=7.5)
    t = np.asarray(resp.time)
    mode = getattr(resp, "mode", "?")
    ref = getattr(resp, "reference", "?")
    ax.plot(t, _out(resp, "w_d"), color="black", lw=1.0, ls=":", label="reference w_d")
    if baseline is not None and mode != "linear":
        ax.plot(t, _out(baseline, "w"), label=_MODE_LABEL["linear"], **_MODE_STYLE["linear"])
        axT.plot(t, _out(baseline, "T"), label=_MODE_LABEL["linear"], **_MODE_STYLE["linear"])
    style = _MODE_STYLE.get(mode, {"color": "tab:green"})
    label = _MODE_LABEL.get(mode, mode)
    ax.plot(t, _out(resp, "w"), label=label, **style)
    axe.plot(t, _out(resp, "e"), label=label, **style)
    axT.plot(t, _out(resp, "T"), label=f"T: {label}", **style)
    axT.plot(t, _out(resp, "T_des"), color="gray", lw=0.8, label="T_des (PI output)")
    ax.set_ylabel("velocity w (rad/s)")
    axe.set_ylabel("error e = w_d − w (rad/s)")
    axT.set_ylabel("actuator output T (N·m)")
    for a in (ax, axe, axT):
        a.legend(loc="best", fontsize=8, framealpha=0.85)
    fig.suptitle(title or f"pwlcomp simulate: mode {mode} "
                 f"({_REF_TEXT.get(ref, str(ref) + ' reference')})")
    return fig


def analysis_figure(config: PaperConfig | None = None) -> Figure:
    """Bode plot of the loop gain and closed-loop step response, one line per segment.

    Drawn with ``control.bode_plot`` and ``control.step_response`` on the
    linearised PI-only loops of :func:`pwlcomp.analysis.segment_loops`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control as ct

    from .analysis import _segments, segment_loops

    cfg = PaperConfig() if config is None else config
    fig = Figure(figsize=(9.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, squeeze=False)
    slopes = [m for _, _, m in _segments(cfg)]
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


# ---------------------------------------------------------------------------
# the written report
# ---------------------------------------------------------------------------
def write_reproduction(rep: Reproduction, out) -> list[Path]:
    """Write the figures, ``metrics.json`` and ``report.md`` into ``out``.

    Parameters
    ----------
    rep : Reproduction
        From :func:`reproduce`.
    out : str or os.PathLike
        Folder (created if needed).

    Every file is rendered in memory first and only then written, each to a
    temporary name that is renamed into place: a failure while rendering
    writes nothing, and a failure while writing leaves every file either
    complete or as it was (never half written, no temporary file left).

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
    files = []  # (name, bytes), all rendered before anything is written
    figs = (
        ("fig6", ("linear", "pwl"), "w",
         "output with and without the piecewise-linear nonlinearity"),
        ("fig7", ("pwl", "nn"), "w", "output without and with NN compensation"),
        ("fig8", ("linear", "pwl", "nn"), "T", "control input T"),
    )
    for stem, modes, signal, title in figs:
        for panel, ref in zip("ab", REFERENCES, strict=True):
            label = f"Fig. {stem[3:]}({panel}): {title}"
            fig = comparison_figure(rep.responses, ref, modes, signal, label)
            files.append((f"{stem}{panel}.png", figure_bytes(fig)))
    if rep.faults:
        files.append((FAULT_FIGURE, figure_bytes(fault_figure(rep))))
    if rep.beyond:
        files.append((BEYOND_FIGURE, figure_bytes(beyond_figure(rep.beyond, "sine"))))
    files.append(("metrics.json", json_text(metrics_document(rep)).encode("utf-8")))
    files.append(("report.md", report_markdown(rep).encode("utf-8")))
    out.mkdir(parents=True, exist_ok=True)
    return [atomic_write_bytes(out / name, data) for name, data in files]


#: file name of the fault figure
FAULT_FIGURE = "fig_faults.png"


def fault_figure(rep: Reproduction) -> Figure:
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
            lin = _out(resp["linear"], "w")
            effect = np.abs(lin - _out(rep.responses[ref, "linear"], "w"))
            ax.semilogy(t, np.maximum(effect, floor), color="0.55", lw=0.9, ls=":",
                        label="the fault's effect on the linear loop |w_lin,fault − w_lin|")
            for m in ("pwl", "nn"):
                ax.semilogy(t, np.maximum(np.abs(_out(resp[m], "w") - lin), floor),
                            label=f"{_MODE_LABEL[m]}: |w − w_lin,fault|", **_MODE_STYLE[m])
            r = rows[name, ref]
            if r["t_fault"] > 0:
                ax.axvline(r["t_fault"], color="black", lw=0.7, ls="--")
            verdict = "bounded" if r["bounded_nn"] else "NOT bounded"
            ax.set_title(f"{name}, {ref}: NN removes {100 * r['recovery']:.1f} % of PI-alone's "
                         f"deviation, {verdict}", fontsize=8)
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


def metrics_document(rep: Reproduction) -> dict:
    """The content of ``metrics.json`` (before :func:`to_jsonable`).

    Parameters
    ----------
    rep : Reproduction

    Returns
    -------
    dict
        Keys: ``config`` (:meth:`PaperConfig.to_dict`), ``run_settings``,
        ``runs``, ``kb_sweep``, ``gain_scale``, ``ablation``, ``theorem2``,
        ``claims`` (each ``{"id", "claim", "paper", "criterion", "measured",
        "holds"}``), ``faults`` (per fault and reference) and ``weak_spot``
        (the compensator without v2).
    """
    from . import __version__

    return {
        "config": rep.config.to_dict(),
        "run_settings": {"duration": rep.duration, "backend": rep.backend,
                         "references": list(REFERENCES), "edge_skip": EDGE_SKIP,
                         "simulations": rep.simulations, "seconds": rep.seconds,
                         "pwlcomp_version": __version__},
        "runs": rep.runs,
        "kb_sweep": rep.kb_sweep,
        "gain_scale": rep.gain_scale,
        "ablation": rep.ablation,
        "theorem2": rep.theorem2,
        "claims": rep.claims,
        "faults": {"criterion": _FAULT_CRITERION,
                   "holds": all(r["holds"] for r in rep.faults),
                   "rows": rep.faults},
        "weak_spot": {"bound_factor": BOUND_FACTOR, "rows": rep.weak_spot},
        "beyond_the_paper": rep.beyond.get("rows", []),
    }


_FAULT_CRITERION = (
    "under each fault and reference, the NN-compensated run is bounded (simulate's check: "
    f"max |w| <= {BOUND_FACTOR:g} x the linear loop's bound) and its rms |w - w_linear| "
    "after the fault starts (linear loop under the same fault) is at most "
    f"{1 - RECOVERY_TARGET:.0%} of PI-alone's, i.e. recovery >= {RECOVERY_TARGET:.0%}")


def _g(x, digits=4) -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and not math.isfinite(x):
        return "∞" if x > 0 else "n/a"
    return f"{x:.{digits}g}"


def summary_table(rep: Reproduction) -> str:
    """The short terminal table: runs, then one line per claim.

    Parameters
    ----------
    rep : Reproduction

    Returns
    -------
    str
    """
    lines = [f"{'reference':9s} {'mode':8s} {'rms_error':>10s} {'rms_dev':>10s} "
             f"{'rms_T_dev':>10s}"]
    for r in rep.runs:
        lines.append(f"{r['reference']:9s} {r['mode']:8s} {r['rms_error']:10.4f} "
                     f"{r['rms_deviation']:10.3g} {r['rms_actuator_deviation']:10.3g}")
    lines.append("")
    for c in rep.claims:
        lines.append(f"claim {c['id']}: {'HOLDS' if c['holds'] else 'FAILS':5s}  {c['claim']}")
    for r in rep.faults:
        lines.append(f"fault {r['fault']:16s} {r['reference']:6s} "
                     f"{'bounded' if r['bounded_nn'] else 'UNBOUNDED':9s} recovery "
                     f"{100 * r['recovery']:5.1f} %")
    return "\n".join(lines)


def report_markdown(rep: Reproduction) -> str:
    """``report.md``: setup, runs table, claim by claim, K_b sweep, ablation.

    Parameters
    ----------
    rep : Reproduction

    Returns
    -------
    str
        Markdown text.
    """
    from . import __version__

    cfg = rep.config
    L = []
    w = L.append
    w("# pwlcomp reproduction report\n")
    w(f"Jang, *Neural Networks Compensation of Systems with Multi-segment Piecewise Linear "
      f"Nonlinearities*, Section 5, re-simulated with pwlcomp {__version__}: "
      f"{rep.simulations} simulations of {rep.duration:g} s each, backend `{rep.backend}`, "
      f"{rep.seconds:.1f} s wall time. Every parameter is in `metrics.json` (`config`).\n")
    w(f"Plant M = {cfg.plant.M:g}, B = {cfg.plant.B:g}; PI Kp = {cfg.pi.Kp:g}, "
      f"Ki = {cfg.pi.Ki:g}; filter {cfg.filter.gain:g}·s/(s + {cfg.filter.pole:g}); actuator "
      f"{_actuator_text(cfg.actuator)}; "
      f"NN L = {cfg.compensator.hidden}, S = {cfg.compensator.S:g}, Q = {cfg.compensator.Q:g}, "
      f"k = {cfg.compensator.k:g}, K_b = {cfg.compensator.Kb:g}, K_Z = "
      f"({cfg.compensator.KZ1:g}, {cfg.compensator.KZ2:g}, {cfg.compensator.KZ3:g}), "
      f"Z_M = {cfg.compensator.ZM:g}.\n")
    w("## Runs\n")
    w("Deviation = difference from the linear loop (ideal actuator, same PI) on the same "
      "grid. `_ss` = last half of the run without the first "
      f"{EDGE_SKIP:g} s after each jump of the reference (see the note under claim 3).\n")
    w("| reference | mode | rms error (rad/s) | max error (rad/s) | rms dev. w (rad/s) | "
      "max dev. w (rad/s) | rms dev. T (N·m) | rms dev. T, _ss (N·m) | max abs(T~), _ss (N·m) |")
    w("|---|---|---|---|---|---|---|---|---|")
    for r in rep.runs:
        w(f"| {r['reference']} | {r['mode']} | {_g(r['rms_error'])} | {_g(r['max_error'])} | "
          f"{_g(r['rms_deviation'], 3)} | {_g(r['max_deviation'], 3)} | "
          f"{_g(r['rms_actuator_deviation'], 3)} | {_g(r['rms_actuator_deviation_ss'], 3)} | "
          f"{_g(r['max_T_tilde_ss'], 3)} |")
    w("")
    w("Note that the *linear* PI loop itself tracks `sin t` with an rms error of "
      f"{_g(next(r['rms_error'] for r in rep.runs if r['mode'] == 'linear'), 3)} rad/s: its "
      "slow closed-loop pole is near −0.9 rad/s (see `pwlcomp analyze`). The compensator can "
      "at best give back this linear loop, so the claims below are about deviations from it.\n")
    w("## Claims\n")
    for c in rep.claims:
        w(f"### ({c['id']}) {c['claim']} — **{'holds' if c['holds'] else 'does not hold'}**\n")
        w(f"*Paper:* {c['paper']}.\n")
        w(f"*Criterion:* {c['criterion']}.\n")
        w(f"*Measured:* {_claim_text(c)}\n")
    w("## K_b sweep (sine reference)\n")
    w("| design | K_b | max abs(T~), _ss (N·m) | Eq. (49) bound (N·m) | rms dev. w (rad/s) |")
    w("|---|---|---|---|---|")
    for r in rep.kb_sweep:
        w(f"| {r['design']} | {r['Kb']:g} | {_g(r['max_T_tilde_ss'], 3)} | "
          f"{_g(r['eq49_bound'], 3)} | {_g(r['rms_deviation'], 3)} |")
    w("")
    c = rep.theorem2["constants"]
    w("Eq. (49) constants: " + ", ".join(f"{k} = {_g(v)}" for k, v in c.items()) + ". "
      "Assumed where the paper is silent: " + "; ".join(rep.theorem2["assumptions"]) + ".\n")
    w("## Ablation\n")
    w("What each part of the compensator contributes (NN mode, the configuration's gains).\n")
    w("| reference | variant | rms error (rad/s) | rms dev. w (rad/s) | dev. ratio to pwl | "
      "rms dev. T, _ss (N·m) | max abs(T~), _ss (N·m) |")
    w("|---|---|---|---|---|---|---|")
    for r in rep.ablation:
        w(f"| {r['reference']} | {r['variant']} | {_g(r['rms_error'])} | "
          f"{_g(r['rms_deviation'], 3)} | {_g(r['deviation_ratio_to_pwl'], 3)} | "
          f"{_g(r['rms_actuator_deviation_ss'], 3)} | {_g(r['max_T_tilde_ss'], 3)} |")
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
        L.append(f"| {r['actuator']} | {r['reference']} | {_g(d['pwl'], 3)} | "
                 f"{_g(d['inverse'], 3)} | {_g(d['nn'], 3)} | {_g(r['ratio_nn_pwl'], 3)} | "
                 f"{_g(r['max_abs_u_nn'], 3)} |")
    for r in rep.beyond["rows"]:
        if "limits" in r:
            no_aw = r["max_abs_u_no_anti_windup"]
            no_aw = ("is stopped as divergent" if no_aw is None
                     else f"reaches max abs(u) = {_g(no_aw, 3)}")
            L.append(f"\n{r['actuator']}: no compensator can deliver more than the limits, so "
                     f"the compensated deviation equals the uncompensated one; the anti-windup "
                     f"(T~ computed from clip(T_des)) keeps max abs(u) = "
                     f"{_g(r['max_abs_u_nn'], 3)}, while the paper's law without it "
                     f"{no_aw}.")
    return "\n".join(L)


def _faults_markdown(rep: Reproduction) -> str:
    L = ["## Faults\n"]
    w = L.append
    holds = all(r["holds"] for r in rep.faults)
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
        w(f"| {r['fault']} | {r['reference']} | {'yes' if r['bounded_nn'] else '**no**'} "
          f"({_g(r['bound_ratio_nn'], 3)}) | {_g(r['max_abs_state_nn'], 3)} | "
          f"{_g(r['rms_deviation_pwl'], 3)} | {_g(r['rms_deviation_nn'], 3)} | "
          f"{100 * r['recovery']:.1f} % | {100 * r['nominal_recovery']:.1f} % | "
          f"{_g(r['fault_effect_on_linear'], 3)} |")
    w("")
    w(f"*Criterion:* {_FAULT_CRITERION}. **{'Holds' if holds else 'Does not hold'}** for "
      f"{sum(r['holds'] for r in rep.faults)} of {len(rep.faults)} fault runs. Figure: "
      f"[{FAULT_FIGURE}]({FAULT_FIGURE}).")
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
        if not r["bounded"]:
            verdict = "**runaway** (flagged by simulate)"
        elif r["growing"]:
            verdict = "deviation still growing at the end"
        elif r["ratio_to_pwl"] > 1:
            verdict = "bounded, but worse than PI alone"
        else:
            verdict = "bounded"
        w(f"| {r['Kb']:g} | {r['reference']} | {_g(r['ratio_to_pwl'], 3)} | "
          f"{_g(r['bound_ratio'], 3)} | {verdict} |")
    w("")
    full = [r for r in (*rep.kb_sweep, *rep.ablation)
            if r.get("design", "") != "without v2" and "use_robust=False" not in
            r.get("variant", "")]
    worst = max((r["bound_ratio"] for r in full), default=math.nan)
    n_out = sum(not r["bounded"] for r in full)
    design = ("With v2" if rep.config.compensator.use_robust else
              "This configuration has no v2 itself (use_robust=False): with its own design")
    w(f"{design}, {len(full) - n_out} of the {len(full)} other K_b-sweep and ablation runs "
      f"of this report are bounded (largest max abs(w) / linear bound: {_g(worst, 3)}). "
      "The map over K_b, the actuator's slope range and the filter gain, on this loop and "
      "on tutorial 03's, is `python benchmarks/weak_spot_map.py` (README, \"Reliability\").")
    return "\n".join(L)


def _actuator_text(act) -> str:
    """``breakpoints [...], slopes [...]`` for the paper's kind, else ``Kind(field = v, ...)``."""
    d = act.to_dict() if hasattr(act, "to_dict") else {"kind": type(act).__name__}
    kind = d.pop("kind", type(act).__name__)
    if kind == "PiecewiseLinear":
        return f"breakpoints {d['breakpoints']}, slopes {d['slopes']}"
    return f"{kind}(" + ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                                  for k, v in d.items()) + ")"


def _claim_text(c) -> str:
    m = c["measured"]
    i = c["id"]
    if i == 1:
        return "; ".join(f"{ref}: rms error {_g(v['rms_error_pwl'])} (pwl) vs "
                         f"{_g(v['rms_error_linear'])} (linear), ratio {_g(v['ratio'])}"
                         for ref, v in m.items()) + "."
    if i == 2:
        return "; ".join(f"{ref}: rms deviation {_g(v['rms_deviation_nn'], 3)} (nn) vs "
                         f"{_g(v['rms_deviation_pwl'], 3)} (pwl), ratio {_g(v['ratio'], 3)}"
                         for ref, v in m.items()) + "."
    if i == 3:
        s = "; ".join(
            f"{ref}: rms T deviation (_ss) {_g(v['rms_actuator_deviation_ss_nn'], 3)} N·m (nn) "
            f"vs {_g(v['rms_actuator_deviation_ss_pwl'], 3)} N·m (pwl), ratio "
            f"{_g(v['ratio_ss'], 3)}; over the plain last half, reference jumps included, the "
            f"ratio is {_g(v['ratio_last_half_with_edges'], 3)}" for ref, v in m.items())
        return (s + ". At a jump of the square wave the linear loop's T jumps with w_d in the "
                "same instant (T = T_des is algebraic in w_d), while the compensated "
                "actuator's T = P(u_hat) follows a state within milliseconds; one grid sample "
                "at each edge then carries a deviation of Kp·Δw_d, which the _ss window "
                "leaves out.")
    if i == 4:
        return ("K_b = " + ", ".join(f"{k:g}" for k in m["Kb"]) + ": bound "
                + ", ".join(_g(b, 3) for b in m["eq49_bound"]) + " N·m; measured "
                + ", ".join(_g(x, 3) for x in m["max_T_tilde_ss"]) + " N·m. The bound is "
                f"valid but at least {_g(m['bound_over_measured_min'], 2)} times the measured "
                f"value: with k = {m['constants']['k']:g} the term k·a² = (Z_M k + C1)²/(4k) "
                "dominates it.")
    if i == 5:
        nv = m["without_v2"]
        return (f"with the full design, raising K_b from {m['Kb'][0]:g} to {m['Kb'][-1]:g} "
                f"changes the steady max |T~| by a factor {_g(m['shrink_factor'], 3)} "
                "(" + ", ".join(_g(x, 3) for x in m["max_T_tilde_ss"]) + " N·m): the "
                "robustifying term v2, whose gain on T~ is about K_Z1(‖Ẑ‖+Z_M) plus the "
                "steep tanh(T~/δ) terms, already holds T~ near zero and K_b has little left "
                "to do. Without v2 the same sweep gives "
                + ", ".join(_g(x, 3) for x in nv["max_T_tilde_ss"])
                + f" N·m (factor {_g(nv['shrink_factor'], 3)}): there K_b does act as the "
                "theorem says.")
    if i == 6:
        parts = []
        for ref, v in m.items():
            if v["reached"]:
                lo, hi = v["scale_interval"]
                parts.append(f"{ref}: scale {_g(v['scale'], 3)} (bracket [{_g(lo, 4)}, "
                             f"{_g(hi, 4)}]) brings the pwl loop's rms error from "
                             f"{_g(v['rms_error_at_1'])} to {_g(v['rms_error_at_scale'])} "
                             f"<= target {_g(v['target_rms_error'])}")
            else:
                parts.append(f"{ref}: not reached within scales {v['range']} (rms error "
                             f"{_g(v['rms_error_at_scale'])} at {v['range'][1]:g} > target "
                             f"{_g(v['target_rms_error'])})")
        return ("; ".join(parts) + ". Since the linear loop itself is slow (pole near −0.9 "
                "rad/s), a modest gain increase makes the uncompensated loop *faster* than the "
                "compensated one; the scaled loop does not reproduce the designed linear "
                "response, it only matches its rms error.")
    return str(m)  # pragma: no cover


def _ablation_text(rep: Reproduction) -> str:
    """One line per reference and variant: what removing or changing a part does."""
    rows = {(r["reference"], r["variant"]): r for r in rep.ablation}
    variants = list(dict.fromkeys(r["variant"] for r in rep.ablation))
    out = []
    for ref in REFERENCES:
        full = rows[ref, variants[0]]["rms_deviation"]
        for v in variants[1:]:
            r = rows[ref, v]
            f = _ratio(r["rms_deviation"], full)
            if 0.8 <= f <= 1.25:
                verdict = "no measurable effect (within 25 %)"
            elif f > 1.25:
                verdict = f"the deviation grows {_g(f, 3)}-fold"
            else:
                verdict = f"the deviation shrinks to {_g(f, 3)} of the full design's"
            worse = (" — worse than no compensation at all" if r["deviation_ratio_to_pwl"] > 1
                     else "")
            out.append(f"- {ref}, {v}: {verdict} (rms deviation {_g(r['rms_deviation'], 3)} "
                       f"vs {_g(full, 3)} rad/s){worse}.")
    return "\n".join(out)
