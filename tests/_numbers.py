"""When two printed numbers are the same number: the rule of the tutorials and the README.

A saved (committed) number and a fresh one agree when they differ by at most one unit in
their last printed digit: a value computed on another CPU may round to the neighbouring
digits (simulate's rtol 1e-6 moves the nn loop's 2e-5 rad/s deviation by about 1 % from
CPU to CPU), and nothing finer than the printed digits is claimed. Integers (counts, sizes)
must be equal, and every word between the numbers must be the same.
"""

from __future__ import annotations

import re
from decimal import Decimal

NUM = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def last_unit(text: str) -> Decimal:
    """One unit in the last printed digit of a number as printed (0 for an integer)."""
    d = Decimal(text)
    if not re.search(r"[.eE]", text):
        return Decimal(0)
    return Decimal((0, (1,), d.as_tuple().exponent))


def significant(text: str) -> int:
    """How many significant digits a printed number carries."""
    return len(Decimal(text).as_tuple().digits) if float(text) else 1


def same_number(saved: str, fresh: str) -> bool:
    """At most one unit in the last printed digit of either apart (integers: equal)."""
    unit = max(last_unit(saved), last_unit(fresh))
    return abs(Decimal(saved) - Decimal(fresh)) <= unit


def same_text(saved: str, fresh: str, *, sort_lines: bool = False) -> bool:
    """The same words, and each pair of numbers :func:`same_number`.

    ``sort_lines``: compare the lines in sorted order (a notebook that prints a set).
    """
    if sort_lines:
        saved, fresh = ("\n".join(sorted(x.splitlines())) for x in (saved, fresh))
    if NUM.sub("#", saved) != NUM.sub("#", fresh):
        return False
    return all(same_number(a, b) for a, b in zip(NUM.findall(saved), NUM.findall(fresh),
                                                   strict=True))
