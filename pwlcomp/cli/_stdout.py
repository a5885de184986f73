"""Standard output while a command runs: a full disk or a closed pipe is one line."""

from __future__ import annotations

import codecs
import os
import sys
import unicodedata

__all__ = []

#: what the command prints beyond ASCII, and its ASCII form for a terminal that has
#: only ASCII (PYTHONIOENCODING=ascii, LANG=C on an old system)
_ASCII = {"°": " deg", "·": "*", "±": "+/-", "≤": "<=", "≥": ">=", "−": "-", "×": "x",
          "→": "->", "—": "--", "–": "-", "…": "...", "√": "sqrt", "∞": "inf", "δ": "delta",
          "ω": "w", "θ": "theta", "μ": "u", "σ": "sigma", "τ": "tau", "κ": "kappa",
          "‖": "||", "²": "^2", "\u0303": "~", "\u0302": "^", "\u0307": "'"}
#: the error handler that writes them so (registered once, by name)
_ASCII_ERRORS = "pwlcomp-ascii"


def _to_ascii(error: UnicodeError) -> tuple[str, int]:
    """A codec error handler: each character the stream cannot encode, as ASCII."""
    if not isinstance(error, UnicodeEncodeError):  # only ever registered for writing
        raise error
    out = []
    for ch in error.object[error.start:error.end]:
        if ch in _ASCII:
            out.append(_ASCII[ch])
            continue
        plain = unicodedata.normalize("NFKD", ch).encode("ascii", "ignore").decode()
        out.append(plain or "?")
    return "".join(out), error.end


codecs.register_error(_ASCII_ERRORS, _to_ascii)


def _degrade_to_ascii(stream) -> None:
    """Let ``stream`` write what it cannot encode as ASCII (``° -> deg``, ``± -> +/-``)
    instead of raising UnicodeEncodeError half-way through a table or a help text."""
    encoding = getattr(stream, "encoding", None)
    if encoding is None or not hasattr(stream, "reconfigure"):
        return
    try:
        "".join(_ASCII).encode(encoding)
    except (UnicodeEncodeError, LookupError):
        try:
            stream.reconfigure(errors=_ASCII_ERRORS)
        except (ValueError, OSError, AttributeError):  # closed, or not reconfigurable
            pass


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
