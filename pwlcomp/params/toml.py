"""TOML configuration files: read (and write) a :class:`~pwlcomp.PaperConfig`.

A configuration file has up to five tables, each key named as the field of
the dataclass it sets; every table and key is optional and a missing one keeps
the paper's value::

    [plant]                 # PlantParams
    M = 0.015
    B = 0.951
    # [plant.friction]      # Friction (absent: no friction)
    # coulomb = 0.0
    # viscous = 0.0
    # velocity_scale = 0.01

    [pi]                    # PIParams
    Kp = 0.3
    Ki = 1.1

    [filter]                # FilterParams: gain * s / (s + pole)
    pole = 100.0
    gain = 1.0

    [actuator]              # the actuator model; kind defaults to "PiecewiseLinear"
    kind = "PiecewiseLinear"
    breakpoints = [-0.6, 0.0, 0.7]
    slopes = [0.5, 0.7, 1.0, 2.0]
    # kind = "DeadZone": left, right, slope_left, slope_right
    # kind = "Saturation": lower, upper
    # kind = "Backlash": width, slope, initial_output, time_constant

An ``[actuator]`` table replaces the paper's actuator as a whole, so it must
give every field of its kind that has no default (``breakpoints`` and
``slopes`` for a PiecewiseLinear). The fifth table::

    [compensator]           # CompensatorParams
    Kb = 0.4

    [torque_loop]           # TorqueLoopParams (mode "torque_loop"): gain, nominal_slope
    bandwidth_factor = 20.0 # (gain and nominal_slope absent: the rule)

    [adaptive_inverse]      # AdaptiveInverseParams (mode "adaptive_inverse")
    gain = 2000.0           # slope_min, slope_max, initial_slope absent: from the actuator

    [sampling]              # SamplingParams: absent = the continuous loop
    Ts = 0.001              # required in the table
    delay = 1
    w_quantum = 0.0
    T_quantum = 0.0
    method = "euler"        # or "capped"
    # [sampling.observer]   # ObserverParams (absent: a measured T, a torque sensor)
    # tau = 0.002           # the estimate's low-pass (s); 0: none
    # [sampling.observer.plant]   # the observer's model plant (absent: [plant]'s)
    # M = 0.015
    # B = 0.951

Unknown tables or keys, wrong types and bad values raise :class:`ConfigError`
whose message names the file and the key (``pi.Kp``); the values are checked
by the dataclasses themselves, so a file accepts exactly what the Python API
accepts (an integer where a float is expected is fine, ``true`` is not a gain,
``nan``/``inf`` are refused).
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import stat
import tomllib

from .. import _validate as _v
from .compensators import AdaptiveInverseParams, CompensatorParams, TorqueLoopParams
from .loop import FilterParams, Friction, PIParams, PlantParams
from .paper import PaperConfig
from .sampling import ObserverParams, SamplingParams

__all__ = ["ConfigError", "load_config", "loads_config", "dumps_config", "MAX_CONFIG_BYTES"]

#: the largest config file read (a full one is under 1 kB): /dev/zero or a
#: multi-gigabyte file by mistake is refused instead of read into memory
MAX_CONFIG_BYTES = 1 << 20

#: the sub-tables: (the table's dataclass, key) -> the sub-table's dataclass
_NESTED = {(PlantParams, "friction"): Friction, (SamplingParams, "observer"): ObserverParams,
           (ObserverParams, "plant"): PlantParams}

_TABLES = {
    "plant": PlantParams,
    "pi": PIParams,
    "filter": FilterParams,
    "compensator": CompensatorParams,
    "sampling": SamplingParams,
    "torque_loop": TorqueLoopParams,
    "adaptive_inverse": AdaptiveInverseParams,
}


class ConfigError(ValueError):
    """A configuration file cannot be used.

    A ``ValueError``; the attributes ``path``, ``key`` and ``problem`` hold the
    parameters, and the message is ``"<path>: <key>: <problem>"`` (without
    the key when it is ``None``).

    Parameters
    ----------
    path : str
        The file (``"<string>"`` for :func:`loads_config`).
    key : str or None
        The dotted key at fault (``"pi.Kp"``, ``"actuator.slopes[2]"``), or
        ``None`` when the file as a whole is unreadable or malformed.
    problem : str
        What is wrong with it.

    Examples
    --------
    >>> str(ConfigError("servo.toml", "pi.Kp", "must be >= 0, got -1"))
    'servo.toml: pi.Kp: must be >= 0, got -1'
    """

    def __init__(self, path: str, key: str | None, problem: str):
        self.path, self.key, self.problem = path, key, problem
        where = f"{path}: {key}: " if key else f"{path}: "
        super().__init__(where + problem)


def load_config(path) -> PaperConfig:
    """Read a TOML file into a :class:`~pwlcomp.PaperConfig`.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.

    Returns
    -------
    PaperConfig
        The paper's configuration with the file's values put in.

    Raises
    ------
    ConfigError
        If the file is missing, unreadable, not a regular file (a FIFO, a
        device, a directory), larger than :data:`MAX_CONFIG_BYTES` or not valid
        TOML, or a table, key or value is wrong (the message names the file and
        the key).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "c.toml"
    >>> _ = p.write_text("[pi]\\nKp = 0.6\\n")
    >>> load_config(p).pi.Kp
    0.6
    """
    name = os.fspath(path)
    try:
        raw = _read_small_file(name)
    except OSError as exc:
        raise ConfigError(name, None, f"cannot read config file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark is not TOML; drop it
    except UnicodeDecodeError as exc:
        raise ConfigError(name, None, f"not UTF-8 text: {exc.reason} at byte {exc.start}") from None
    return loads_config(text, source=name)


def _read_small_file(name: str) -> bytes:
    """The bytes of a regular file of at most :data:`MAX_CONFIG_BYTES`.

    Opened without blocking (a FIFO would wait for a writer for ever) and
    checked with ``fstat`` on the open file before anything is read; the read
    itself stops one byte past the limit, for files whose size ``stat`` does
    not know (``/proc``).
    """
    fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            kind = ("a directory" if stat.S_ISDIR(st.st_mode)
                    else "a named pipe (FIFO)" if stat.S_ISFIFO(st.st_mode)
                    else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                    else "a socket" if stat.S_ISSOCK(st.st_mode) else "special")
            raise ConfigError(name, None, f"is {kind}, not a regular file; a config file is "
                                          "a TOML text file")
        raw = fh.read(MAX_CONFIG_BYTES + 1)
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(name, None, f"too large: over {MAX_CONFIG_BYTES} bytes (1 MiB); a "
                                      "config file is a few hundred bytes of TOML")
    return raw


def loads_config(text: str, source: str = "<string>") -> PaperConfig:
    """Parse TOML text into a :class:`~pwlcomp.PaperConfig` (see :func:`load_config`).

    Parameters
    ----------
    text : str
        The TOML document.
    source : str
        Name used in error messages.

    Returns
    -------
    PaperConfig

    Raises
    ------
    ConfigError
        For malformed TOML or a wrong table, key or value.

    Examples
    --------
    >>> loads_config("[compensator]\\nKb = 4\\n").compensator.Kb
    4.0
    >>> loads_config("[pi]\\nKq = 1\\n")
    Traceback (most recent call last):
    ...
    pwlcomp.params.toml.ConfigError: <string>: pi.Kq: unknown key; allowed: Ki, Kp, delta, \
