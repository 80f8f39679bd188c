"""Unit constants: SI inside the library; these convert at the edges.

``value_mm * MM`` is metres; ``value_deg * DEG`` is radians.
"""

from __future__ import annotations

import math

__all__ = ["MM", "DEG"]

MM = 1e-3
"""One millimetre in metres."""

DEG = math.pi / 180.0
"""One degree in radians."""
