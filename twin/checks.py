"""Validation shared by the twin's configuration records."""

from __future__ import annotations

import math

__all__ = ["check_range"]


def check_range(name: str, value: float, lo: float, hi: float) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is a finite number in [lo, hi]."""
    if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{name}={value!r} is out of range [{lo}, {hi}]")
