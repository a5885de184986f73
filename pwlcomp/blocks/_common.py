"""Shared argument check of the block factories."""

from __future__ import annotations

__all__ = []


def _check(value, kind, name, required=False):
    if value is None:
        if required:
            raise ValueError(f"{name} is required here, got None")
        return kind()
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {value!r}")
    return value
