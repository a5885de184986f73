"""Many runs at once: parameter sweeps and Monte Carlo robustness checks.

Each config is simulated in the requested mode and in mode ``"linear"`` (its
own ideal-actuator loop), and :func:`pwlcomp.metrics` compares the two. The
runs go to any :class:`concurrent.futures.Executor`: a
``ProcessPoolExecutor`` locally, ``dask.distributed.Client(...).get_executor()``
on a cluster, or none (in this process). A run is deterministic (the NN's
initial weights come from the config's seed), so the results are the same
whatever the executor, and they come back in the order of the configs.

The worker is the top-level function :func:`run_config` and every argument is
plain data (frozen dataclasses, strings, floats), so it pickles.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor
from dataclasses import replace

import numpy as np

from .. import _validate as _v
from ..errors import SimulationError
from ..loops.continuous import check_mode
from ..nonlinearity import PiecewiseLinear, relative_factors
from ..params.compensators import AdaptiveInverseParams, CompensatorParams, TorqueLoopParams
from ..params.loop import PlantParams
from ..params.paper import PaperConfig, as_config
from ..simulation.driver import simulate
from .measure import metrics, ratio
from .pool import map_jobs

__all__ = [
    "sweep",
    "run_config",
    "monte_carlo",
    "draw_configs",
    "summarize",
    "random_configs",
    "RANDOM_SEED",
]

_METRIC_KEYS = ("rms_error", "max_error", "rms_deviation", "max_deviation",
                "rms_actuator_deviation")


def run_config(config: PaperConfig, modes: Sequence[str], reference, duration: float,
               simulate_kwargs: dict, t_min: float | None = None,
               errors: str = "raise", baseline=None) -> dict[str, dict]:
    """Simulate ``config`` in mode linear and in each of ``modes``; the metrics.

    Returns ``{mode: metrics(run, linear_run)}``. With ``errors="record"`` a
    run that fails with :class:`~pwlcomp.SimulationError` gives NaN metrics
    and its message under ``"error"`` instead of raising. This is the worker
    of :func:`sweep` (a top-level function, so that it pickles).

    Parameters
    ----------
    config : PaperConfig
        The configuration.
    modes : sequence of str
        The modes to compare with its mode-linear run.
    reference : str, Reference or callable
        As in :func:`pwlcomp.simulate`.
    duration : float
        Simulated seconds per run.
    simulate_kwargs : dict
        Keywords for every :func:`pwlcomp.simulate` call (a plain dict here,
        not ``**``: this function is called with positional data).
    t_min : float, optional
        Passed to :func:`pwlcomp.metrics`.
    errors : {'raise', 'record'}
        What a :class:`~pwlcomp.SimulationError` does: propagate, or become a
        row of NaN metrics with an ``"error"`` message. If the linear
        baseline fails, every mode fails with its error.
    baseline : TimeResponseData or SimulationError, optional
        The config's mode-linear run (or how it failed), if already made
        (:func:`sweep` shares one among configs with the same linear loop).

    Returns
    -------
    dict of str to dict
        ``{mode: metrics}`` for each of ``modes``.

    Raises
    ------
    SimulationError
        If a run fails and ``errors == 'raise'``.
    """
    def failed(exc):
        if errors != "record":
            raise exc
        return dict.fromkeys(_METRIC_KEYS, math.nan) | {"error": str(exc)}

    base = baseline if baseline is not None else _linear_run(
        (config, reference, duration, simulate_kwargs))
    if isinstance(base, SimulationError):   # no baseline: every mode of this config fails
        return {mode: failed(base) for mode in modes}
    out = {}
    for mode in modes:
        try:
            run = simulate(config, mode, reference, duration, **simulate_kwargs, states=False)
        except SimulationError as exc:
            out[mode] = failed(exc)
            continue
        out[mode] = metrics(run, base, t_min=t_min)
    return out


def _run_config_job(job):
    config, args, baseline = job
    return run_config(config, *args, baseline=baseline)


def _linear_run(job):
    """The mode-linear run of ``(config, reference, duration, simulate_kwargs)``, or
    its SimulationError (a top-level function, for process pools)."""
    config, reference, duration, simulate_kwargs = job
    try:
        return simulate(config, "linear", reference, duration, **simulate_kwargs,
                        states=False)
    except SimulationError as exc:
        return exc


def _linear_loop_key(config: PaperConfig) -> PaperConfig:
    """Configs with the same key have the same linear loop: mode linear reads neither
    the compensator's nor the rivals' settings (tested bit for bit)."""
    return replace(config, compensator=CompensatorParams(), torque_loop=TorqueLoopParams(),
                   adaptive_inverse=AdaptiveInverseParams())


def _map(configs, modes, reference, duration, simulate_kwargs, t_min, errors, executor,
         progress, desc):
    """``run_config`` over the configs, in order, serially or on ``executor``.

    When configs share a linear loop (a sweep of the compensator's gains, an
    ablation), it is simulated once, first, and handed to each of them.
    """
    configs = _check_configs(configs)
    if executor is not None:  # load the compiled loops here, once: forked workers inherit
        _warm_up(configs)    # them (each would load them itself, a few tenths of a second)
    args = (tuple(modes), reference, duration, dict(simulate_kwargs), t_min, errors)
    keys = [_linear_loop_key(c) for c in configs]
    unique = list(dict.fromkeys(keys))
    baselines = [None] * len(configs)
    if len(unique) < len(configs):
        first = {k: configs[keys.index(k)] for k in unique}
        runs = map_jobs(_linear_run, [(first[k], reference, duration, dict(simulate_kwargs))
                                      for k in unique], executor=executor)
        by_key = dict(zip(unique, runs, strict=True))
        baselines = [by_key[k] for k in keys]
    jobs = [(c, args, b) for c, b in zip(configs, baselines, strict=True)]
    return map_jobs(_run_config_job, jobs, executor=executor, progress=progress, desc=desc)


def _warm_up(configs) -> None:
    """Load the compiled loops the configs will run (from numba's cache) in this process."""
    from ..simulation.fused.continuous import warm_up  # noqa: PLC0415
    from ..simulation.fused.sampled import warm_up_sampled  # noqa: PLC0415

    kinds = {c.sampling is None for c in configs}
    if True in kinds:
        warm_up()
    if False in kinds:
        warm_up_sampled()


def sweep(
    configs: Iterable[PaperConfig],
    *,
    mode: str = "nn",
    reference="sine",
    duration: float = 20.0,
    executor: Executor | None = None,
    progress: bool = True,
    t_min: float | None = None,
    errors: str = "raise",
    **simulate_kwargs,
) -> list[dict]:
    """Simulate every config in ``mode``; one metrics dict per config, in order.

    Parameters
    ----------
    configs : iterable of PaperConfig
        The configurations (e.g. ``dataclasses.replace`` of one over a grid).
    mode : str
        One of :data:`pwlcomp.MODES` (the paper's four and the two rivals).
        The loop to run; each config is compared with its own mode-linear run.
    reference : 'sine', 'square' or Reference
        As in :func:`pwlcomp.simulate` (on a process pool it must pickle: a
        lambda does not, a module-level function does).
    duration : float
        Simulated seconds per run.
    executor : concurrent.futures.Executor, optional
        Where the runs go: ``ProcessPoolExecutor(n)``, or
        ``dask.distributed.Client(...).get_executor()``. ``None``: this process.
    progress : bool
        Show a tqdm progress bar (silently none if tqdm is not installed).
    t_min : float, optional
        Passed to :func:`pwlcomp.metrics` (only samples with ``t >= t_min``).
    errors : {'raise', 'record'}
        ``'record'``: a failed run gives NaN metrics and an ``"error"`` message
        instead of stopping the sweep.
    **simulate_kwargs
        Any keyword of :func:`pwlcomp.simulate` (``backend``, ``rtol``, ...) but
        ``states``: the runs keep their outputs only, since only their metrics are kept.

    Returns
    -------
    list of dict
        ``metrics(run, linear_run)`` per config: ``rms_error``, ``max_error``,
        ``rms_deviation``, ``max_deviation``, ``rms_actuator_deviation``.

    Raises
    ------
    TypeError, ValueError
        For a bad argument of the sweep (checked before any run starts); a bad
        ``simulate`` keyword raises from the first run.
    SimulationError
        If a run fails and ``errors == 'raise'``.

    Examples
    --------
    >>> from dataclasses import replace
    >>> cfg = PaperConfig()
    >>> grid = [replace(cfg, pi=replace(cfg.pi, Kp=kp)) for kp in (0.3, 0.6)]
    >>> out = sweep(grid, mode="nn", duration=2.0, progress=False)
    >>> len(out), sorted(out[0])[:2]
    (2, ['max_deviation', 'max_error'])
    """
    check_mode(mode)
    _check_common(duration, errors, simulate_kwargs, progress)
    per_config = _map(configs, (mode,), reference, duration, simulate_kwargs, t_min,
                      errors, executor, progress, f"sweep {mode}")
    return [r[mode] for r in per_config]


def _check_configs(configs) -> list:
    """A sequence of PaperConfig, as a list (a bare config or a number is refused)."""
    if isinstance(configs, (PaperConfig, str, bytes)) or not hasattr(configs, "__iter__"):
        raise TypeError(f"configs must be a sequence of PaperConfig, got {configs!r}")
    configs = list(configs)
    for i, c in enumerate(configs):
        if not isinstance(c, PaperConfig):
            raise TypeError(f"configs[{i}] must be a PaperConfig, got {c!r}")
    return configs


def _check_common(duration, errors, simulate_kwargs, progress=True):
    _v.real("duration", duration, positive=True)
    _v.boolean("progress", progress)
    if errors not in ("raise", "record"):
        raise ValueError(f"errors must be 'raise' or 'record', got {errors!r}")
    # (states too: the runs keep their outputs only, since only their metrics are kept)
    for key in ("config", "mode", "reference", "duration", "states"):
        if key in simulate_kwargs:
            raise TypeError(f"{key!r} is set per run by the sweep, not in **simulate_kwargs")


# --------------------------------------------------------------------------
# Monte Carlo
# --------------------------------------------------------------------------
def _spread(name, value) -> float:
    s = _v.real(name, value, nonnegative=True)
    if not s < 1:
        raise ValueError(f"{name} must be < 1 (a relative spread), got {value!r}")
    return s


def draw_configs(config: PaperConfig | None = None, n: int = 100, *, spread_M=0.2,
                 spread_B=0.2, spread_slopes=0.2, spread_breakpoints=0.2,
                 seed: int = 0) -> list[PaperConfig]:
    """``n`` configs around ``config``: plant ``M, B`` and the actuator drawn.

    Each of ``M``, ``B``, every slope and every breakpoint is multiplied by its
    own factor ``1 + spread * U[-1, 1]`` (spreads in ``[0, 1)``), from
    ``numpy.random.default_rng(seed)``; the PI, filter and compensator are
    kept. Same seed, same draws. The actuator is drawn by its
    :meth:`~pwlcomp.Nonlinearity.perturbed` (a backlash's width plays the
    part of the breakpoints; a saturation has no slope to draw).

    Parameters
    ----------
    config : PaperConfig, optional
        The nominal configuration; the paper's by default.
    n : int
        Number of draws, ``>= 1``.
    spread_M, spread_B : float
        Relative half-widths of the factors on ``M`` and ``B``, in ``[0, 1)``.
    spread_slopes, spread_breakpoints : float
        Relative half-widths of the factors on the actuator's slopes and
        breakpoints, in ``[0, 1)``.
    seed : int
        Seed of the draws, ``>= 0``.

    Returns
    -------
    list of PaperConfig
        ``n`` configurations, in the order drawn.

    Raises
    ------
    TypeError, ValueError
        For an argument of the wrong type or out of range, or an actuator that
        does not support draws (or whose breakpoints a spread this wide cannot
        keep in order).

    Examples
    --------
    >>> configs = draw_configs(n=2, seed=1)
    >>> len(configs), configs == draw_configs(n=2, seed=1), configs[0].pi == PaperConfig().pi
    (2, True, True)
    """
    cfg = as_config(config)
    n = _v.integer("n", n, minimum=1)
    sM, sB = _spread("spread_M", spread_M), _spread("spread_B", spread_B)
    sS = _spread("spread_slopes", spread_slopes)
    sb = _spread("spread_breakpoints", spread_breakpoints)
    seed = _v.integer("seed", seed, minimum=0)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        # the order of the draws is fixed: same seed, same configs
        fM, fB = relative_factors(rng, sM, 1)[0], relative_factors(rng, sB, 1)[0]
        plant = replace(cfg.plant, M=float(cfg.plant.M * fM), B=float(cfg.plant.B * fB))
        act = cfg.actuator.perturbed(rng, sS, sb)
        out.append(replace(cfg, plant=plant, actuator=act))
    return out


#: the seed of the reliability suite's 20 random loops (tests, ``pwlcomp bench``)
RANDOM_SEED = 20240607


def random_configs(n: int = 20, seed: int = RANDOM_SEED) -> list[PaperConfig]:
    """``n`` random plants and actuators around the paper's loop (the reliability suite's).

    Plant ``M`` uniform in [0.005, 0.05] (the paper's 0.015 / 3 to x 3.3), ``B``
    in [0.3, 2] (tutorial 03's lightly damped 0.4 to twice the paper's 0.951);
    2 to 6 breakpoints uniform in ±1.2 B, at least 0.04 B apart (the sine's
    demand ``T_des`` is about ±B, so they all lie where the loop operates);
    slopes uniform in [0.3, 3]; the paper's PI, filter and compensator.

    Parameters
    ----------
    n : int
        How many.
    seed : int
        Seed of ``numpy.random.default_rng``; the same seed gives the same loops.

    Returns
    -------
    list of PaperConfig
    """
    n = _v.integer("n", n, minimum=1)
    rng = np.random.default_rng(_v.integer("seed", seed, minimum=0))
    out = []
    for _ in range(n):
        M, B = float(rng.uniform(0.005, 0.05)), float(rng.uniform(0.3, 2.0))
        k = int(rng.integers(2, 7))
        while True:
            b = np.sort(rng.uniform(-1.2 * B, 1.2 * B, k))
            if np.all(np.diff(b) >= 0.04 * B):
                break
        slopes = rng.uniform(0.3, 3.0, k + 1)
        act = PiecewiseLinear(tuple(map(float, b)), tuple(map(float, slopes)))
        out.append(replace(PaperConfig(), plant=PlantParams(M=M, B=B), actuator=act))
    return out


def monte_carlo(
    config: PaperConfig | None = None,
    n: int = 100,
    *,
    spread_M: float = 0.2,
    spread_B: float = 0.2,
    spread_slopes: float = 0.2,
    spread_breakpoints: float = 0.2,
    seed: int = 0,
    mode: str = "nn",
    reference="sine",
    duration: float = 20.0,
    bound: float = 1.0,
    executor: Executor | None = None,
    progress: bool = True,
    t_min: float | None = None,
    **simulate_kwargs,
) -> tuple[list[dict], dict]:
    """Robustness of the compensation over plant and actuator uncertainty.

    Draws ``n`` configs with :func:`draw_configs`, runs each in modes linear,
    pwl and ``mode`` (the NN by default; on ``executor``, see :func:`sweep`)
    and compares ``mode`` with pwl.

    Parameters
    ----------
    config : PaperConfig, optional
        The nominal configuration; the paper's by default.
    n : int
        Number of draws.
    spread_M, spread_B, spread_slopes, spread_breakpoints : float
        Relative half-widths in ``[0, 1)`` of the uniform factors.
    seed : int
        Seed of the draws.
    mode : str
        The compensated loop (one of :data:`pwlcomp.MODES`; ``'nn'``, or a
        rival such as ``'torque_loop'``).
    reference : 'sine', 'square' or Reference
        As in :func:`sweep`.
    duration : float
        Simulated seconds per run.
    bound : float
        A draw is *bounded* when its ``mode`` run finishes and ``max |w - w_linear|``
        stays ``<= bound`` (default 1.0, the amplitude of the default
        references: a deviation that large means the tracking is lost).
    executor : concurrent.futures.Executor, optional
        Where the runs go (see :func:`sweep`); ``None``: this process.
    progress : bool
        Show a tqdm progress bar.
    t_min : float, optional
        Passed to :func:`pwlcomp.metrics`.
    **simulate_kwargs
        Any keyword of :func:`pwlcomp.simulate` (``backend``, ``rtol``, ...) but
        ``states``: the runs keep their outputs only, since only their metrics are kept.
        A failed run never stops the study: it is a draw that is not bounded,
        with its ``error``.

    Returns
    -------
    table : list of dict
        One row per draw: ``index``, ``M``, ``B``, ``actuator`` (its
        ``to_dict()``), ``pwl_*`` and ``<mode>_*`` metrics (``nn_*`` by
        default), ``ratio`` (``mode`` over pwl rms deviation), ``bounded`` and
        ``error`` (None or the failure).
    summary : dict
        ``n``, ``n_bounded``, ``fraction_bounded``, and ``median_ratio`` and
        ``p95_ratio`` over the bounded draws (NaN if there are none).

    Raises
    ------
    TypeError, ValueError
        For a bad argument (checked before any run starts).

    Examples
    --------
    >>> table, summary = monte_carlo(n=2, duration=2.0, progress=False)
    >>> len(table), sorted(summary)[:3]
    (2, ['fraction_bounded', 'median_ratio', 'n'])
    """
    bound = _v.real("bound", bound, positive=True)
    check_mode(mode)
    _check_common(duration, "record", simulate_kwargs, progress)
    configs = draw_configs(config, n, spread_M=spread_M, spread_B=spread_B,
                           spread_slopes=spread_slopes,
                           spread_breakpoints=spread_breakpoints, seed=seed)
    runs = _map(configs, tuple(dict.fromkeys(("pwl", mode))), reference, duration,
                simulate_kwargs, t_min, "record", executor, progress, "monte carlo")
    table = []
    for i, (c, r) in enumerate(zip(configs, runs, strict=True)):
        pwl, nn = r["pwl"], r[mode]
        error = nn.get("error") or pwl.get("error")
        bounded = error is None and nn["max_deviation"] <= bound
        row = {"index": i, "M": c.plant.M, "B": c.plant.B, "actuator": c.actuator.to_dict()}
        row |= {f"pwl_{k}": pwl[k] for k in _METRIC_KEYS}
        row |= {f"{mode}_{k}": nn[k] for k in _METRIC_KEYS}
        row["ratio"] = ratio(nn["rms_deviation"], pwl["rms_deviation"])
        row["bounded"] = bool(bounded)
        row["error"] = error
        table.append(row)
    return table, summarize(table)


def summarize(table: Sequence[dict]) -> dict:
    """Median and 95th percentile of ``ratio`` over bounded rows; fraction bounded.

    Parameters
    ----------
    table : sequence of dict
        Rows with ``ratio`` (float) and ``bounded`` (bool), as
        :func:`monte_carlo` makes them.

    Returns
    -------
    dict
        ``n``, ``n_bounded``, ``fraction_bounded`` (NaN for an empty table),
        ``median_ratio`` and ``p95_ratio`` over the bounded rows with a finite
        ratio (NaN if there are none).

    Examples
    --------
    >>> summarize([{"ratio": 0.1, "bounded": True}, {"ratio": 0.3, "bounded": True},
    ...            {"ratio": 5.0, "bounded": False}])["median_ratio"]
    0.2
    """
    n = len(table)
    ratios = np.array([r["ratio"] for r in table if r["bounded"]], dtype=float)
    ratios = ratios[np.isfinite(ratios)]
    n_bounded = sum(1 for r in table if r["bounded"])
    return {
        "n": n,
        "n_bounded": n_bounded,
        "fraction_bounded": n_bounded / n if n else math.nan,
        "median_ratio": float(np.median(ratios)) if ratios.size else math.nan,
        "p95_ratio": float(np.percentile(ratios, 95)) if ratios.size else math.nan,
    }
