"""The ``pwlcomp export-c`` and ``pwlcomp export-fmu`` subcommands.

:func:`add_parsers` adds both to the ``pwlcomp`` command's subparsers;
:func:`run_export_c` and :func:`run_export_fmu` run them on the parsed
arguments and return the exit status. They follow the command's conventions
(:mod:`pwlcomp.cli`): a bad argument, config file or output path is a
``ValueError`` whose message names the argument (the command prints it on one
line and exits 2), files are written whole or not at all, and a warning (such
as settings the package knows to be unstable) is one line on stderr, the
export going ahead. Building the parsers imports nothing heavy: the mode
choices are read from :data:`pwlcomp.MODES` only when they are needed.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path

__all__ = ["add_parsers", "run_export_c", "run_export_fmu", "PRECISION_CHOICES", "FMI_CHOICES"]

#: ``--precision`` (the same as :data:`pwlcomp.export.PRECISIONS`, tested)
PRECISION_CHOICES = ("double", "float32")
#: ``--fmi`` (the same as :data:`pwlcomp.export.FMI_VERSIONS`, tested)
FMI_CHOICES = (2, 3)

_EPILOG = ("exit status: 0 ok; 2 bad input (usage, config file, output path), with one line "
           "on stderr; 3 an internal error")
_CONFIG_HELP = ("TOML file with a [sampling] table (required: its Ts, delay and method are "
                "baked into the controller) and any of [plant] [plant.friction] [pi] [filter] "
                "[actuator] [compensator] [torque_loop] [adaptive_inverse]; without --config "
                "the paper's values are used, which have no [sampling] table and are refused")
_MODE_HELP = ("the controller: nn (the NN compensator; with [compensator] use_nn = false the "
              "lean v2-alone build), torque_loop or adaptive_inverse (the rival compensators), "
              "inverse (the fixed inverse), pwl or linear (PI alone); default: %(default)s")
_PRECISION_HELP = ("the C's floating type: double, or float32 for a single-precision FPU "
                   "(Cortex-M4F, STM32G4: float everywhere, f literals, tanhf/sqrtf/fabsf); "
                   "default: %(default)s")


class _Modes(Sequence):
    """:data:`pwlcomp.MODES`, imported when argparse first reads the choices."""

    def _get(self):
        from ..loops.modes import MODES  # noqa: PLC0415 - python-control: only when needed

        return MODES

    def __getitem__(self, i):
        return self._get()[i]

    def __len__(self):
        return len(self._get())

    def __repr__(self):
        return repr(self._get())


def _fmi(text: str) -> int:
    if text.strip() not in ("2", "3"):
        raise argparse.ArgumentTypeError(f"must be 2 or 3 (the FMI version), got {text!r}")
    return int(text)


def _nonempty(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a path, got an empty string")
    return Path(text)


def add_parsers(subparsers) -> None:
    """Add ``export-c`` and ``export-fmu`` to the ``pwlcomp`` command's subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.
    """
    p = subparsers.add_parser(
        "export-c", help="the digital controller as C99 (pwlcomp_controller.h/.c)",
        description="Write pwlcomp_controller.h and pwlcomp_controller.c into DIR: the "
                    "configuration's sampled controller (its [sampling] table's Ts and method; "
                    "the delay is applied by the caller) with every parameter and the initial "
                    "state baked in; C99, no heap, only <math.h>, in double or float32. The "
                    "interface: pwlcomp_state_size(), pwlcomp_init(state), "
                    "u = pwlcomp_step(state, w_d, w, T).",
        epilog=_EPILOG)
    _common(p)
    p.add_argument("--out", metavar="DIR", type=_nonempty, required=True,
                   help="output folder, created if needed")

    p = subparsers.add_parser(
        "export-fmu", help="the digital controller as an FMI 2.0/3.0 Co-Simulation FMU",
        description="Write X.fmu: a Co-Simulation FMU around the exported C step (inputs w_d, "
                    "w, T; output u; the fixed communication step Ts), with its sources (so "
                    "that fmpy compile rebuilds it elsewhere) and the binary for this platform "
                    "built with cc. doStep(t_k, Ts) runs one step on the inputs set at t_k, "
                    "after which the output is u_k: held over the next interval, the sampled "
                    "loop's delay.",
        epilog=_EPILOG)
    _common(p)
    p.add_argument("--fmi", type=_fmi, default=2, metavar="{2,3}",
                   help="the FMI version (default: %(default)s)")
    p.add_argument("--source-only", action="store_true",
                   help="no binary: sources only (needs neither a compiler nor FMPy)")
    p.add_argument("--out", metavar="X.fmu", type=_nonempty, required=True,
                   help="the FMU file to write (its folder is created if needed)")


def _common(p) -> None:
    p.add_argument("--config", metavar="FILE.toml", help=_CONFIG_HELP)
    mode = p.add_argument("--mode", default="nn", help=_MODE_HELP)
    mode.choices = _Modes()
    p.add_argument("--precision", default="double", choices=PRECISION_CHOICES,
                   help=_PRECISION_HELP)


def _config(args):
    from ..params import PaperConfig, load_config  # noqa: PLC0415

    cfg = PaperConfig() if args.config is None else load_config(args.config)
    if cfg.sampling is None:
        raise ValueError("argument --config: the configuration has no [sampling] table; the "
                         "controller's sample time is baked into the C code (pwlcomp deploy "
                         "writes a recommended.toml with one)")
    return cfg


def _folder(path: Path, what: str = "--out") -> None:
    """Create ``path`` (a folder), or a ``ValueError`` naming ``what`` (before any work)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"argument {what}: cannot create folder {str(path)!r}: "
                         f"{exc.strerror or exc}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"argument {what}: folder {str(path)!r} is not writable")


