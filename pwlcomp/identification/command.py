"""The ``pwlcomp identify`` command: a CSV log in, ``actuator.toml``, ``identify.json`` and
``identify.png`` out.

::

    pwlcomp identify --data LOG.csv --columns u,T --out DIR
    pwlcomp identify --data LOG.csv --columns u,w --dt 0.001 --config PLANT.toml --out DIR

``actuator.toml`` holds the fitted ``[actuator]`` table (and the ``[plant]`` of
``--config``, if given) and is accepted by ``--config`` as it is. Exit status as for the
other subcommands: 2 for bad input, with one line on stderr naming the option, file,
column or row; 1 when no model can be fitted. The three files are written as one set.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

__all__ = ["add_parser", "run", "actuator_toml"]

PROG = "pwlcomp identify"


def _segments(text: str):
    if text == "auto":
        return text
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be 'auto' or a whole number, got {text!r}") \
            from None
    if not 1 <= v <= 16:
        raise argparse.ArgumentTypeError(f"must be in 1 ... 16, got {text!r}")
    return v


def _count(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if not 1 <= v <= 16:
        raise argparse.ArgumentTypeError(f"must be in 1 ... 16, got {text!r}")
    return v


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") \
            from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive, finite number of seconds, got "
                                         f"{text!r}")
    return v


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``identify`` subcommand to ``pwlcomp``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The subcommand's parser.
    """
    p = subparsers.add_parser(
        "identify", help="fit the actuator's piecewise-linear map to a measured log",
        description="Fit T = P(u) to a CSV log of the command u and the measured torque T, "
                    "or the speed w (then --dt or a column t, and --config with the plant's "
                    "[plant] M and B: only P/B is identifiable from speed, B sets the scale). "
                    "The number of segments is chosen by the BIC, a dead zone or a "
                    "saturation when it explains the data better. Write actuator.toml (an "
                    "[actuator] table that --config accepts, plus the plant if given), "
                    "identify.json (every field of the fit) and identify.png into DIR.",
        epilog="exit status: 0 ok; 2 bad input (an option, the log, the config), with one "
               "line on stderr; 1 no model could be fitted; 3 an internal error")
    p.add_argument("--data", metavar="LOG.csv", required=True,
                   help="the log: a CSV file whose header row names its columns")
    p.add_argument("--columns", metavar="u,T|u,w", required=True,
                   help="the command's column and the torque's (T) or the speed's (w); a "
                        "header with other names: e.g. cmd,T=torque or cmd,w=speed")
    p.add_argument("--dt", metavar="S", type=_seconds,
                   help="sample time of a speed log (default: from a column t)")
    p.add_argument("--config", metavar="PLANT.toml",
                   help="a config file whose [plant] table (M, B) is the logged servo: "
                        "required for a speed log, written into actuator.toml if given")
    p.add_argument("--segments", metavar="auto|N", type=_segments, default="auto",
                   help="number of segments, or auto (the BIC's choice; default)")
    p.add_argument("--max-segments", metavar="N", type=_count, default=8,
                   help="the most segments auto tries (default: %(default)s)")
    p.add_argument("--reconstruct", choices=("auto", "zoh", "derivative"), default="auto",
                   help="how a speed log's T is found: zoh (u held over each sample), "
                        "derivative (u smooth), auto (zoh if u repeats; default)")
    p.add_argument("--seed", metavar="N", type=_seed, default=0,
                   help="seed of the breakpoint search (default: %(default)s)")
    p.add_argument("--out", metavar="DIR", required=True, type=Path,
                   help="output folder, created if needed")
    return p


def _plant(args):
    """The plant of ``--config`` (``None`` without one); its file must have ``[plant]``."""
    if args.config is None:
        return None
    import tomllib

    from ._deps import ConfigError, load_config

    cfg = load_config(args.config)  # a bad file: ConfigError, named by the caller
    try:
        with open(args.config, "rb") as fh:
            has_plant = "plant" in tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as exc:  # pragma: no cover - read just above
        raise ConfigError(args.config, None, str(exc)) from None
    if not has_plant:
        raise ValueError(f"argument --config: {args.config} has no [plant] table; the fit "
                         "needs the logged servo's M and B (or no --config for a torque log)")
    return cfg.plant


