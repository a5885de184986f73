"""The ``pwlcomp`` command: ``reproduce``, ``simulate``, ``analyze``, ``deploy``, ``export-c``.

``python -m pwlcomp`` is the same command. Every subcommand has ``--help``.

Exit status: 0 on success; 2 for bad input (a usage error, a bad config
file, an output path that cannot be written), always with one line on
stderr that names the argument, file or key; 1 when a simulation fails (or
memory runs out); 3 for an unexpected internal error (a bug: one line that
says so; ``PWLCOMP_TRACEBACK=1`` shows the traceback), a ``ValueError`` that
numpy, scipy or python-control raised and pwlcomp did not word as a message
about the input included; 130 on Ctrl-C or SIGTERM. No
traceback is shown for any of these. Warnings (pwlcomp's, such as an
unbounded run, :class:`pwlcomp.UnboundedRunWarning`, and the solver's)
are one line each on stderr too.
"""

from __future__ import annotations

import atexit
import gc
import os
import signal
import sys
import threading
import warnings

from .. import _stop
from ._args import PROG, UsageError
from ._stdout import (
    _RESULTS_ON_STDOUT,
    _degrade_to_ascii,
    _fail,
    _silence_stdout,
    _Stdout,
    _StdoutError,
)
from .commands import COMMANDS
from .parser import build_parser

__all__ = ["main", "run", "build_parser", "COMMANDS"]


def _interrupt(signum, frame):
    _stop.request()  # kept even if this raise lands in a C callback and is swallowed there
    raise KeyboardInterrupt


def _terminate_as_interrupt():
    """SIGTERM while a command runs is Ctrl-C: the same cleanup (a pool's workers are
    ended, files are written whole or not at all) and exit 130, instead of dying at
    once with the workers left running; Ctrl-C gets the same handler, which also sets
    :mod:`pwlcomp._stop`'s flag (an interrupt swallowed inside a C callback is still
    honoured at the next job). A signal this process was started ignoring keeps being
    ignored: a shell starts a background job (``pwlcomp bench &`` in a script, ``nohup``)
    with SIGINT ignored so that the terminal's Ctrl-C is not its to take, and Python keeps
    such a SIGINT ignored too. Returns the handlers to put back, by signal (``None`` off
    the main thread, where no handler can be set)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    _stop.clear()
    return {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGTERM, signal.SIGINT)
            if signal.getsignal(sig) is not signal.SIG_IGN}


def _interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` is, or was caused by, a KeyboardInterrupt (Ctrl-C or SIGTERM
    during compiled code arrives as a SystemError whose cause is the interrupt)."""
    seen = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        if isinstance(link, KeyboardInterrupt):
            return True
        seen.add(id(link))
        link = link.__cause__ or link.__context__
    return False


def _raised_outside(exc: BaseException) -> str | None:
    """The package (``scipy``, ``control``, ...) whose code raised ``exc``, or ``None``
    when pwlcomp's own code (or Python itself, called from it) raised it."""
    tb = exc.__traceback__
    if tb is None:
        return None
    while tb.tb_next is not None:
        tb = tb.tb_next
    module = tb.tb_frame.f_globals.get("__name__", "")
    top = module.split(".")[0]
    return None if top in ("pwlcomp", "argparse", "") else top


def run() -> None:
    """The ``pwlcomp`` command (and ``python -m pwlcomp``): :func:`main`, then exit.

    In this process of its own, a command that builds or analyses a loop imports
    python-control with the garbage collector paused, then frozen (:func:`_import_frozen`).
    The command leaves without the interpreter's teardown, which frees every module
    and object one by one: after python-control and scipy are imported that takes
    0.4-0.5 s, a tenth of ``pwlcomp deploy``, for nothing a finished command needs.
    What the teardown would do that matters is done first: the streams are flushed and
    the ``atexit`` handlers run (multiprocessing's, temporary directories'). A stream
    that cannot be flushed (a closed pipe) leaves the usual way.

    An interrupted command (status 130) leaves at once, without even those:
    concurrent.futures joins its pools' manager threads at exit, and one whose worker
    was ended while it wrote a result waits in ``recv()`` for the rest of that message
    for ever (1 run in 4 of ``pwlcomp reproduce`` + SIGTERM under the test suite).
    Nothing is lost: the files are written whole or not at all before, and the workers
    end with their parent (``PR_SET_PDEATHSIG``).

    Raises
    ------
    SystemExit
        With :func:`main`'s status, when a stream could not be flushed.
    """
    global _FREEZE_IMPORTS
    _FREEZE_IMPORTS = True  # this process ends with the command (below)
    status = main()
    flushed = True
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):
            flushed = False
    if status == 130:
        os._exit(130)
    if flushed:
        atexit._run_exitfuncs()
        os._exit(status)
    raise SystemExit(status)