feedforward, robust_gain
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(source, None, f"malformed TOML: {exc}") from None
    allowed = (*_TABLES, "actuator")
    parts = {}
    for table, body in doc.items():
        if table not in allowed:
            kind = "table" if isinstance(body, dict) else "top-level key"
            raise ConfigError(
                source, table, f"unknown {kind}; allowed tables: {', '.join(sorted(allowed))}"
            )
        if not isinstance(body, dict):
            raise ConfigError(source, table, f"must be a table [{table}], got {body!r}")
        if table == "actuator":
            parts[table] = _actuator(source, body)
        else:
            parts[table] = _dataclass(source, table, _TABLES[table], body)
    try:  # checks across tables (e.g. the sample time against the filter's pole)
        return PaperConfig(**parts)
    except (TypeError, ValueError) as exc:
        m = re.match(r"PaperConfig\.(\w+)(?:\.(\w+))?(?: = \S+)?[: ]\s*(.*)", str(exc))
        if m is None:  # pragma: no cover - every cross-table check names its field
            raise ConfigError(source, None, str(exc)) from None
        key = m[1] + (f".{m[2]}" if m[2] else "")
        raise ConfigError(source, key, m[3]) from None


# ---------------------------------------------------------------------------
# building blocks
# ---------------------------------------------------------------------------
def _dataclass(source: str, prefix: str, cls, body: dict):
    """Build ``cls`` from a TOML table, naming ``prefix.key`` in any error."""
    names = {f.name for f in dataclasses.fields(cls)}
    for f in dataclasses.fields(cls):
        required = (f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING)
        if required and f.name not in body:
            why = (" (a torque observer, [sampling.observer], runs only on a sampled loop: "
                   "give the sample time)" if cls is SamplingParams and "observer" in body
                   else "")
            raise ConfigError(source, f"{prefix}.{f.name}",
                              f"missing; a [{prefix}] table needs it{why}")
    values = {}
    for key, value in body.items():
        dotted = f"{prefix}.{key}"
        if key not in names:
            raise ConfigError(
                source, dotted, f"unknown key; allowed: {', '.join(sorted(names))}"
            )
        nested = _NESTED.get((cls, key))
        if nested is not None:  # a sub-table: [plant.friction], [sampling.observer], ...
            if not isinstance(value, dict):
                raise ConfigError(source, dotted, f"must be a table [{dotted}], got {value!r}")
            value = _dataclass(source, dotted, nested, value)
            alone = {key: value} | ({"Ts": _ts_of(body)} if cls is SamplingParams else {})
            _construct_nested(source, dotted, cls, alone, key)
        elif isinstance(value, dict):
            raise ConfigError(source, dotted, f"must be a value, got a table {value!r}")
        else:
            # check the key on its own first, so the message names it exactly
            alone = {key: value}
            if cls is SamplingParams and key != "Ts":  # Ts has no default
                alone["Ts"] = _ts_of(body)
            _construct(source, dotted, cls, alone, key)
        values[key] = value
    return _construct(source, prefix, cls, values, None)


