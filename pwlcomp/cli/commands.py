"""What each subcommand does, once its arguments are parsed."""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from pathlib import Path

from ._args import PROG, UsageError

__all__ = ["COMMANDS"]


# ---------------------------------------------------------------------------
# the commands
# ---------------------------------------------------------------------------
def _load(args):
    from ..params.paper import PaperConfig
    from ..params.toml import load_config

    return PaperConfig() if args.config is None else load_config(args.config)


def _check_duration(cfg, duration: float) -> None:
    """A continuous run reports every DEFAULT_DT: ``--duration`` must hold one step, and
    at most MAX_SAMPLES of them (said in the command's terms: it has no dt)."""
    from ..simulation.guard import DEFAULT_DT

    step, what = ((cfg.sampling.Ts, "samples (one per [sampling] Ts = {} s)") if cfg.sampled
                  else (DEFAULT_DT, "output samples (one every {} s)"))
    if not cfg.sampled and duration < DEFAULT_DT:
        raise UsageError(f"argument --duration: must be at least the output step "
                         f"{DEFAULT_DT:g} s, got {duration!r}")
    _at_most_max_samples(duration, step, what.format(f"{step:g}"))


def _check_samples(duration: float, Ts: float) -> None:
    """deploy's runs are sampled at each --Ts: the shortest must leave at most
    MAX_SAMPLES samples in --duration (said in the command's terms)."""
    _at_most_max_samples(duration, Ts, f"samples at --Ts {Ts:g} s", " or longer sample times")


def _at_most_max_samples(duration: float, step: float, what: str, other: str = "") -> None:
    """``--duration`` holds at most MAX_SAMPLES samples ``step`` apart, or the error
    says how many it asks for (``what``) and the longest that fits (or ``other``)."""
    from ..simulation.grid import MAX_SAMPLES

    if duration / step + 1 > MAX_SAMPLES:
        raise UsageError(f"argument --duration: {duration:g} s asks for "
                         f"{duration / step + 1:.12g} {what}; at most {MAX_SAMPLES}: use "
                         f"--duration <= {(MAX_SAMPLES - 1) * step:g}{other}")


def _prepare_folder(path: Path, what: str) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"argument {what}: cannot create folder {str(path)!r}: "
                         f"{exc.strerror or exc}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise UsageError(f"argument {what}: folder {str(path)!r} is not writable")


def _write(func, path, what):
    try:
        return func()
    except OSError as exc:
        raise UsageError(f"argument {what}: cannot write {str(path)!r}: "
                         f"{exc.strerror or exc}") from None


def _check_method(cfg, args) -> None:
    """A sampled loop takes no solver: --method other than auto is refused, naming both."""
    if cfg.sampled and args.method != "auto":
        raise UsageError(f"argument --method: {args.method} does not apply: the --config "
                         f"file {args.config} has a [sampling] table, so the loop is stepped "
                         "exactly, sample by sample, with no solver; leave --method out")


def _cmd_reproduce(args) -> int:
    from ..reproduction import reproduce, summary_table, write_reproduction
    from ..simulation.driver import resolve_backend

    cfg = _load(args)
    _check_duration(cfg, args.duration)
    _check_method(cfg, args)
    backend = resolve_backend(args.backend)
    _prepare_folder(args.out, "--out")  # fail before minutes of simulation, not after

    def progress(line):
        print(f"{PROG} reproduce: {line}", file=sys.stderr, flush=True)

    if not args.quiet:
        progress(f"backend {backend}, method {args.method}, {args.duration:g} s per run, "
                 f"writing into {args.out}")
    rep = reproduce(cfg, duration=args.duration, backend=backend, method=args.method,
                    progress=None if args.quiet else progress)
    paths = _write(lambda: write_reproduction(rep, args.out), args.out, "--out")
    print(summary_table(rep))
    print(f"\n{rep.simulations} simulations in {rep.seconds:.1f} s (backend {rep.backend})")
    print("wrote:")
    for p in paths:
        print(f"  {p}")
    return 0


