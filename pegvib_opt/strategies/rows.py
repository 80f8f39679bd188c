"""Table columns of a tuned or given search path in the strategies study: its
parameters as JSON in mm, and its bracketed engagement figures, limit report and (when
an offset model is given) the same figures under that offset distribution."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

from ..paths import Scene
from .evaluate import OffsetModel, StrategyFigures, evaluate_path

__all__ = ["params_text", "figure_columns"]


def params_text(params: Mapping[str, Any]) -> str:
    """``params`` (SI) as a JSON object at the user-facing units: lengths in mm
    (``*_m`` -> ``*_mm``, ``*_m_s`` -> ``*_mm_s``), angles in degrees (``*_rad`` ->
    ``*_deg``), rounded; waypoints given by their number."""
    import math

    def name(k):
        if k == "points_m":
            return "n_waypoints"
        for si, edge in (("_m_s", "_mm_s"), ("_m", "_mm"), ("_rad", "_deg")):
            if k.endswith(si):
                return k[: -len(si)] + edge
        return k

    def conv(k, v):
        if k == "points_m":
            return len(v)
        if isinstance(v, float):
            if k.endswith("_m") or k.endswith("_m_s"):
                return round(v * 1e3, 4)
            if k.endswith("_rad"):
                return round(math.degrees(v), 4)
            return round(v, 5)
        return v

    return json.dumps({name(k): conv(k, v) for k, v in params.items()}, allow_nan=False)


def figure_columns(path, scene: Scene, figures: StrategyFigures, *,
                   gauss: OffsetModel | None, t_max_s: float, target_fraction: float,
                   resolution_m: float) -> dict[str, Any]:
    """The columns of ``path`` in ``scene``: ``figures`` (its uniform-offset figures),
    the limits' report, duration, and with ``gauss`` the mean / median / P95 brackets
    and their ratios to the bound under that offset model (``gauss_*``)."""
    rep = scene.limits.report(path, t_end_s=t_max_s)
    cols = {**figures.to_dict(), **rep.to_dict(),
            "duration_s": getattr(path, "duration_s", math.inf),
            "starts_from_rest": bool(getattr(path, "starts_from_rest", True)),
            "chord_error_um": figures.chord_error_m * 1e6}
    if gauss is not None:
        g = evaluate_path(path, scene, offsets=gauss, t_max_s=t_max_s,
                          target_fraction=target_fraction, resolution_m=resolution_m,
                          bound=None, capture=False)
        for name in ("mean", "median", "p95"):
            b = g.get(name)
            cols[f"gauss_{name}_s"] = b.estimate
            cols[f"gauss_{name}_lower_s"] = b.lower
            cols[f"gauss_{name}_upper_s"] = b.upper
            cols[f"gauss_{name}_over_bound"] = g.ratio(name)
        cols["gauss_offsets"] = g.offsets
    return cols
