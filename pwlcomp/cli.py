"""The ``pwlcomp`` command: ``reproduce``, ``simulate``, ``analyze``, ``deploy``, ``export-c``.

``python -m pwlcomp`` is the same command. Every subcommand has ``--help``.

Exit status: 0 on success; 2 for bad input (a usage error, a bad config
file, an output path that cannot be written), always with one line on
stderr that names the argument, file or key; 1 when a simulation fails (or
memory runs out); 3 for an unexpected internal error (a bug: one line that
says so; ``PWLCOMP_TRACEBACK=1`` shows the traceback); 130 on Ctrl-C. No
traceback is shown for any of these. Warnings (pwlcomp's, such as an
unbounded run, :class:`pwlcomp.UnboundedRunWarning`, and the solver's)
are one line each on stderr too.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

__all__ = ["main", "build_parser"]

PROG = "pwlcomp"

_EPILOG = (
    "exit status: 0 ok; 2 bad input (usage, config file, output path), with one line "
    "on stderr; 1 a simulation failed; 3 an internal error"
)


class UsageError(Exception):
    """A bad argument found after parsing (exit 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``pwlcomp simulate: error: argument ...``."""

    def error(self, message):  # noqa: D401 - argparse API
        message = " ".join(str(message).split())
        self.exit(2, f"{self.prog}: error: {message}\n")


# ---------------------------------------------------------------------------
# argument types (their messages follow "argument --x: ")
# ---------------------------------------------------------------------------
def _duration(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be a number of seconds, got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(
            f"must be a positive, finite number of seconds, got {text!r}")
    return v


def _samples(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of samples, got {text!r}") \
            from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


#: the most worker processes a command starts
MAX_WORKERS = 256


def _workers(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of processes, got {text!r}") \
            from None
    if not 0 <= v <= MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"must be in 0 ... {MAX_WORKERS} (0: every core), "
                                         f"got {text!r}")
    return v


def _folder(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, got an empty string")
    return Path(text)


def _figure_path(text: str) -> Path:
    p = Path(text)
    fmt = p.suffix.lstrip(".").lower()
    from matplotlib.figure import Figure

    known = Figure().canvas.get_supported_filetypes()
    if not fmt:
        raise argparse.ArgumentTypeError(
            f"needs a file extension such as .png, got {text!r}")
    if fmt not in known:
        raise argparse.ArgumentTypeError(
            f"unsupported figure type {p.suffix!r}; use one of "
            f"{', '.join('.' + k for k in sorted(known))}")
    return p


class _Choices(Sequence):
    """``choices`` read from a pwlcomp module when argparse first needs them.

    ``pwlcomp --help`` then imports neither the loops (python-control, which
    imports matplotlib.pyplot) nor numba: a subcommand's choices are only
    read when that subcommand's arguments are checked or its help is shown.
    Set on the action after ``add_argument`` (which would format them at once).
    """

    def __init__(self, module: str, name: str, first: tuple = ()):
        self._where, self._first, self._items = (module, name), first, None

    def _get(self):
        if self._items is None:
            import importlib  # noqa: PLC0415

            module, name = self._where
            self._items = (*self._first,
                           *getattr(importlib.import_module(module, __package__), name))
        return self._items

    def __getitem__(self, i):
        return self._get()[i]

    def __len__(self):
        return len(self._get())

    def __repr__(self):
        return repr(self._get())


def _choose(action, module, name, first=()):
    action.choices = _Choices(module, name, first)
    return action


def _solver_arguments(p) -> None:
    """``--backend`` and ``--method`` of the commands that simulate."""
    _choose(p.add_argument(
        "--backend", default="auto",
        help="simulation backend: 'fused' (compiled, fast) when it is available, "
             "else 'blocks' (python-control interconnection); default: %(default)s"),
        ".solver", "BACKENDS", ("auto",))
    _choose(p.add_argument("--method", default="auto", help="solver: 'auto' (the fused "
                           "backend's compiled BDF, LSODA for the blocks) or a solve_ivp "
                           "method (Radau or BDF for a very stiff loop); default: %(default)s"),
            ".solver", "METHODS")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pwlcomp`` command (with its subcommands).

    Returns
    -------
    argparse.ArgumentParser
    """
    from . import __version__

    parser = _Parser(
        prog=PROG,
        description="Neural-network compensation of piecewise-linear actuators "
                    "(Jang): reproduce the paper, simulate one loop, analyse the PI loop.",
        epilog=_EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def common(p, backend=True):
        p.add_argument("--config", metavar="FILE.toml",
                       help="TOML file with [plant] [pi] [filter] [actuator] [compensator] "
                            "tables (default: the paper's values)")
        if backend:
            _solver_arguments(p)

    p = sub.add_parser(
        "reproduce", help="the paper's figures, metrics.json and a claims report",
        description="Simulate the paper's Section 5 (linear, pwl, inverse and nn loops on a "
                    "sine and a square reference), check its claims (K_b sweep, PI gain "
                    "search, ablation) and write fig6a/b, fig7a/b, fig8a/b (.png), "
                    "metrics.json and report.md into DIR.",
        epilog=_EPILOG)
    p.add_argument("--out", metavar="DIR", type=_folder, default=Path("results"),
                   help="output folder, created if needed (default: %(default)s)")
    p.add_argument("--duration", metavar="S", type=_duration, default=20.0,
                   help="length of every run in seconds (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    common(p)

    p = sub.add_parser(
        "simulate", help="one closed-loop run and its metrics",
        description="Simulate one loop; metrics are against the linear loop (ideal actuator) "
                    "with the same configuration and reference.",
        epilog=_EPILOG)
    _choose(p.add_argument("--mode", default="nn",
                           help="loop: linear (ideal actuator), pwl (PI only), inverse (fixed "
                                "inverse), nn (NN compensator); default: %(default)s"),
            ".loop", "MODES")
    _choose(p.add_argument("--reference", default="sine",
                           help="w_d: sine = sin t, square = ±1 with period 10 s; "
                                "default: %(default)s"),
            ".references", "REFERENCE_NAMES")
    p.add_argument("--duration", metavar="S", type=_duration, default=20.0,
                   help="simulated time in seconds (default: %(default)s)")
    p.add_argument("--plot", metavar="FILE.png", type=_figure_path,
                   help="write a figure of w, e and T")
    p.add_argument("--json", action="store_true",
                   help='print {"mode", "reference", "duration", "metrics"} as JSON')
    common(p)

    p = sub.add_parser(
        "analyze", help="linearised PI loop per actuator segment; sector stability; limit "
                        "cycles; Theorem 2 gains",
        description="For every segment slope m of the actuator, linearise the PI-only loop "
                    "(python-control linearize) and report its closed-loop poles, damping, "
                    "gain and phase margins, bandwidth and step response; check Theorem 2's "
                    "gain conditions (a warning on stderr for each one violated) and "
                    "evaluate the bounds of Eqs. (49) and (50). Beyond linearisation: the "
                    "actuator's sector and the circle and Popov verdicts for every static map "
                    "in it (the 'sector' object: m_min, m_max, circle, popov, "
                    "guaranteed_sector), and the limit cycles the describing function "
                    "predicts ('limit_cycles'). In --json output null means infinite or "
                    "undefined (e.g. an infinite gain margin: the phase never crosses -180 "
                    "degrees; an unbounded guaranteed sector; no sector at all).",
        epilog=_EPILOG)
    p.add_argument("--json", action="store_true", help="print the analysis as JSON")
    p.add_argument("--plot", metavar="FILE.png", type=_figure_path,
                   help="write the Bode plots and step responses")
    common(p, backend=False)

    _add_digital_drive(sub, common)
    from .identification.command import add_parser as add_identify

    add_identify(sub)
    return parser


def _add_digital_drive(sub, common) -> None:
    """The ``deploy`` and ``export-c`` subcommands (the digital drive)."""

    p = sub.add_parser(
        "deploy", help="the compensator on a digital drive: which sample time, which settings",
        description="For each sample time and both references, simulate the sampled loop "
                    "(zero-order hold, computation delay) with the configuration's "
                    "compensator settings as they are and with design_for_sampling "
                    "(also quantised, and without the network), against the sampled linear "
                    "loop; write deploy.md, deploy.json, deploy.png and recommended.toml "
                    "(the designed settings at the largest sample time that keeps the sine's "
                    "ratio <= 1 %%) into DIR.",
        epilog=_EPILOG)
    p.add_argument("--Ts", metavar="S", type=_duration, nargs="+", dest="Ts",
                   action="extend", default=None,
                   help="sample times in seconds (default: 1e-4 2e-4 5e-4 1e-3 2e-3 5e-3)")
    p.add_argument("--delay", metavar="N", type=_samples, default=1,
                   help="computation delay in samples (default: %(default)s)")
    p.add_argument("--duration", metavar="S", type=_duration, default=20.0,
                   help="length of every run in seconds (default: %(default)s)")
    p.add_argument("--out", metavar="DIR", type=_folder, default=Path("results/deploy"),
                   help="output folder, created if needed (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    common(p, backend=False)

    p = sub.add_parser(
        "export-c", help="the digital controller as C99 (pwlcomp_controller.h/.c)",
        description="Write pwlcomp_controller.h and pwlcomp_controller.c into DIR: the "
                    "configuration's sampled controller (its [sampling] table's Ts, delay "
                    "handling left to the caller, method) with every parameter and the "
                    "initial weights baked in; C99, no heap, only <math.h>. The interface: "
                    "pwlcomp_state_size(), pwlcomp_init(state), "
                    "u = pwlcomp_step(state, w_d, w, T).",
        epilog=_EPILOG)
    _choose(p.add_argument("--mode", default="nn", help="nn (the compensator, default), inverse "
                           "(fixed inverse), or pwl/linear (PI only)"), ".loop", "MODES")
    p.add_argument("--out", metavar="DIR", type=_folder, required=True,
                   help="output folder, created if needed")
    common(p, backend=False)

    p = sub.add_parser(
        "bench", help="the leaderboard: every compensator on every case",
        description="Run every compensator (PI alone, PI with matched gains, fixed inverses, "
                    "the adaptive inverse, the torque loop, the paper's NN and its ablations) "
                    "on every case (the configured actuator, a six-segment servo, dead zone, "
                    "backlash, saturation, wear, sensor noise, a step load, 20 random loops), "
                    "in continuous time and at 1 kHz with one sample of delay; write "
                    "leaderboard.md, leaderboard.json, leaderboard.png and adaptation.png into "
                    "DIR.",
        epilog=_EPILOG)
    p.add_argument("--quick", action="store_true",
                   help="a subset of the cases (about a minute on two cores)")
    p.add_argument("--compensators", metavar="NAME", nargs="+",
                   help="only these compensators (quote names with spaces)")
    p.add_argument("--cases", metavar="NAME", nargs="+",
                   help="only these cases (quote names with spaces)")
    p.add_argument("--workers", metavar="N", type=_workers, default=0,
                   help="worker processes (default: 0 = all cores)")
    p.add_argument("--out", metavar="DIR", type=_folder, default=Path("results/bench"),
                   help="output folder, created if needed (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    common(p, backend=False)


# ---------------------------------------------------------------------------
# the commands
# ---------------------------------------------------------------------------
def _load(args):
    from .config import load_config
    from .params import PaperConfig

    return PaperConfig() if args.config is None else load_config(args.config)


def _check_duration(cfg, duration: float) -> None:
    """A continuous run reports every DEFAULT_DT: ``--duration`` must hold one step."""
    from .solver import DEFAULT_DT

    if not cfg.sampled and duration < DEFAULT_DT:
        raise UsageError(f"argument --duration: must be at least the output step "
                         f"{DEFAULT_DT:g} s, got {duration!r}")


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


def _cmd_reproduce(args) -> int:
    from .reproduction import reproduce, summary_table, write_reproduction
    from .simulation import resolve_backend

    cfg = _load(args)
    _check_duration(cfg, args.duration)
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
    from ._io import json_text, save_figure
    from .measure import metrics
    from .plots import run_figure
    from .simulation import resolve_backend, simulate

    cfg = _load(args)
    _check_duration(cfg, args.duration)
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
                                    "duration": args.duration, "method": args.method,
                                    "metrics": m}))
    else:
        print(f"mode {args.mode}, reference {args.reference}, {args.duration:g} s "
              f"(backend {backend}, method {args.method}, {time.perf_counter() - t0:.1f} s); "
              "deviations are from the linear loop")
        for k, v in m.items():
            print(f"  {k:24s} {v:.6g}")
        if args.plot is not None:
            print(f"wrote: {args.plot}")
    return 0


def _fmt(x, spec=".4g"):
    return "inf" if x == math.inf else ("-" if x != x else format(x, spec))


def _cmd_analyze(args) -> int:
    from ._io import json_text, save_figure
    from .analysis import analyze, beyond_linearisation_text, theorem2_warnings
    from .plots import analysis_figure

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


def _cmd_deploy(args) -> int:
    from ._io import atomic_write_text, figure_bytes, json_text
    from .config import dumps_config
    from .deploy import (
        SAMPLE_TIMES,
        deploy_figure,
        deploy_markdown,
        deploy_study,
        recommended_config,
    )

    cfg = _load(args)
    _prepare_folder(args.out, "--out")

    def progress(line):
        print(f"{PROG} deploy: {line}", file=sys.stderr, flush=True)

    sample_times = sorted(args.Ts or SAMPLE_TIMES)  # --Ts 1e-3 --Ts 2e-3: both (once each)
    res = deploy_study(cfg, sample_times, delay=args.delay, duration=args.duration,
                       progress=None if args.quiet else progress)
    files = {"deploy.md": deploy_markdown(res, cfg), "deploy.json": json_text(res)}
    rec = recommended_config(res, cfg)
    if rec is not None:
        files["recommended.toml"] = dumps_config(rec)
    png = figure_bytes(deploy_figure(res))

    def write():
        from ._io import atomic_write_bytes

        out = [atomic_write_bytes(args.out / "deploy.png", png)]
        return out + [atomic_write_text(args.out / name, text) for name, text in files.items()]

    paths = _write(write, args.out, "--out")
    for name, Ts in res["largest_Ts"].items():
        print(f"largest Ts with ratio <= {100 * res['target']:g} % (sine), {name}: "
              + ("none" if Ts is None else f"{Ts:g} s"))
    print(f"{len(res['rows'])} rows in {res['seconds']:.1f} s; wrote:")
    for p in paths:
        print(f"  {p}")
    return 0


def _cmd_export_c(args) -> int:
    from .export_c import export_c

    cfg = _load(args)
    if cfg.sampling is None:
        raise UsageError("argument --config: the configuration has no [sampling] table; the "
                         "controller's sample time is baked into the C code (pwlcomp deploy "
                         "writes a recommended.toml with one)")
    _prepare_folder(args.out, "--out")
    paths = _write(lambda: export_c(cfg, args.out, mode=args.mode), args.out, "--out")
    s = cfg.sampling
    print(f"controller for mode {args.mode}, Ts = {s.Ts:g} s, method {s.method} "
          f"(apply its output {s.delay} sample(s) later); wrote:")
    for p in paths:
        print(f"  {p}")
    return 0


def _cmd_bench(args) -> int:
    from concurrent.futures import ProcessPoolExecutor

    from ._io import atomic_write_bytes, figure_bytes, json_text
    from .bench import (
        COMPENSATORS,
        adaptation_figure,
        cases,
        leaderboard,
        leaderboard_figure,
        leaderboard_markdown,
    )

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
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            res = leaderboard(cfg, executor=pool, **kwargs)
    else:
        res = leaderboard(cfg, **kwargs)
    files = {"leaderboard.md": leaderboard_markdown(res).encode(),
             "leaderboard.json": json_text(res).encode(),
             "leaderboard.png": figure_bytes(leaderboard_figure(res))}
    if "adaptive inverse" in res["compensators"]:
        files["adaptation.png"] = figure_bytes(adaptation_figure(cfg))
    paths = _write(lambda: [atomic_write_bytes(args.out / n, b) for n, b in files.items()],
                   args.out, "--out")
    for sampling in res["samplings"]:
        top = [g for g in res["ranking"] if g["sampling"] == sampling]
        print(f"{sampling}: " + ", ".join(f"{g['compensator']} {100 * g['median_ratio']:.3g} %"
                                          for g in top[:4]) + " ... (median ratio to PI alone)")
    print(f"{len(res['rows'])} rows in {res['seconds']:.1f} s on {workers} worker(s); wrote:")
    for p in paths:
        print(f"  {p}")
    return 0


def _cmd_identify(args) -> int:
    from .identification.command import run

    return run(args)


_COMMANDS = {"reproduce": _cmd_reproduce, "simulate": _cmd_simulate, "analyze": _cmd_analyze,
             "deploy": _cmd_deploy, "export-c": _cmd_export_c, "bench": _cmd_bench,
             "identify": _cmd_identify}


def main(argv=None) -> int:
    """Run the ``pwlcomp`` command.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status (see the module docstring). Usage errors found by
        argparse exit through ``SystemExit(2)``.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    where = f"{PROG} {args.command}"
    from . import _mpl
    from .config import ConfigError
    from .solver import PwlcompWarning, SimulationError

    def one_line_warning(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        if not issubclass(category, PwlcompWarning):  # e.g. scipy's lsoda complaints
            text = f"{category.__name__}: {text}"
        print(f"{where}: warning: {text}", file=sys.stderr if file is None else file)

    if sys.stdout is None and args.command in _RESULTS_ON_STDOUT:  # e.g. `pwlcomp ... >&-`
        return _fail(where, f"standard output is closed, and {where} prints its results "
                            "there; redirect it to a file instead", 2)
    real_stdout = sys.stdout
    try:
        if real_stdout is not None:
            sys.stdout = _Stdout(real_stdout)
        with warnings.catch_warnings():
            warnings.showwarning = one_line_warning
            _mpl.warn_if_ignored()  # a bad MPLBACKEND, ignored: one line like the others
            status = _COMMANDS[args.command](args)
            if sys.stdout is not None:
                sys.stdout.flush()  # a full disk is found here, not at exit
            return status
    except _StdoutError as exc:
        _silence_stdout()
        return _fail(where, f"cannot write to standard output: {exc}", 2)
    except ConfigError as exc:
        return _fail(where, f"argument --config: {exc}", 2)
    except UsageError as exc:
        return _fail(where, str(exc), 2)
    except SimulationError as exc:  # the library's hint, in the command's words
        return _fail(where, str(exc).replace("method='Radau' or 'BDF'",
                                             "--method Radau or --method BDF"), 1)
    except (ValueError, TypeError) as exc:  # the library refused a value
        return _fail(where, str(exc), 2)
    except KeyboardInterrupt:
        return _fail(where, "interrupted", 130)
    except BrokenPipeError:  # e.g. `pwlcomp analyze --json | head`
        _silence_stdout()
        return 1
    except MemoryError:
        return _fail(where, "out of memory (a shorter --duration may help)", 1)
    except Exception as exc:  # noqa: BLE001 - a bug: still one line, never a traceback
        if os.environ.get("PWLCOMP_TRACEBACK"):
            raise
        return _fail(where, f"internal error (please report it): {type(exc).__name__}: "
                            f"{exc} (PWLCOMP_TRACEBACK=1 shows the traceback)", 3)
    finally:
        if isinstance(sys.stdout, _Stdout):
            sys.stdout = real_stdout


#: the commands whose results are what they print (the others write files)
_RESULTS_ON_STDOUT = ("simulate", "analyze")


class _StdoutError(Exception):
    """Standard output cannot be written (a full disk, a closed descriptor): exit 2."""


class _Stdout:
    """``sys.stdout`` while a command runs: a failed write is a :class:`_StdoutError`.

    A broken pipe stays a ``BrokenPipeError`` (``| head`` is not an error of ours).
    """

    def __init__(self, stream):
        self._stream = stream

    def _do(self, method, *args):
        try:
            return getattr(self._stream, method)(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise _StdoutError(exc.strerror or str(exc)) from None

    def write(self, text):
        return self._do("write", text)

    def flush(self):
        return self._do("flush")

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _silence_stdout() -> None:
    """Point standard output at the null device, so that the final flush at exit
    neither fails nor prints a second message."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (OSError, ValueError, AttributeError):  # no real descriptor (tests, closed)
        pass
    try:
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - for the rest of this process
    except OSError:
        pass


def _fail(where: str, message: str, status: int) -> int:
    message = " ".join(message.split())  # one line, whatever the library wrote
    print(f"{where}: error: {message}", file=sys.stderr)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
