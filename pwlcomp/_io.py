"""Files written whole or not at all, and strict JSON.

Every file pwlcomp writes (figures, reports, JSON) goes through
:func:`atomic_write_bytes`: a temporary file in the target folder, renamed into
place, so a reader never sees half a file. JSON has no infinity or NaN:
:func:`to_jsonable` writes them as ``null``.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import signal
import tempfile
import threading
from pathlib import Path

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_set", "to_jsonable",
           "json_text", "save_figure", "figure_bytes"]


def _stage(path: Path, data: bytes) -> str:
    """``data`` written and synced to a temporary file beside ``path``; its name."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual mode
    except BaseException:
        _unlink(tmp)
        raise
    return tmp


def _unlink(path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


@contextlib.contextmanager
def _interrupts_deferred():
    """Hold Ctrl-C (SIGINT) back for the few renames of a commit, then deliver it; and
    SIGTERM too where Python handles it (the command line turns it into Ctrl-C). A signal
    this process ignores (a background job's SIGINT) or leaves to the system is left as
    it is: holding it would turn it into an interrupt."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []

    def hold(signum, frame):
        caught.append(signum)

    previous = {sig: signal.signal(sig, hold) for sig in (signal.SIGINT, signal.SIGTERM)
                if callable(signal.getsignal(sig))}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if caught:
            raise KeyboardInterrupt


def atomic_write_set(folder, files, *, remove=()) -> list[Path]:
    """Write several files into ``folder`` as one set: all new, or all as they were.

    Every file is first written to a temporary name in ``folder`` (a failure or
    an interrupt there removes the temporary files and leaves the folder
    untouched); then each old file is renamed aside and the new one into place,
    with Ctrl-C held back for those few renames, and a failure among them renames
    the old files back. So after an error or an interrupt the folder holds the
    previous set, complete, and after success the new one; no temporary file is
    left either way. The files named in ``remove`` (a previous set's files that
    the new set does not have, e.g. a ``recommended.toml`` a new run did not
    make) leave in the same commit: renamed aside with the others, deleted once
    the new set is in place, put back if it fails. Other files in ``folder`` are
    not touched.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder; it must exist.
    files : sequence of (str, bytes)
        File names (in ``folder``) and contents.
    remove : iterable of str
        File names (in ``folder``) of the previous set to remove if they exist;
        a name also in ``files`` is written, not removed.

    Returns
    -------
    list of pathlib.Path
        The files written, in the order given.

    Raises
    ------
    OSError
        If a file cannot be written or removed (the folder is then as it was).
    """
    folder = Path(folder)
    targets = [folder / name for name, _ in files]
    gone = [folder / name for name in dict.fromkeys(remove)
            if name not in {n for n, _ in files} and (folder / name).exists()]
    staged = []
    try:
        for path, (_, data) in zip(targets, files, strict=True):
            staged.append(_stage(path, data))
    except BaseException:
        for tmp in staged:
            _unlink(tmp)
        raise
    done = []  # (target, its old content's aside name or None)
    with _interrupts_deferred():
        try:
            for path, tmp in zip(targets, staged, strict=True):
                aside = None
                if path.exists():
                    aside = tmp[: -len(".tmp")] + ".old"  # unique: mkstemp made tmp
                    os.replace(path, aside)
                done.append((path, aside))
                os.replace(tmp, path)
            for path in gone:  # aside under a unique name, as the replaced files
                fd, aside = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.",
                                             suffix=".old")
                os.close(fd)
                done.append((None, aside))  # registered first: removed if the move fails
                os.replace(path, aside)
                done[-1] = (path, aside)
        except BaseException:
            for path, aside in reversed(done):  # put the old set back
                if path is None:
                    _unlink(aside)
                elif aside is not None:
                    os.replace(aside, path)
                elif path.exists():
                    _unlink(path)
            for tmp in staged:
                _unlink(tmp)
            raise
        for _, aside in done:  # committed: the old set can go
            if aside is not None:
                _unlink(aside)
    return targets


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
    tmp = _stage(path, data)
    try:
        os.replace(tmp, path)
    except BaseException:
        _unlink(tmp)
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

    Parameters
    ----------
    obj : object
        Dicts (keys become strings), lists, tuples and arrays (become lists)
        are converted recursively; numpy bools, integers and floats become
        Python ones; anything else is returned as it is.

    Returns
    -------
    object
        The converted data.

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


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Render ``fig`` in the format of ``path``'s suffix and write it atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or os.PathLike
        Target file; its suffix (``.png``, ``.svg``, ``.pdf``, ...) is the
        format, and its folder must exist.
    dpi : int
        Resolution of raster formats.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        If matplotlib does not know the suffix.
    OSError
        If the file cannot be written.
    """
    path = Path(path)
    return atomic_write_bytes(path, figure_bytes(fig, path.suffix.lstrip(".").lower(), dpi))


def figure_bytes(fig, fmt: str = "png", dpi: int = 110) -> bytes:
    """``fig`` rendered in memory (nothing is written).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    fmt : str
        A format matplotlib knows (``"png"``, ``"svg"``, ``"pdf"``, ...).
    dpi : int
        Resolution of raster formats.

    Returns
    -------
    bytes
        The file's content.

    Raises
    ------
    ValueError
        If matplotlib does not know ``fmt``.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()
