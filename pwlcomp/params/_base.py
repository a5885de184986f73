"""Shared helper of the frozen, validated dataclasses."""

from __future__ import annotations

__all__ = []


def _set(obj, name, value):
    object.__setattr__(obj, name, value)
