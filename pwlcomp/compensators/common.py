"""What the compensators read of the controller's actuator model."""

from __future__ import annotations

__all__ = []


def _positive_slopes(actuator) -> list[float]:
    slopes = [m for m in actuator.segment_slopes() if m > 0]
    if not slopes:
        raise ValueError(f"the rival compensators need an actuator with a positive slope, got "
                         f"{actuator!r}")
    return slopes
