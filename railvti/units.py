"""Unit conversion factors to SI (the one place each is defined)."""

from __future__ import annotations

__all__ = ["KMH"]

#: one km/h in m/s
KMH = 1.0 / 3.6