def _cmd_simulate(args) -> int:
    from .._io import json_text, save_figure
    from ..simulation.driver import resolve_backend, simulate
    from ..studies.measure import metrics
    from ..studies.plots import run_figure

    cfg = _load(args)
    _check_duration(cfg, args.duration)
    _check_method(cfg, args)
    method = "discrete" if cfg.sampled else args.method  # what ran: no solver when sampled
    backend = resolve_backend(args.backend)
    if args.plot is not None:
        _prepare_folder(args.plot.parent, "--plot")
    t0 = time.perf_counter()
    resp = simulate(cfg, args.mode, args.reference, args.duration, backend=backend,
                    method=args.method)
    base = resp if args.mode == "linear" else simulate(
        cfg, "linear", args.reference, args.duration, backend=backend, method=args.method)
    m = metrics(resp, base)
    if args.plot is not None:
        fig = run_figure(resp, base)
        _write(lambda: save_figure(fig, args.plot), args.plot, "--plot")
    if args.json:
        sys.stdout.write(json_text({"mode": args.mode, "reference": args.reference,
                                    "duration": args.duration, "method": method,
                                    "metrics": m}))
    else:
        print(f"mode {args.mode}, reference {args.reference}, {args.duration:g} s "
              f"(backend {backend}, method {method}, {time.perf_counter() - t0:.1f} s); "
              "deviations are from the linear loop")
        for k, v in m.items():
            print(f"  {k:24s} {v:.6g}")
        if args.plot is not None:
            print(f"wrote: {args.plot}")
    return 0


def _fmt(x, spec=".4g"):
    return "inf" if x == math.inf else ("-" if x != x else format(x, spec))


def _cmd_analyze(args) -> int:
    from .._io import json_text, save_figure
    from ..analysis.linear import analyze, beyond_linearisation_text
    from ..analysis.theorem import theorem2_warnings
    from ..studies.plots import analysis_figure

    cfg = _load(args)
    if args.plot is not None:
        _prepare_folder(args.plot.parent, "--plot")
    res = analyze(cfg)
    for w in theorem2_warnings(res["theorem2"]):
        print(f"{PROG} analyze: warning: {w}", file=sys.stderr)
    if args.plot is not None:
        fig = analysis_figure(cfg)
        _write(lambda: save_figure(fig, args.plot), args.plot, "--plot")
    if args.json:
        sys.stdout.write(json_text(res))
        return 0
    print("Linearised PI-only loop per actuator segment "
          f"(Kp = {cfg.pi.Kp:g}, Ki = {cfg.pi.Ki:g}, M = {cfg.plant.M:g}, B = {cfg.plant.B:g})")
    print(f"{'u range':>17s} {'slope':>6s} {'closed-loop poles (1/s)':>26s} {'GM':>5s} "
          f"{'PM(deg)':>8s} {'BW(rad/s)':>10s} {'t_rise(s)':>9s} {'t_set(s)':>9s}")
    for s in res["segments"]:
        rng = f"[{_fmt(s['u_low'], '.3g')}, {_fmt(s['u_high'], '.3g')}]"
        poles = ", ".join(f"{re:.4g}" + (f"{im:+.3g}j" if im else "") for re, im in s["poles"])
        step = s["step"]
        print(f"{rng:>17s} {s['slope']:6.3g} {poles:>26s} {_fmt(s['gain_margin']):>5s} "
              f"{_fmt(s['phase_margin_deg'], '.1f'):>8s} {_fmt(s['bandwidth']):>10s} "
              f"{_fmt(step.get('RiseTime', math.nan)):>9s} "
              f"{_fmt(step.get('SettlingTime', math.nan)):>9s}")
        if "note" in s:
            print(f"{'':17s} note: {s['note']}")
    th = res["theorem2"]
    print("\nTheorem 2 gain conditions:")
    for c in th["conditions"]:
        print(f"  {c['condition']:18s} {c['gain']} = {c['value']:g} vs {c['threshold']:.4g}: "
              f"{'ok' if c['holds'] else 'VIOLATED'}")
    print(f"Eq. (49) bound |T~| <= {th['bound_T_tilde']:.4g} N·m;  "
          f"Eq. (50) bound |Z~|_F <= {th['bound_Z_tilde']:.4g}")
    print("  assumed: " + "; ".join(th["assumptions"][1:]))
    print("\n" + beyond_linearisation_text(res))
    if args.plot is not None:
        print(f"wrote: {args.plot}")
    return 0


