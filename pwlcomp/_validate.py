"""Shared validators: the one place where a parameter is checked.

Every public dataclass and factory calls these, so that every bad value gets
the same kind of message: it names the parameter and repeats the value.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

__all__ = ["real", "real_or_none", "integer", "boolean", "real_sequence", "reject_unknown",
           "choice", "instance", "shown"]


def real(
    name: str,
    value,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    finite: bool = True,
) -> float:
    """Return ``value`` as a float after checking it.

    Raises ``TypeError`` for anything that is not a real number (``bool``
    included: ``True`` is not a gain) and ``ValueError`` for NaN, infinities
    (unless ``finite=False``) and sign violations.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    v = _float(value)
    if math.isnan(v) or (finite and math.isinf(v)):
        raise ValueError(f"{name} must be finite, got {shown(value)}")
    if positive and not v > 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonnegative and not v >= 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def real_or_none(value) -> float | None:
    """``value`` as a float if it is a real number or a one-element array, else None.

    For values returned by user callables (references, disturbances), which are
    checked and reported by their callers; ``bool`` is not a number here either.
    """
    if hasattr(value, "size") and hasattr(value, "reshape") and value.size == 1:
        value = value.reshape(()).item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    return _float(value)


def _float(value) -> float:
    """``float(value)``, with an integer beyond the float range as ``±inf``
    (``float(10**400)`` raises ``OverflowError``; callers then refuse it as
    non-finite, naming the parameter)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def shown(value) -> str:
    """``repr(value)`` for a message; a huge integer shortened to its first digits and
    its length (a 400-digit value would fill the terminal)."""
    text = repr(value)
    if isinstance(value, numbers.Integral) and len(text) > 40:
        return f"{text[:12]}... (an integer of {len(str(abs(int(value))))} digits)"
    return text


def integer(name: str, value, *, minimum: int | None = None,
            maximum: int | None = None) -> int:
    """Return ``value`` as an int; floats and bools are refused."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {shown(value)}")
    if maximum is not None and v > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {shown(value)}")
    return v


def boolean(name: str, value) -> bool:
    """Return ``value`` if it is a bool (numpy bools accepted)."""
    if isinstance(value, bool):
        return value
    if type(value).__name__ == "bool_":  # numpy.bool_
        return bool(value)
    raise TypeError(f"{name} must be True or False, got {value!r}")


def real_sequence(
    name: str, value, *, positive: bool = False, min_length: int = 0
) -> tuple[float, ...]:
    """Return a sequence of reals as a tuple of floats, each element checked.

    A string is refused even though it is a sequence.
    """
    if isinstance(value, (str, bytes)) or not (
        isinstance(value, Sequence) or hasattr(value, "__array__")
    ):
        raise TypeError(f"{name} must be a sequence of numbers, got {value!r}")
    try:
        items = list(value)
    except TypeError:  # a 0-d array has __array__ but no elements to iterate
        raise TypeError(f"{name} must be a sequence of numbers, got {value!r}") from None
    if len(items) < min_length:
        raise ValueError(
            f"{name} must have at least {min_length} element(s), got {len(items)}"
        )
    return tuple(real(f"{name}[{i}]", v, positive=positive) for i, v in enumerate(items))


def reject_unknown(where: str, given: dict, allowed) -> None:
    """Raise ``TypeError`` naming the first key of ``given`` not in ``allowed``."""
    unknown = sorted(set(given) - set(allowed))
    if unknown:
        raise TypeError(
            f"{where} got unknown parameter(s) {', '.join(map(repr, unknown))}; "
            f"allowed: {', '.join(sorted(allowed))}"
        )


def choice(name: str, value, options) -> str:
    """Return ``value`` if it is one of the strings ``options``, else raise ``ValueError``.

    The message names ``name``, repeats the value and lists the options.
    """
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"unknown {name} {value!r}; use one of {', '.join(options)}")
    return value


def instance(name: str, value, kind, *, default=None):
    """Return ``value`` if it is an instance of ``kind``; ``None`` gives ``default()``.

    ``default`` is a zero-argument callable (often ``kind`` itself), or ``None``
    to refuse ``None`` like any other wrong type.
    """
    if value is None and default is not None:
        return default()
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {value!r}")
    return value
