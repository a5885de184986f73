"""The reproduction's experiments: every simulation :func:`reproduce` runs.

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
that the compensator removes, after the fault starts.

The weak spot (the compensator without ``v2``) is read off runs already made:
the K_b sweep without ``v2`` (sine) and the ablation's ``use_robust=False``
variant (both references), each with :func:`pwlcomp.simulate`'s bounded-ness
check (``benchmarks/weak_spot_map.py`` maps it further).

Simulation count (paper's configuration): 8 main runs (2 references × 4
modes), 6 NN runs for the K_b sweeps (full design and without ``v2``), 5 NN
runs for the ablation, at most 2 × 9 cheap pwl runs for the gain-scale
bisection, 18 fault runs (3 faults × 2 references × linear, pwl, nn) and the
beyond-the-paper actuators.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np

from ..analysis.theorem import eq49_bound, theorem2
from ..errors import PwlcompWarning, SimulationError
from ..loops.continuous import PAPER_MODES
from ..params.paper import PaperConfig, as_config
from ..signals.faults import ActuatorChange, MeasurementNoise, StepDisturbance
from ..signals.references import make_reference
from ..simulation.driver import resolve_backend, simulate
from ..simulation.fused.continuous import warm_up
from ..simulation.guard import check_method
from ..studies.measure import metrics, pi_gain_match, ratio, rms, scaled_pi
from ..studies.plots import output
from ..studies.pool import end_workers, local_pool, map_jobs
from .beyond import runs as beyond_runs
from .beyond import study as beyond_study
from .claims import Evidence, check_claims, unmeasurable
from .settings import (
    EDGE_SKIP,
    FAULT_NOISE,
    FAULT_STEP,
    FAULT_TIME,
    FAULT_WEAR,
    GROWTH,
    KB_FACTORS,
    RECOVERY_TARGET,
    REFERENCES,
    SCALE_RANGE,
    SCALE_STEPS,
)

__all__ = ["Reproduction", "reproduce", "fault_scenarios"]

@dataclass
class Reproduction:
    """Everything :func:`reproduce` measured (see :func:`write_reproduction`).

    :func:`reproduce` makes it; its fields are plain data except the
    responses. The fields are also its attributes.

    Parameters
    ----------
    config : PaperConfig
        The configuration of the main runs.
    duration : float
        Length of every run (s).
    backend : str
        The simulation backend used.
    method : str
        The solver used: ``"auto"`` (each backend's own, :func:`pwlcomp.simulate`)
        or a ``solve_ivp`` method.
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
        :func:`pwlcomp.analysis.theorem.theorem2` of the configuration.
    claims : list of dict
        ``{"id", "claim", "paper", "criterion", "measured", "holds"}``.
    simulations : int
        Number of simulations run.
    seconds : float
        Wall-clock time of :func:`reproduce`.
    faults : list of dict
        Per fault and reference (see :func:`fault_scenarios`): bounded-ness,
        deviations from the same-fault linear loop, recovery.
    weak_spot : list of dict
        The compensator without ``v2``: per K_b and reference, the ratio to
        PI alone and the bounded-ness verdict.
    fault_responses : dict
        ``(fault, reference, mode) -> TimeResponseData`` of the fault runs.
    beyond : dict
        :func:`pwlcomp.reproduction.beyond.study` on the configuration's loop:
        dead zone, backlash and saturation instead of the configured actuator.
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
    method: str = "auto"


class _Runner:
    """Runs (and remembers) simulations, and reports progress.

    :meth:`prefetch` runs a list of them first, on an executor (both cores);
    the sections then find them in the cache. A run that failed is
    remembered as its error, raised again where it is asked for.
    """

    def __init__(self, duration, backend, progress, method="auto"):
        self.duration, self.backend, self.progress = duration, backend, progress
        self.method = method
        self.cache: dict = {}
        self.count = 0
        self.t0 = time.perf_counter()

    @staticmethod
    def key(cfg, mode, ref, faults):
        return (cfg, mode, ref, tuple(sorted(faults.items())))

    def _report(self, mode, ref, what, seconds):
        self.count += 1
        if self.progress is not None:
            self.progress(
                f"run {self.count:2d}: {mode:7s} {ref:6s} {what} "
                f"({seconds:.1f} s, total {time.perf_counter() - self.t0:.0f} s)"
            )

    def prefetch(self, planned, executor) -> None:
        """Run ``planned`` (``(cfg, mode, ref, what, faults)`` each) into the cache."""
        todo, seen = [], set()
        for cfg, mode, ref, what, faults in planned:
            key = self.key(cfg, mode, ref, faults)
            if key not in self.cache and key not in seen:
                seen.add(key)
                todo.append((key, what))
        jobs = [(key, self.duration, self.backend, self.method) for key, _ in todo]

        def done(i, result):
            (_, mode, ref, _), what = todo[i]
            self.cache[todo[i][0]] = result[0]
            self._report(mode, ref, what, result[1])
            if isinstance(result[0], SimulationError) and what != "(beyond the paper)":
                raise _Failed(result[0])  # reproduce needs every such run: stop here

        try:
            map_jobs(_simulate_job, jobs, executor=executor, on_result=done)
        except _Failed as failed:  # not the other runs too (each can spend its step
            raise failed.error from None  # budget: 216 s where one run showed it in 3)

    def __call__(self, cfg, mode, ref, what, **faults):
        key = self.key(cfg, mode, ref, faults)
        if key not in self.cache:
            result, seconds = _simulate_job((key, self.duration, self.backend,
                                              self.method))
            self.cache[key] = result
            self._report(mode, ref, what, seconds)
        result = self.cache[key]
        if isinstance(result, SimulationError):
            raise result
        return result


class _Failed(Exception):
    """A prefetched run that :func:`reproduce` cannot do without failed."""

    def __init__(self, error):
        super().__init__(str(error))
        self.error = error


def _simulate_job(job):
    """``(response or SimulationError, seconds)`` of one run (a top-level function,
    for process pools)."""
    (cfg, mode, ref, faults), duration, backend, method = job
    t1 = time.perf_counter()
    try:
        # the bounded-ness verdict is recorded (resp.bounded) and reported
        out = simulate(cfg, mode, ref, duration, backend=backend, method=method,
                       on_unbounded="ignore", **dict(faults))
    except SimulationError as exc:
        out = exc
    return out, time.perf_counter() - t1


def _planned_runs(cfg, duration):
    """Every run of :func:`reproduce` that does not wait for another run's result
    (all but the gain-scale bisection): ``(cfg, mode, ref, what, faults)``."""
    plan = [(cfg, mode, ref, "(main)", {}) for ref in REFERENCES
            for mode in ("linear", *PAPER_MODES)]
    plan += [(sub, "nn", "sine", f"(K_b = {Kb:g}, {design})", {})
             for design, Kb, sub in _kb_designs(cfg)]
    plan += [(sub, "nn", ref, "(ablation)", {}) for ref in REFERENCES
             for _, sub in _ablation_variants(cfg)]
    plan += [(cfg, m, ref, f"({sc['fault']})", sc["kwargs"])
             for sc in fault_scenarios(cfg, duration) for ref in REFERENCES
             for m in ("linear", "pwl", "nn")]
    plan += [(c, mode, ref, "(beyond the paper)", {})
             for c, mode, ref in beyond_runs(cfg, references=("sine",))]
    # the slowest first (sensor noise: a segment per noise sample), so that the
    # workers finish together
    return sorted(plan, key=lambda r: "noise" not in r[4])


def _ss_mask(resp, ref) -> np.ndarray:
    """Last half of the run, without the first EDGE_SKIP s after each jump."""
    t = np.asarray(resp.time, dtype=float)
    keep = t >= 0.5 * t[-1]
    for b in make_reference(ref).breaks(t[-1] + 1e-9):
        keep &= ~((t >= b - 1e-9) & (t < b + EDGE_SKIP))
    if not keep.any():  # pragma: no cover - only for absurdly short runs
        keep = t >= 0.5 * t[-1]
    return keep


def _row(resp, base, ref, mode) -> dict:
    """Full-run :func:`metrics` plus the steady-state (``*_ss``) figures."""
    row = {"reference": ref, "mode": mode}
    row.update(metrics(resp, base))
    half = metrics(resp, base, t_min=0.5 * float(resp.time[-1]))
    row["rms_actuator_deviation_last_half"] = half["rms_actuator_deviation"]
    k = _ss_mask(resp, ref)
    row["rms_error_ss"] = rms(output(resp, "e")[k])
    row["rms_deviation_ss"] = rms((output(resp, "w") - output(base, "w"))[k])
    row["rms_actuator_deviation_ss"] = rms((output(resp, "T") - output(base, "T"))[k])
    row["max_T_tilde_ss"] = float(np.max(np.abs(output(resp, "T_des") - output(resp, "T"))[k]))
    row["max_abs_T"] = float(np.max(np.abs(output(resp, "T"))))
    return row


def _replace(cfg, part, **changes):
    return dataclasses.replace(cfg, **{part: dataclasses.replace(getattr(cfg, part), **changes)})


def reproduce(
    config: PaperConfig | None = None,
    *,
    duration: float = 20.0,
    backend: str | None = None,
    method: str = "auto",
    progress: Callable[[str], None] | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
) -> Reproduction:
    """Run the paper's simulations and check its claims.

    Parameters
    ----------
    config : PaperConfig, optional
        The configuration (the paper's by default).
    duration : float
        Length of every run in seconds (the paper's figures: 20 s).
    backend : {None, 'auto', 'blocks', 'fused'}
        Simulation backend (see :func:`pwlcomp.simulation.driver.resolve_backend`).
    method : str
        The solver of every run (:func:`pwlcomp.simulate`): ``"auto"`` (the
        fused backend's compiled BDF, LSODA for the blocks) or a ``solve_ivp``
        method.
    progress : callable, optional
        Called with one line of text after each simulation.
    executor : concurrent.futures.Executor, optional
        Where the runs go (every run that does not wait for another's result;
        the gain-scale bisection runs here). By default a process pool of
        ``workers``.
    workers : int, optional
        Processes for the default pool: every available core by default; 1
        runs everything in this process. Ignored with ``executor``.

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
    cfg = as_config(config)
    backend = resolve_backend(backend)
    run = _Runner(duration, backend, progress, check_method(method))
    planned = _planned_runs(cfg, float(duration))
    if executor is not None:
        run.prefetch(planned, executor)
    else:
        if backend == "fused":
            warm_up(progress)  # compiled (or loaded) once, here: forked workers inherit it
        pool = local_pool(workers)
        if pool is None:
            run.prefetch(planned, None)
        else:
            with pool:
                try:
                    run.prefetch(planned, pool)
                except SimulationError:  # a needed run failed: the rest are not waited for
                    end_workers(pool)
                    raise
    responses, runs = _main_runs(cfg, run)                  # Figs. 6-8
    by = {(r["reference"], r["mode"]): r for r in runs}
    th2 = theorem2(cfg)
    kb_sweep = _kb_sweep(cfg, th2, responses, by, run)      # Theorem 2 (sine)
    ablation = _ablation(cfg, responses, by, run)
    weak_spot = _weak_spot(cfg, kb_sweep, ablation)         # from the runs above
    faults, fault_responses = _faults(cfg, float(duration), by, responses, run)
    # the PI gain the uncompensated loop needs
    gain_scale = [_gain_scale(cfg, ref, by[ref, "nn"]["rms_error"], by[ref, "pwl"]["rms_error"],
                              run) for ref in REFERENCES]
    # beyond the paper: other actuators in the same loop (sine)
    beyond = beyond_study(cfg, duration, references=("sine",),
                          run=lambda c, mode, ref: run(c, mode, ref, "(beyond the paper)"))
    claims = check_claims(Evidence(by, kb_sweep, gain_scale, th2, cfg.actuator))
    _warn_not_judged(duration, claims, faults)
    return Reproduction(
        config=cfg, duration=float(duration), backend=backend, responses=responses,
        runs=runs, kb_sweep=kb_sweep, gain_scale=gain_scale, ablation=ablation,
        theorem2=th2, claims=claims, simulations=run.count,
        seconds=time.perf_counter() - t_start, faults=faults, weak_spot=weak_spot,
        fault_responses=fault_responses, beyond=beyond, method=method,
    )


def _warn_not_judged(duration, claims, faults) -> None:
    """One warning (one line on the command line) when verdicts could not be given."""
    claims_out = [c for c in claims if c["holds"] is None]
    faults_out = [r for r in faults if r["holds"] is None]
    if not (claims_out or faults_out):
        return
    why = (claims_out or faults_out)[0]["not_judged"]
    warnings.warn(f"{duration:g} s runs: {len(claims_out)} of {len(claims)} claims and "
                  f"{len(faults_out)} of {len(faults)} fault runs are not judged (marked so "
                  f"in report.md and metrics.json): {why}", PwlcompWarning, stacklevel=3)


def _main_runs(cfg, run):
    """The paper's runs (every mode, both references) and their rows."""
    responses, runs = {}, []
    for ref in REFERENCES:
        base = run(cfg, "linear", ref, "(main)")
        for mode in PAPER_MODES:
            resp = run(cfg, mode, ref, "(main)")
            responses[ref, mode] = resp
            runs.append(_row(resp, base, ref, mode))
    return responses, runs


def _kb_designs(cfg):
    """``(design, Kb, config)`` of the K_b sweep: :data:`KB_FACTORS`, with and without v2."""
    for design, extra in (("full", {}), ("without v2", {"use_robust": False})):
        for f in KB_FACTORS:
            Kb = cfg.compensator.Kb * f
            yield design, Kb, _replace(cfg, "compensator", Kb=Kb, **extra)


def _kb_sweep(cfg, th2, responses, by, run):
    """NN runs (sine) over :data:`KB_FACTORS`, with and without v2, and the Eq. (49) bound."""
    c = th2["constants"]
    rows = []
    for design, Kb, sub in _kb_designs(cfg):
        resp = run(sub, "nn", "sine", f"(K_b = {Kb:g}, {design})")
        row = _row(resp, responses["sine", "linear"], "sine", "nn")
        rows.append({
            "design": design, "Kb": Kb, "reference": "sine",
            "max_T_tilde_ss": row["max_T_tilde_ss"],
            "rms_deviation": row["rms_deviation"],
            "eq49_bound": (eq49_bound(Kb, k=c["k"], ZM=c["Z_M"], C0=c["C0"], C1=c["C1"])
                           if c["k"] > 0 else float("inf")),
            **_boundedness(resp, responses["sine", "linear"]),
            "ratio_to_pwl": _ratio_to_pwl(row["rms_deviation"], by, "sine"),
        })
    return rows


def _ablation_variants(cfg):
    """``(name, config)`` of each variant of the compensator in the ablation."""
    gain_alt = 1.0 if cfg.filter.gain != 1.0 else cfg.filter.pole
    return (
        ("full compensator", cfg),
        ("without the NN term (use_nn=False)", _replace(cfg, "compensator", use_nn=False)),
        ("without v2 (use_robust=False)", _replace(cfg, "compensator", use_robust=False)),
        (f"filter gain {gain_alt:g} (instead of {cfg.filter.gain:g})",
         _replace(cfg, "filter", gain=gain_alt)),
    )


def _ablation(cfg, responses, by, run):
    """What each part of the compensator contributes: one NN run per variant and reference."""
    rows = []
    for ref in REFERENCES:
        for name, sub in _ablation_variants(cfg):
            resp = run(sub, "nn", ref, "(ablation)")
            row = _row(resp, responses[ref, "linear"], ref, "nn")
            row["variant"] = name
            row["deviation_ratio_to_pwl"] = _ratio_to_pwl(row["rms_deviation"], by, ref)
            row.update(_boundedness(resp, responses[ref, "linear"]))
            rows.append(row)
    return rows


def _ratio_to_pwl(deviation, by, ref):
    """``deviation`` over PI-alone's; ``None`` when PI alone's is not measurable."""
    if unmeasurable(by, [ref]):
        return None
    return ratio(deviation, by[ref, "pwl"]["rms_deviation"])


def _weak_spot(cfg, kb_sweep, ablation):
    """The compensator without v2, read off the K_b sweep (sine) and the ablation."""
    keys = ("bounded", "bound_ratio", "growing")
    rows = [{"Kb": r["Kb"], "reference": "sine", "ratio_to_pwl": r["ratio_to_pwl"],
             **{k: r[k] for k in keys}}
            for r in kb_sweep if r["design"] == "without v2"]
    rows += [{"Kb": cfg.compensator.Kb, "reference": r["reference"],
              "ratio_to_pwl": r["deviation_ratio_to_pwl"], **{k: r[k] for k in keys}}
             for r in ablation if "use_robust=False" in r["variant"]
             and r["reference"] != "sine"]
    return rows


def _verdict_of(resp) -> bool | None:
    """simulate's bounded-ness verdict: True, False, or None (the bound was unknown)."""
    return None if resp.bounded is None else bool(resp.bounded)


def _boundedness(resp, base) -> dict:
    """simulate's verdict (``bounded``, ``max|w|`` over the linear bound) and growth."""
    t = np.asarray(resp.time, dtype=float)
    dev = np.abs(output(resp, "w") - output(base, "w"))
    q2 = dev[(t >= 0.25 * t[-1]) & (t < 0.5 * t[-1])]
    q4 = dev[t >= 0.75 * t[-1]]
    growing = bool(q2.size and q4.size and q4.max() > GROWTH * max(q2.max(), 1e-12))
    return {"bounded": _verdict_of(resp), "growing": growing,
            "bound_ratio": ratio(resp.max_abs_w, resp.w_bound)}


def fault_scenarios(config: PaperConfig, duration: float) -> list[dict]:
    """The report's faults: name, description, start time and ``simulate`` keywords.

    A step of :data:`~.settings.FAULT_STEP` N·m and actuator wear (slopes ×
    :data:`~.settings.FAULT_WEAR`) start at ``FAULT_TIME * duration``; sensor
    noise (:data:`~.settings.FAULT_NOISE`) runs throughout. Wear is left out for
    actuators that :meth:`ActuatorChange.scaled <pwlcomp.ActuatorChange.scaled>`
    cannot scale (dead zone, saturation).

    Parameters
    ----------
    config : PaperConfig
        The configuration (its actuator decides whether wear applies).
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
         "kwargs": {"noise": MeasurementNoise(n["w_std"], n["T_std"], int(n["seed"]),
                                              n["sample_time"])}},
    ]
    try:
        wear = ActuatorChange.scaled(config.actuator, t_f, FAULT_WEAR)
    except TypeError:  # the actuator cannot be scaled (dead zone, saturation)
        return out
    out.append({"fault": "actuator wear", "t_fault": t_f,
                "description": f"every actuator slope × {FAULT_WEAR:g} from t = {t_f:g} s",
                "kwargs": {"actuator_change": wear}})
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
            dev = {m: rms((output(r[m], "w") - output(lin, "w"))[after]) for m in ("pwl", "nn")}
            effect = rms((output(lin, "w") - output(responses[ref, "linear"], "w"))[after])
            nn = r["nn"]
            why = unmeasurable({(ref, "pwl"): {"rms_deviation": dev["pwl"]}}, [ref],
                               cfg.actuator)
            nominal = unmeasurable(by, [ref], cfg.actuator)
            row = {
                "fault": sc["fault"], "description": sc["description"], "reference": ref,
                "t_fault": sc["t_fault"],
                "rms_deviation_pwl": dev["pwl"], "rms_deviation_nn": dev["nn"],
                "recovery": None if why else 1.0 - ratio(dev["nn"], dev["pwl"]),
                "fault_effect_on_linear": effect,
                "nominal_recovery": None if nominal else 1.0 - ratio(
                    by[ref, "nn"]["rms_deviation"], by[ref, "pwl"]["rms_deviation"]),
                "bounded_nn": _verdict_of(nn), "bounded_pwl": _verdict_of(r["pwl"]),
                "bound_ratio_nn": ratio(nn.max_abs_w, nn.w_bound),
                "max_abs_state_nn": float(np.max(np.abs(np.asarray(nn.states)))),
            }
            if why and row["bounded_nn"]:  # a runaway is a verdict however short the run
                row["holds"], row["not_judged"] = None, f"under the fault, {why}"
            else:
                row["holds"] = row["bounded_nn"] is not False and (
                    why is None and row["recovery"] >= RECOVERY_TARGET)
                row["not_judged"] = None
            rows.append(row)
    return rows, resps


def _gain_scale(cfg, ref, target, at_one, run) -> dict:
    """Smallest scale c of (Kp, Ki) with rms_error(pwl, c) <= target (bisection)."""
    lo, hi = SCALE_RANGE

    def err(s):
        return metrics(run(scaled_pi(cfg, s), "pwl", ref, f"(gain scale {s:.3g})"))["rms_error"]

    out = {"reference": ref, "target_rms_error": target, "rms_error_at_1": at_one,
           "range": [lo, hi]}
    out.update(pi_gain_match(err, target, at_one, lo, hi, SCALE_STEPS))
    return out