def _write_set(folder: Path, files: dict, known, what: str) -> tuple[list, list]:
    """``files`` (name -> bytes) into ``folder`` as one set; the command's other files
    (``known``) that a previous run left there are removed in the same commit; none
    after an interrupt that was asked for (:mod:`pwlcomp._stop`)."""
    from .. import _stop
    from .._io import atomic_write_set

    _stop.check()

    stale = [n for n in known if n not in files and (folder / n).exists()]
    paths = _write(lambda: atomic_write_set(folder, list(files.items()), remove=stale),
                   folder, what)
    return paths, [folder / n for n in stale]


def _print_written(paths, removed) -> None:
    for p in paths:
        print(f"  {p}")
    if removed:
        print("removed (a previous run's, which this run does not make):")
        for p in removed:
            print(f"  {p}")


def _cmd_deploy(args) -> int:
    from .._io import figure_bytes, json_text
    from ..params.toml import dumps_config
    from ..studies.deploy import (
        FILES,
        SAMPLE_TIMES,
        deploy_figure,
        deploy_markdown,
        deploy_study,
        recommended_config,
    )
    from ..studies.pool import local_pool

    cfg = _load(args)
    if args.delay is not None and cfg.sampling is not None and args.delay != cfg.sampling.delay:
        raise UsageError(f"argument --delay: {args.delay} conflicts with [sampling] delay = "
                         f"{cfg.sampling.delay} of {args.config}; leave --delay out to use the "
                         "file's, or change the file")
    _prepare_folder(args.out, "--out")

    def progress(line):
        print(f"{PROG} deploy: {line}", file=sys.stderr, flush=True)

    sample_times = sorted(args.Ts or SAMPLE_TIMES)  # --Ts 1e-3 --Ts 2e-3: both (once each)
    _check_samples(args.duration, sample_times[0])
    observer = _observer_argument(args, cfg, sample_times)
    pool = local_pool(args.workers or None)  # forked workers that leave an interrupt here
    with pool if pool is not None else contextlib.nullcontext():
        res = deploy_study(cfg, sample_times, delay=args.delay, duration=args.duration,
                           progress=None if args.quiet else progress, observer=observer,
                           executor=pool)
    files = {"deploy.md": deploy_markdown(res, cfg).encode("utf-8"),
             "deploy.json": json_text(res).encode("utf-8")}
    rec = recommended_config(res, cfg)
    if rec is not None:
        files["recommended.toml"] = dumps_config(rec).encode("utf-8")
    files = {"deploy.png": figure_bytes(deploy_figure(res)), **files}
    paths, removed = _write_set(args.out, files, FILES, "--out")
    for name, Ts in res["largest_Ts"].items():
        print(f"largest Ts with ratio <= {100 * res['target']:g} % (sine), {name}: "
              + ("none" if Ts is None else f"{Ts:g} s"))
    print(f"{len(res['rows'])} rows in {res['seconds']:.1f} s; wrote:")
    _print_written(paths, removed)
    return 0


def _observer_argument(args, cfg, sample_times):
    """``--observer-tau`` as an ObserverParams (the config's model plant), checked per Ts."""
    tau = getattr(args, "observer_tau", None)
    if tau is None:
        return None
    from ..params.sampling import ObserverParams, SamplingParams

    base = None if cfg.sampling is None else cfg.sampling.observer
    obs = ObserverParams(tau, None if base is None else base.plant)
    for Ts in sample_times:
        try:
            SamplingParams(Ts, observer=obs)
        except ValueError:
            raise UsageError(f"argument --observer-tau: must be 0 (no filter) or at least "
                             f"Ts/100 = {Ts / 100:g} s for --Ts {Ts:g}, got {tau!r}") from None
    return obs