def _written(export, target, what: str = "--out"):
    """``export()``; an output that cannot be written as a ``ValueError`` naming ``what``.

    A refusal of ours (a directory where a file goes) names the path it is about; any
    other failure names ``target``, not the temporary file it happened on.
    """
    try:
        return export()
    except (IsADirectoryError, NotADirectoryError, FileExistsError) as exc:
        raise ValueError(f"argument {what}: {str(exc.filename)!r}: {exc.strerror}") from None
    except OSError as exc:
        raise ValueError(f"argument {what}: cannot write {str(target)!r}: "
                         f"{exc.strerror or exc}") from None


def run_export_c(args) -> int:
    """``pwlcomp export-c``: write the controller's C into ``args.out``.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``mode``, ``precision`` and ``out``.

    Returns
    -------
    int
        0.

    Raises
    ------
    ValueError
        For a bad argument, configuration or output folder (the message
        names it).
    """
    from .c import HEADER, SOURCE, export_c, out_folder  # noqa: PLC0415

    cfg = _config(args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"argument --out: {str(out)!r} is a file, not a folder")
    if out.is_dir():  # a directory where a file goes: refused before anything is written
        _written(lambda: out_folder(out, (HEADER, SOURCE), what="--out"), out)
    _folder(out)
    paths = _written(lambda: export_c(cfg, out, mode=args.mode, precision=args.precision), out)
    s = cfg.sampling
    from ..loops.discrete import observes_T  # noqa: PLC0415

    sensing = (f", no torque sensor (T not read: observer tau = {s.observer_tau:g} s)"
               if observes_T(cfg, args.mode) else "")
    print(f"controller for mode {args.mode}, {args.precision}, Ts = {s.Ts:g} s, method "
          f"{s.method}{sensing} (apply its output {s.delay} sample(s) later); wrote:")
    for p in paths:
        print(f"  {p}")
    return 0


def run_export_fmu(args) -> int:
    """``pwlcomp export-fmu``: write the controller as an FMU to ``args.out``.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``mode``, ``precision``, ``fmi``, ``source_only`` and ``out``.

    Returns
    -------
    int
        0.

    Raises
    ------
    ValueError
        For a bad argument, configuration or output path, or a binary that
        cannot be built (the message names the argument).
    """
    from .fmu import export_fmu  # noqa: PLC0415

    cfg = _config(args)
    out = Path(args.out)
    if out.is_dir():
        raise ValueError(f"argument --out: {str(out)!r} is a directory, not a .fmu file")
    if out.suffix != ".fmu":
        raise ValueError(f"argument --out: must name a .fmu file, got {str(out)!r}")
    if cfg.sampling.delay < 1:
        raise ValueError(f"argument --config: [sampling] delay must be >= 1 for an FMU (its "
                         f"output is the command after its step), got {cfg.sampling.delay}")
    _folder(out.parent)
    try:
        path = _written(lambda: export_fmu(cfg, out, fmi=args.fmi, mode=args.mode,
                                           precision=args.precision,
                                           binary=not args.source_only), out)
    except RuntimeError as exc:  # no FMPy headers, no compiler: bad setup, not a bug
        text = str(exc).replace("binary=False for a source-only FMU", "--source-only")
        raise ValueError(text if "--source-only" in text else f"{text} (or --source-only)") \
            from None
    s = cfg.sampling
    u = "u_k" if s.delay == 1 else f"u_(k-{s.delay - 1})"
    print(f"FMI {args.fmi}.0 Co-Simulation FMU of the controller for mode {args.mode}, "
          f"{args.precision}, Ts = {s.Ts:g} s (its output after doStep(t_k) is {u}, the "
          f"delay of {s.delay} sample(s)){', sources only' if args.source_only else ''}; wrote:")
    print(f"  {path}")
    return 0