#: set by :func:`run` (the command's own process): :func:`main` may then freeze what it imports
_FREEZE_IMPORTS = False
#: the commands that build or analyse a loop, and so import python-control (identify does not)
_IMPORT_CONTROL = frozenset(COMMANDS) - {"identify"}


def _import_frozen() -> None:
    """Import python-control (and with it scipy.signal and matplotlib) with the cyclic
    garbage collector off, then freeze what is loaded.

    Those imports make a few hundred thousand objects, and the collector's passes over
    them while they load cost 0.3-0.4 s of the 1.5 s; frozen (:func:`gc.freeze`), later
    passes skip them too, and forked workers do not copy the pages a pass would touch.
    Only in the command's own process (:func:`run`): frozen objects are never freed, which
    a long-lived caller of :func:`main` (a test session) must not pay for.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        import control  # noqa: F401, PLC0415 - loaded here, under the collector's pause
    finally:
        gc.freeze()
        if enabled:
            gc.enable()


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
    for stream in (sys.stdout, sys.stderr):  # before --help, which prints '±'
        _degrade_to_ascii(stream)
    parser = build_parser()
    args = parser.parse_args(argv)
    where = f"{PROG} {args.command}"
    from .. import _mpl
    from ..errors import PwlcompWarning, SimulationError
    from ..params.toml import ConfigError

    said: set = set()

    def one_line_warning(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        if not issubclass(category, PwlcompWarning):  # e.g. scipy's lsoda complaints
            text = f"{category.__name__}: {text}"
        if text in said:  # each warning once per command (a simulate resets the registry)
            return
        said.add(text)
        print(f"{where}: warning: {text}", file=sys.stderr if file is None else file)

    if sys.stdout is None and args.command in _RESULTS_ON_STDOUT:  # e.g. `pwlcomp ... >&-`
        return _fail(where, f"standard output is closed, and {where} prints its results "
                            "there; redirect it to a file instead", 2)
    real_stdout = sys.stdout
    previous_term = _terminate_as_interrupt()
    try:
        if real_stdout is not None:
            sys.stdout = _Stdout(real_stdout)
        with warnings.catch_warnings():
            warnings.showwarning = one_line_warning
            _mpl.warn_if_ignored()  # a bad MPLBACKEND, ignored: one line like the others
            if _FREEZE_IMPORTS and args.command in _IMPORT_CONTROL:
                _import_frozen()  # (after the handlers: a SIGTERM while importing is 130)
            status = COMMANDS[args.command](args)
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
        outside = _raised_outside(exc)
        if outside is None:
            return _fail(where, str(exc), 2)
        # numpy's, scipy's or python-control's own refusal that pwlcomp did not turn into
        # a message about the input: not "bad input" (it names nothing of it), a bug
        if os.environ.get("PWLCOMP_TRACEBACK"):
            raise
        return _fail(where, f"internal error (please report it): {outside} raised "
                            f"{type(exc).__name__}: {exc} (PWLCOMP_TRACEBACK=1 shows the "
                            "traceback)", 3)
    except KeyboardInterrupt:
        return _fail(where, "interrupted", 130)
    except SystemError as exc:  # Ctrl-C (or SIGTERM) inside a compiled loop: numba's
        if _interrupted(exc):    # dispatcher wraps the KeyboardInterrupt in a SystemError
            return _fail(where, "interrupted", 130)
        if os.environ.get("PWLCOMP_TRACEBACK"):
            raise
        return _fail(where, f"internal error (please report it): SystemError: {exc} "
                            "(PWLCOMP_TRACEBACK=1 shows the traceback)", 3)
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
        for sig, handler in (previous_term or {}).items():
            signal.signal(sig, handler)
        _stop.clear()