#: the files ``pwlcomp bench`` writes (``adaptation.png`` with the adaptive inverse only)
_BENCH_FILES = ("leaderboard.md", "leaderboard.json", "leaderboard.png", "adaptation.png")


def _bench_png(job) -> bytes:
    """One of ``pwlcomp bench``'s figures as PNG bytes (a job of its pool):
    ``("leaderboard.png", result)`` or ``("adaptation.png", config)``."""
    from .._io import figure_bytes
    from ..studies.leaderboard import leaderboard_figure
    from ..studies.plots import adaptation_figure

    name, arg = job
    return figure_bytes(leaderboard_figure(arg) if name == "leaderboard.png"
                        else adaptation_figure(arg))


def _cmd_bench(args) -> int:
    from .._io import json_text
    from ..studies.leaderboard import (
        COLUMNS,
        COMPENSATORS,
        cases,
        leaderboard,
        leaderboard_markdown,
    )
    from ..studies.measure import MIN_DEVIATION, nothing_acted
    from ..studies.pool import local_pool, map_jobs

    cfg = _load(args)
    for name in args.compensators or ():
        if name not in COMPENSATORS:
            raise UsageError(f"argument --compensators: unknown compensator {name!r}; use one "
                             f"of {', '.join(map(repr, COMPENSATORS))}")
    known = [c["case"] for c in cases(cfg, quick=args.quick)]
    for name in args.cases or ():
        if name not in known:
            raise UsageError(f"argument --cases: unknown case {name!r}; use one of "
                             f"{', '.join(map(repr, known))}")
    _prepare_folder(args.out, "--out")
    workers = args.workers or (os.cpu_count() or 1)
    kwargs = dict(quick=args.quick, compensators=args.compensators, only_cases=args.cases,
                  progress=not args.quiet)
    if args.columns:
        kwargs["samplings"] = [COLUMNS[c] for c in dict.fromkeys(args.columns)]
    pool = local_pool(workers)  # forked workers that leave an interrupt to this process
    with pool or contextlib.nullcontext():
        res = leaderboard(cfg, executor=pool, **kwargs)
        figures = [("leaderboard.png", res)]
        if "adaptive inverse" in res["compensators"]:
            figures.append(("adaptation.png", cfg))
        # the two figures drawn side by side, on the pool's workers
        pngs = map_jobs(_bench_png, figures, executor=pool)
    files = {"leaderboard.md": leaderboard_markdown(res).encode(),
             "leaderboard.json": json_text(res).encode(),
             **{name: png for (name, _), png in zip(figures, pngs, strict=True)}}
    paths, removed = _write_set(args.out, files, _BENCH_FILES, "--out")
    for sampling in res["samplings"]:
        top = [g for g in res["ranking"] if g["sampling"] == sampling]
        if not top:  # every row n/a: say why instead of an empty ranking
            print(f"{sampling}: nothing to rank: PI alone deviates from the ideal-actuator loop "
                  f"by less than MIN_DEVIATION = {MIN_DEVIATION:g} rad/s in every case run "
                  f"(for the configured loop: {nothing_acted(cfg.actuator, '--cases')})")
            continue
        print(f"{sampling}: " + ", ".join(f"{g['compensator']} {100 * g['median_ratio']:.3g} %"
                                          for g in top[:4]) + " ... (median ratio to PI alone)")
    print(f"{len(res['rows'])} rows in {res['seconds']:.1f} s on {workers} worker(s); wrote:")
    _print_written(paths, removed)
    return 0


def _cmd_export_c(args) -> int:
    from ..export.command import run_export_c

    return run_export_c(args)


def _cmd_export_fmu(args) -> int:
    from ..export.command import run_export_fmu

    return run_export_fmu(args)


def _cmd_identify(args) -> int:
    from ..identification.command import run

    return run(args)


#: subcommand -> the function that runs it (its parsed arguments -> exit status)
COMMANDS = {"reproduce": _cmd_reproduce, "simulate": _cmd_simulate, "analyze": _cmd_analyze,
             "deploy": _cmd_deploy, "export-c": _cmd_export_c, "export-fmu": _cmd_export_fmu,
            "bench": _cmd_bench, "identify": _cmd_identify}
