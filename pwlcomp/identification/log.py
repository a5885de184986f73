"""Reading a measured log: a CSV file with a header row that names its columns.

``read_log(path, "u,T")`` returns the two columns as float arrays; ``"u,w"`` a speed
log; ``"cmd,T=torque_Nm"`` reads the column ``torque_Nm`` as the torque (a role
``u=``, ``T=`` or ``w=`` before a name, where the header's names are not ``u``, ``T``,
``w``). A column ``t`` (if present) gives the sample time of a speed log when it is
evenly spaced. Every problem is a :class:`LogError` naming the file and the
column, row or option; rows are numbered as lines of the file (the header is row 1).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

import numpy as np

__all__ = ["LogError", "Log", "read_log", "parse_columns", "MIN_ROWS"]

#: the fewest data rows a log must have
MIN_ROWS = 50
#: the roles of the columns: the command, then the torque or the speed
ROLES = ("u", "T", "w")


class LogError(ValueError):
    """A log that cannot be used; the message names the file and the column or row."""


@dataclass(frozen=True)
class Log:
    """The columns of a log that the fit needs.

    Parameters
    ----------
    u : numpy.ndarray
        The command.
    T : numpy.ndarray or None
        The torque (a torque log).
    w : numpy.ndarray or None
        The speed (a speed log).
    dt : float or None
        The sample time read from a time column, if there is one.
    names : dict
        ``role -> column name`` as read.
    """

    u: np.ndarray
    T: np.ndarray | None
    w: np.ndarray | None
    dt: float | None
    names: dict


def parse_columns(spec: str) -> dict[str, str]:
    """``"u,T"`` or ``"cmd,w=speed"`` as ``{role: column name}``.

    Parameters
    ----------
    spec : str
        Two comma-separated items: the command's column, then the torque's or the
        speed's; each a role (``u``, ``T``, ``w``), a name (the first item: the command),
        or ``role=name``.

    Returns
    -------
    dict
        ``{"u": ..., "T": ...}`` or ``{"u": ..., "w": ...}``.

    Raises
    ------
    LogError
        For anything else (the message names ``--columns``).

    Examples
    --------
    >>> parse_columns("u,T"), parse_columns("cmd,w=speed")
    ({'u': 'u', 'T': 'T'}, {'u': 'cmd', 'w': 'speed'})
    """
    items = [s.strip() for s in spec.split(",")]
    if len(items) != 2 or not all(items):
        raise LogError(f"argument --columns: must be two column names, u,T or u,w, got "
                       f"{spec!r}")
    out: dict[str, str] = {}
    for pos, item in enumerate(items):
        role, _, name = item.partition("=")
        if not name:
            role, name = (item if item in ROLES else ("u" if pos == 0 else "")), item
        if role not in ROLES or (pos == 0) != (role == "u") or not name.strip():
            raise LogError(f"argument --columns: {item!r} must be "
                           + ("the command's column (u or u=NAME)" if pos == 0 else
                              "the torque's or the speed's column (T, w, T=NAME or w=NAME)")
                           + f", got {spec!r}")
        out[role] = name.strip()
    return out


def _header(path: str, rows) -> list[str]:
    try:
        header = next(rows)
    except StopIteration:
        raise LogError(f"{path}: the file is empty; a log is a CSV file with a header row "
                       "naming its columns") from None
    return [h.strip().lstrip("\ufeff") for h in header]


def _column(path: str, table, header, role: str, name: str) -> np.ndarray:
    if name not in header:
        raise LogError(f"{path}: column {name!r} ({_ROLE_NAMES[role]}) is not in the header "
                       f"({', '.join(header)})")
    j = header.index(name)
    out = np.empty(len(table))
    for i, (line, row) in enumerate(table):
        cell = row[j].strip() if j < len(row) else ""
        try:
            v = float(cell)
        except ValueError:
            raise LogError(f"{path}: row {line}, column {name!r}: not a number: {cell!r}") \
                from None
        if not math.isfinite(v):
            raise LogError(f"{path}: row {line}, column {name!r}: {cell!r} is not finite "
                           "(a NaN or infinite value); remove the row or fill it in")
        out[i] = v
    return out


_ROLE_NAMES = {"u": "the command", "T": "the torque", "w": "the speed", "t": "the time"}


def _sample_time(path: str, t: np.ndarray, name: str) -> float:
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not dt > 0 or np.max(np.abs(steps - dt)) > 1e-6 * dt + 1e-12:
        raise LogError(f"{path}: column {name!r} (the time) is not evenly spaced (steps from "
                       f"{steps.min():.6g} to {steps.max():.6g} s); resample the log or give "
                       "--dt")
    return dt


def read_log(path, columns: str) -> Log:
    """The columns ``columns`` of the CSV log at ``path``, checked.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file: a header row, then one row per sample.
    columns : str
        Which columns, as :func:`parse_columns` reads them (``"u,T"``, ``"u,w"``).

    Returns
    -------
    Log

    Raises
    ------
    LogError
        If the file cannot be read, a column is missing, a cell is not a number or not
        finite, a row is short, or there are fewer than :data:`MIN_ROWS` rows.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = p.write_text("u,T\\n" + "".join(f"{k / 50},{k / 25}\\n" for k in range(60)))
    >>> log = read_log(p, "u,T")
    >>> len(log.u), float(log.T[-1])
    (60, 2.36)
    """
    roles = parse_columns(columns)
    name = os.fspath(path)
    try:
        with open(name, newline="", encoding="utf-8-sig") as fh:
            rows = csv.reader(fh)
            header = _header(name, rows)
            table = [(k + 2, row) for k, row in enumerate(rows) if any(c.strip() for c in row)]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        why = getattr(exc, "strerror", None) or str(exc)
        raise LogError(f"{name}: cannot read the log: {why}") from None
    if len(table) < MIN_ROWS:
        raise LogError(f"{name}: {len(table)} data row(s); a fit needs at least {MIN_ROWS}")
    data = {role: _column(name, table, header, role, col) for role, col in roles.items()}
    dt = None
    if "w" in roles and "t" in header:
        dt = _sample_time(name, _column(name, table, header, "t", "t"), "t")
    return Log(u=data["u"], T=data.get("T"), w=data.get("w"), dt=dt, names=roles)
