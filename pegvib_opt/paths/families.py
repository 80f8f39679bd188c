"""The registry of path families: name → design class, and one ``design()`` that
builds a design from a plain mapping of SI parameters (as Optuna or a TOML gives)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import ParameterError
from .lissajous import LissajousDesign
from .raster import RasterDesign
from .spiral import SpiralDesign
from .waypoints import WaypointDesign

__all__ = ["FAMILIES", "design"]

FAMILIES: dict[str, type] = {
    "lissajous": LissajousDesign,
    "spiral": SpiralDesign,
    "raster": RasterDesign,
    "waypoints": WaypointDesign,
}


def design(family: str, params: Mapping[str, Any]):
    """A design of ``family`` from ``params`` (constructor keywords, SI)."""
    if family not in FAMILIES:
        raise ParameterError(f"family must be one of {sorted(FAMILIES)} (got {family!r})")
    cls = FAMILIES[family]
    try:
        return cls(**dict(params))
    except TypeError as exc:
        raise ParameterError(f"bad parameters for the {family} family: {exc}") from None
