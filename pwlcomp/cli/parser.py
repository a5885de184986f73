"""The ``pwlcomp`` command's parser: every subcommand and its arguments."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._args import (
    _EPILOG,
    MAX_DELAY,
    PROG,
    _choose,
    _delay,
    _duration,
    _figure_path,
    _folder,
    _Parser,
    _seconds_or_zero,
    _solver_arguments,
    _workers,
)

__all__ = ["build_parser"]


#: what a [sampling] table does in each command's --config
_SAMPLING_HELP = {
    "simulate": "makes the loop a sampled-data one: Ts, delay, quanta, method",
    "reproduce": "makes every run a sampled-data loop: Ts, delay, quanta, method",
    "analyze": "noted: the analysis is of the continuous PI loop",
    "deploy": "gives the delay, quanta and method of every run; the sample times are --Ts",
    "bench": "ignored: the cases run in continuous time and at 1 kHz with one sample of "
             "delay (with and without a torque sensor)",
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pwlcomp`` command (with its subcommands).

    Returns
    -------
    argparse.ArgumentParser
    """
    from .._version import __version__

    parser = _Parser(
        prog=PROG,
        description="Neural-network compensation of piecewise-linear actuators "
                    "(Jang): reproduce the paper, simulate one loop, analyse the PI loop.",
        epilog=_EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def common(p, backend=True, sampling=_SAMPLING_HELP["simulate"]):
        p.add_argument("--config", metavar="FILE.toml",
                       help="TOML file with any of [plant] [plant.friction] [pi] [filter] "
                            "[actuator] [compensator] [torque_loop] [adaptive_inverse] "
                            f"[sampling] ({sampling}); default: the paper's values")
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
    common(p, sampling=_SAMPLING_HELP["reproduce"])

    p = sub.add_parser(
        "simulate", help="one closed-loop run and its metrics",
        description="Simulate one loop; metrics are against the linear loop (ideal actuator) "
                    "with the same configuration and reference.",
        epilog=_EPILOG)
    _choose(p.add_argument("--mode", default="nn",
                           help="loop: linear (ideal actuator), pwl (PI only), inverse (fixed "
                                "inverse), nn (NN compensator), torque_loop or "
                                "adaptive_inverse (the rival compensators); default: "
                                "%(default)s"),
            ".loops.continuous", "MODES")
    _choose(p.add_argument("--reference", default="sine",
                           help="w_d: sine = sin t, square = ±1 with period 10 s; "
                                "default: %(default)s"),
            ".signals.references", "REFERENCE_NAMES")
    p.add_argument("--duration", metavar="S", type=_duration, default=20.0,
                   help="simulated time in seconds (default: %(default)s)")
    p.add_argument("--plot", metavar="FILE.png", type=_figure_path,
                   help="write a figure of w, e and T")
    p.add_argument("--json", action="store_true",
                   help='print {"mode", "reference", "duration", "method", "metrics"} as JSON '
                        '("method": "discrete" for a sampled loop, which takes no solver)')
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
    common(p, backend=False, sampling=_SAMPLING_HELP["analyze"])

    _add_digital_drive(sub, common)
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
                    "ratio <= 1 %) into DIR.",
        epilog=_EPILOG)
    p.add_argument("--Ts", metavar="S", type=_duration, nargs="+", dest="Ts",
                   action="extend", default=None,
                   help="sample times in seconds (default: 1e-4 2e-4 5e-4 1e-3 2e-3 5e-3)")
    p.add_argument("--delay", metavar="N", type=_delay, default=None,
                   help=f"computation delay in samples, 0 ... {MAX_DELAY} (default: the "
                        "--config file's [sampling] delay, else 1; one that differs from the "
                        "file's is refused)")
    p.add_argument("--duration", metavar="S", type=_duration, default=20.0,
                   help="length of every run in seconds (default: %(default)s)")
    p.add_argument("--out", metavar="DIR", type=_folder, default=Path("results/deploy"),
                   help="output folder, created if needed (default: %(default)s)")
    p.add_argument("--observer-tau", metavar="S", type=_seconds_or_zero, default=None,
                   dest="observer_tau",
                   help="also run the designed settings without a torque sensor: a torque "
                        "observer from the measured speed, low-pass time constant S seconds "
                        "(0: none; default: the config's [sampling.observer], if any)")
    p.add_argument("--workers", metavar="N", type=_workers, default=0,
                   help="worker processes (default: 0 = all cores)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    common(p, backend=False, sampling=_SAMPLING_HELP["deploy"])

    from ..export.command import add_parsers  # noqa: PLC0415 - cheap: no loop imported

    add_parsers(sub)  # export-c, export-fmu: pwlcomp.export.command
    from ..identification.command import add_parser as add_identify  # noqa: PLC0415

    add_identify(sub)  # identify: pwlcomp.identification.command

    p = sub.add_parser(
        "bench", help="the leaderboard: every compensator on every case",
        description="Run every compensator (PI alone, PI with matched gains, fixed inverses, "
                    "the adaptive inverse, the torque loop, the paper's NN and its ablations) "
                    "on every case (the configured actuator, a six-segment servo, dead zone, "
                    "backlash, saturation, wear, sensor noise, a step load, 20 random loops), "
                    "in three columns: continuous time, 1 kHz with one sample of delay, and "
                    "the same drive without a torque sensor (a torque observer); write "
                    "leaderboard.md, leaderboard.json, leaderboard.png and adaptation.png into "
                    "DIR.",
        epilog=_EPILOG)
    p.add_argument("--quick", action="store_true",
                   help="a subset of the cases (about 10 s on two cores, compiled loops "
                        "cached)")
    p.add_argument("--compensators", metavar="NAME", nargs="+",
                   help="only these compensators (quote names with spaces)")
    p.add_argument("--cases", metavar="NAME", nargs="+",
                   help="only these cases (quote names with spaces)")
    p.add_argument("--columns", metavar="NAME", nargs="+",
                   choices=("continuous", "sampled", "observer"),
                   help="only these columns: continuous (continuous time), sampled (1 kHz, "
                        "delay 1), observer (the same without a torque sensor); default: all")
    p.add_argument("--workers", metavar="N", type=_workers, default=0,
                   help="worker processes (default: 0 = all cores)")
    p.add_argument("--out", metavar="DIR", type=_folder, default=Path("results/bench"),
                   help="output folder, created if needed (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    common(p, backend=False, sampling=_SAMPLING_HELP["bench"])
