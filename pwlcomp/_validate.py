"""Shared validators: the one place where a parameter is checked.

Every public dataclass and factory calls these, so that every bad value gets
the same kind of message: it names the parameter and repeats the value.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np

__all__ = ["real", "real_or_none", "integer", "boolean", "real_sequence", "choice",
           "instance", "shown"]


def real(
    name: str,
    value,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    finite: bool = True,
) -> float:
    """Return ``value`` as a float after checking it.

    Parameters
    ----------
    name : str
        The parameter's name, repeated in the messages (``"PIParams.Kp"``,
        ``"slopes[2]"``).
    value : object
        The value: any :class:`numbers.Real` (``int``, ``float``, numpy's
        integer and float scalars), but not a ``bool`` (``True`` is not a
        gain).
    positive : bool
        Require ``value > 0``.
    nonnegative : bool
        Require ``value >= 0``.
    finite : bool
        Refuse ``±inf`` (the default). NaN is refused either way.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    TypeError
        If ``value`` is not a real number, or is a ``bool``.
    ValueError
        If it is NaN, infinite (with ``finite=True``), ``<= 0`` (with
        ``positive``) or ``< 0`` (with ``nonnegative``). The message names
        ``name`` and repeats the value.

    Examples
    --------
    >>> real("Kp", 3)
    3.0
    >>> real("Kp", -1.0, positive=True)
    Traceback (most recent call last):
        ...
    ValueError: Kp must be > 0, got -1.0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    v = _float(value)
    if math.isnan(v):
        raise ValueError(f"{name} must be a number, not NaN, got {value!r}" if not finite
                         else f"{name} must be finite, got {value!r}")
    if finite and math.isinf(v):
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

    Parameters
    ----------
    value : object
        What the callable returned. An object with ``size == 1`` and a
        ``reshape`` method (a one-element numpy array of any shape, a numpy
        scalar) is replaced by its single item first.

    Returns
    -------
    float or None
        ``float(value)`` for a :class:`numbers.Real` other than ``bool``
        (NaN and infinities included: the range is the caller's check);
        ``None`` for anything else (a ``bool``, a string, a complex number,
        an array of another size, ``None``). Never raises for these.

    Examples
    --------
    >>> import numpy as np
    >>> real_or_none(np.array([[2.5]])), real_or_none(True), real_or_none("1")
    (2.5, None, None)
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
    """``repr(value)`` for a message; a huge integer shortened to its first digits.

    Parameters
    ----------
    value : object
        The value to show.

    Returns
    -------
    str
        Its ``repr``, or for an integer of more than 40 characters its first
        digits and its length (a 400-digit value would fill the terminal).

    Examples
    --------
    >>> shown(10 ** 50)
    '100000000000... (an integer of 51 digits)'
    """
    text = repr(value)
    if isinstance(value, numbers.Integral) and len(text) > 40:
        return f"{text[:12]}... (an integer of {len(str(abs(int(value))))} digits)"
    return text


def integer(name: str, value, *, minimum: int | None = None,
            maximum: int | None = None) -> int:
    """Return ``value`` as an int; floats and bools are refused.

    Parameters
    ----------
    name : str
        The parameter's name, repeated in the messages.
    value : object
        The value: any :class:`numbers.Integral` (``int``, numpy's integer
        scalars) but a ``bool``; a float is refused even when it is whole
        (``8.0``).
    minimum, maximum : int, optional
        Inclusive bounds; none by default.

    Returns
    -------
    int
        ``int(value)``.

    Raises
    ------
    TypeError
        If ``value`` is not an integer, or is a ``bool``.
    ValueError
        If it is below ``minimum`` or above ``maximum``.

    Examples
    --------
    >>> integer("hidden", 8, minimum=1)
    8
    >>> integer("hidden", 8.0)
    Traceback (most recent call last):
        ...
    TypeError: hidden must be an integer, got 8.0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {shown(value)}")
    if maximum is not None and v > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {shown(value)}")
    return v


def boolean(name: str, value) -> bool:
    """Return ``value`` if it is a bool; anything else is refused.

    Parameters
    ----------
    name : str
        The parameter's name, repeated in the message.
    value : object
        ``True`` or ``False`` (a numpy boolean, ``numpy.True_``, too).

    Returns
    -------
    bool
        ``value`` (``bool(value)`` for an accepted numpy boolean).

    Raises
    ------
    TypeError
        If ``value`` is not accepted.

    Examples
    --------
    >>> boolean("feedforward", True)
    True
    >>> import numpy as np
    >>> boolean("feedforward", np.True_)
    True
    >>> boolean("feedforward", 1)
    Traceback (most recent call last):
        ...
    TypeError: feedforward must be True or False, got 1
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    raise TypeError(f"{name} must be True or False, got {value!r}")


def real_sequence(
    name: str, value, *, positive: bool = False, min_length: int = 0
) -> tuple[float, ...]:
    """Return a sequence of reals as a tuple of floats, each element checked.

    A string is refused even though it is a sequence.

    Parameters
    ----------
    name : str
        The parameter's name; element ``i`` is named ``name[i]`` in the
        messages.
    value : object
        A :class:`collections.abc.Sequence` (list, tuple, ...) or an object
        with ``__array__`` (a 1-d numpy array), but not a ``str`` or
        ``bytes``. Each element is checked by :func:`real` (finite; ``> 0``
        with ``positive``).
    positive : bool
        Require every element ``> 0``.
    min_length : int
        The fewest elements accepted.

    Returns
    -------
    tuple of float
        The elements, in order.

    Raises
    ------
    TypeError
        If ``value`` is not such a sequence (a string, a 0-d array, a set, a
        number), or an element is not a real number.
    ValueError
        If it has fewer than ``min_length`` elements, or an element is NaN,
        infinite or (with ``positive``) ``<= 0``.

    Examples
    --------
    >>> real_sequence("slopes", [0.5, 1])
    (0.5, 1.0)
    >>> real_sequence("slopes", [0.5, 0], positive=True)
    Traceback (most recent call last):
        ...
    ValueError: slopes[1] must be > 0, got 0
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


def choice(name: str, value, options) -> str:
    """Return ``value`` if it is one of the strings ``options``, else raise ``ValueError``.

    The message names ``name``, repeats the value and lists the options.

    Parameters
    ----------
    name : str
        What is chosen (``"mode"``, ``"backend"``), for the message.
    value : object
        The choice; it must be a ``str``.
    options : sequence of str
        The accepted strings, listed in the message in their order.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    ValueError
        If ``value`` is not one of ``options``, a non-string (``None``)
        included.

    Examples
    --------
    >>> choice("mode", "nn", ("linear", "nn"))
    'nn'
    >>> choice("mode", "NN", ("linear", "nn"))
    Traceback (most recent call last):
        ...
    ValueError: unknown mode 'NN'; use one of linear, nn
    """
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"unknown {name} {value!r}; use one of {', '.join(options)}")
    return value


def instance(name: str, value, kind, *, default=None):
    """Return ``value`` if it is an instance of ``kind``; ``None`` gives ``default()``.

    ``default`` is a zero-argument callable (often ``kind`` itself), or ``None``
    to refuse ``None`` like any other wrong type.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : object
        The value to check.
    kind : type
        The class ``value`` must be an instance of (its ``__name__`` is in
        the message).
    default : callable, optional
        Called without arguments when ``value`` is ``None``; its result is
        returned unchecked.

    Returns
    -------
    object
        ``value``, or ``default()`` for ``None``.

    Raises
    ------
    TypeError
        If ``value`` is not an instance of ``kind`` (``None`` too, when
        ``default`` is ``None``).

    Examples
    --------
    >>> instance("gain", 2.0, float), instance("gain", None, float, default=float)
    (2.0, 0.0)
    >>> instance("gain", "2", float)
    Traceback (most recent call last):
        ...
    TypeError: gain must be a float, got '2'
    """
    if value is None and default is not None:
        return default()
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {value!r}")
    return value