def _inputs(args):
    """The fit's keyword arguments from the log and the options."""
    from .log import read_log

    log = read_log(args.data, args.columns)
    plant = _plant(args)
    kwargs = dict(segments=args.segments, max_segments=args.max_segments, seed=args.seed)
    if log.w is None:
        return log, plant, dict(kwargs, T=log.T)
    dt = args.dt if args.dt is not None else log.dt
    if dt is None:
        raise ValueError(f"argument --dt: a speed log (column {log.names['w']!r}) needs the "
                         "sample time: give --dt S, or a column t in the log")
    if plant is None:
        raise ValueError(f"argument --config: a speed log (column {log.names['w']!r}) needs "
                         "the plant's M and B: give --config PLANT.toml with a [plant] table")
    return log, plant, dict(kwargs, w=log.w, dt=dt, plant=plant, reconstruct=args.reconstruct)


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v))


def actuator_toml(fit, plant=None, source: str = "") -> str:
    """The ``[actuator]`` table of a fit (and ``[plant]``), as ``--config`` reads it.

    Parameters
    ----------
    fit : ActuatorFit
        The fit.
    plant : PlantParams, optional
        Written as the ``[plant]`` table (with ``[plant.friction]`` if it has friction).
    source : str
        The log's name, for the header comment.

    Returns
    -------
    str
        TOML text.
    """
    lo, hi = fit.covered
    lines = [f"# pwlcomp identify: the actuator fitted to {source or 'a log'}",
             f"# {fit.kind}, {fit.segments} segment(s), {fit.samples} samples (T "
             f"{fit.reconstruction}), rms residual {fit.rms_residual:.3g}",
             f"# identified for u in [{lo:.6g}, {hi:.6g}] only: outside it the map "
             "extrapolates its outer slopes", ""]
    if plant is not None:
        lines += ["[plant]", f"M = {plant.M!r}", f"B = {plant.B!r}", ""]
        if plant.friction is not None:
            f = plant.friction
            lines += ["[plant.friction]", f"coulomb = {f.coulomb!r}", f"viscous = {f.viscous!r}",
                      f"velocity_scale = {f.velocity_scale!r}", ""]
    lines.append("[actuator]")
    lines += [f"{k} = {_toml_value(v)}" for k, v in fit.actuator.to_dict().items()]
    return "\n".join(lines) + "\n"


def _prepare(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"argument --out: cannot create folder {str(out)!r}: "
                         f"{exc.strerror or exc}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"argument --out: folder {str(out)!r} is not writable")


def _fit(kwargs):
    from .identify import identify_actuator

    try:
        return identify_actuator(kwargs.pop("u"), **kwargs)
    except ValueError as exc:
        if str(exc).startswith("segments = "):
            raise ValueError(f"argument --segments: {exc}") from None
        raise


def run(args) -> int:
    """Run ``pwlcomp identify`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        From the parser of :func:`add_parser`.

    Returns
    -------
    int
        0 on success, 1 when no model can be fitted. Bad input raises ``ValueError``
        (a :class:`~pwlcomp.identification.log.LogError`, a ``ConfigError``) with one
        line naming the option, file, column or row: the ``pwlcomp`` command exits 2.

    Raises
    ------
    ValueError
        For bad input (see above).
    """
    from ._deps import _io
    from .figure import identify_figure
    from .identify import IdentificationError, fitted_pairs

    log, plant, kwargs = _inputs(args)
    _prepare(args.out)
    kwargs["u"] = log.u
    pair_args = {k: kwargs[k] for k in ("T", "w", "dt", "plant", "reconstruct") if k in kwargs}
    try:
        fit = _fit(dict(kwargs))
    except IdentificationError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    if fit.segments == 1 and args.segments == "auto":
        lo, hi = fit.covered
        raise ValueError(f"{args.data}: column {log.names['u']!r}: its range [{lo:.4g}, "
                         f"{hi:.4g}] covers no breakpoint (one line of slope "
                         f"{fit.slopes[0]:.4g} fits the data); log a wider range of u")
    u, T, _, _ = fitted_pairs(log.u, **pair_args)
    report = dict(fit.to_dict(), data=str(args.data), columns=log.names,
                  dt=kwargs.get("dt"), plant=None if plant is None else {
                      "M": plant.M, "B": plant.B})
    files = [("actuator.toml", actuator_toml(fit, plant, str(args.data)).encode()),
             ("identify.json", _io.json_text(report).encode()),
             ("identify.png", _io.figure_bytes(identify_figure(fit, u, T)))]
    try:
        paths = _io.atomic_write_set(args.out, files)
    except OSError as exc:
        raise ValueError(f"argument --out: cannot write into {str(args.out)!r}: "
                         f"{exc.strerror or exc}") from None
    for w in fit.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    print(fit.summary(warnings=False))
    print("wrote:")
    for p in paths:
        print(f"  {p}")
    return 0