def _ts_of(body: dict) -> float:
    """The [sampling] table's ``Ts`` where it is a real number (1.0 otherwise: its own error)."""
    return body.get("Ts", 1.0) if _is_real(body.get("Ts")) else 1.0


def _is_real(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _construct(source, dotted, cls, kwargs, key):
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(source, dotted, _problem(str(exc), cls, key)) from None


def _construct_nested(source, dotted, cls, kwargs, key):
    """``cls(**kwargs)`` for a sub-table ``key``; an error names ``dotted.<field>`` it is about.

    (``SamplingParams.observer.tau must be ...`` is ``sampling.observer.tau``.)
    """
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        m = re.match(rf"{cls.__name__}\.{key}\.(\w+) (.*)", str(exc), re.S)
        if m is None:
            raise ConfigError(source, dotted, _problem(str(exc), cls, key)) from None
        raise ConfigError(source, f"{dotted}.{m[1]}", m[2]) from None


def _problem(message: str, cls, key) -> str:
    """Strip the ``Class.key `` prefix that the validators put in front."""
    if key is not None:
        for prefix in (f"{cls.__name__}.{key} ", f"{key} "):
            if message.startswith(prefix):
                return message[len(prefix):]
    return message


def _actuator_classes() -> dict:
    """``kind -> class`` for every concrete actuator model of :mod:`pwlcomp.nonlinearity`."""
    from .. import nonlinearity

    out: dict[str, type] = {}
    for name in nonlinearity.__all__:
        obj = getattr(nonlinearity, name)
        if (isinstance(obj, type) and issubclass(obj, nonlinearity.Nonlinearity)
                and obj is not nonlinearity.Nonlinearity and dataclasses.is_dataclass(obj)):
            out[name] = obj
    return out


def _actuator(source: str, body: dict):
    classes = _actuator_classes()
    kind = body.get("kind", "PiecewiseLinear")
    if not isinstance(kind, str) or kind not in classes:  # a list is not even hashable
        raise ConfigError(
            source, "actuator.kind",
            f"unknown actuator kind {kind!r}; known: {', '.join(classes)}",
        )
    cls = classes[kind]
    params = [f for f in dataclasses.fields(cls) if f.init]
    names = [f.name for f in params]
    for key in body:
        if key != "kind" and key not in names:
            raise ConfigError(
                source, f"actuator.{key}",
                f"unknown key for kind {kind!r}; allowed: kind, {', '.join(names)}",
            )
    for f in params:
        required = (f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING)
        if required and f.name not in body:
            raise ConfigError(source, f"actuator.{f.name}",
                              f"missing; an [actuator] of kind {kind!r} needs it")
    kwargs = {}
    for key, value in body.items():
        if key == "kind":
            continue
        if isinstance(value, dict):
            raise ConfigError(source, f"actuator.{key}",
                              f"must be a value, got a table {value!r}")
        kwargs[key] = tuple(value) if isinstance(value, list) else value
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        msg = str(exc)
        # the models' messages start with the field, maybe after the class:
        # "slopes[2] must be > 0", "DeadZone.left must be < 0"
        field_re = "|".join(re.escape(n) for n in names)
        m = re.match(rf"(?:{re.escape(cls.__name__)}\.)?({field_re})(\[\d+\])?\s+(.*)", msg)
        if m:
            raise ConfigError(source, f"actuator.{m[1]}{m[2] or ''}", m[3]) from None
        raise ConfigError(source, "actuator", msg) from None


# ---------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------
def dumps_config(config: PaperConfig) -> str:
    """Render a configuration as TOML text that :func:`loads_config` reads back.

    Parameters
    ----------
    config : PaperConfig
        Any configuration whose actuator is one of the models of
        :mod:`pwlcomp.nonlinearity`.

    Returns
    -------
    str
        Every parameter, one table per part.

    Raises
    ------
    TypeError
        If ``config`` is not a PaperConfig or its actuator cannot be written.

    Examples
    --------
    >>> cfg = PaperConfig()
    >>> loads_config(dumps_config(cfg)) == cfg
    True
    """
    _v.instance("config", config, PaperConfig)
    if type(config.actuator).__name__ not in _actuator_classes():
        raise TypeError(f"cannot write the actuator {config.actuator!r} to TOML")
    data = config.to_dict()
    lines: list[str] = []
    for table in ("plant", "pi", "filter", "actuator", "compensator", "sampling", "torque_loop",
                  "adaptive_inverse"):
        if data[table] is None:  # no [sampling]: a continuous loop
            continue
        _table(lines, table, data[table])
    return "\n".join(lines)


#: the keys of a table that are its sub-tables (written after the table's values)
_SUBTABLES = ("friction", "observer", "plant")


def _table(lines: list, name: str, body: dict) -> None:
    """``[name]`` and its values, then each sub-table that is set (``[name.key]``)."""
    subs = {k: v for k, v in body.items() if k in _SUBTABLES and isinstance(v, dict)}
    lines.append(f"[{name}]")
    lines += [f"{k} = {_toml_value(v)}" for k, v in body.items()
              if v is not None and k not in subs]
    lines.append("")
    for key, sub in subs.items():
        _table(lines, f"{name}.{key}", sub)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):  # pragma: no cover - the dataclasses refuse these
            raise ValueError(f"cannot write a non-finite value {v!r}")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")
