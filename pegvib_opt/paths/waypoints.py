"""A user's own search path from waypoints (a CSV of x_mm, y_mm relative to the
nominal hole position C_t), time-parameterised under the robot limits with ruckig
(rest-to-rest, time-optimal, jerk-limited straight moves; see :mod:`._segments`).

The path starts at C_t: if the first waypoint is elsewhere, the move to it is
prepended. Every waypoint must lie in U (a point outside U searches where the hole
cannot be); the error names the waypoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path as _FsPath

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ._segments import polyline_path
from .base import ParamSpec, Scene, TabulatedPath

__all__ = ["WaypointDesign", "read_waypoints_csv"]

_MAX_WAYPOINTS = 100_000
_MAX_WAYPOINT_BYTES = 64 << 20


def read_waypoints_csv(path: str | _FsPath) -> np.ndarray:
    """Waypoints (n, 2) in m from a CSV with columns ``x_mm, y_mm`` (a header row with
    those names, or two unnamed numeric columns)."""
    p = _FsPath(path)
    if not p.is_file():
        raise ParameterError(f"waypoints file {str(p)!r} does not exist")
    if p.stat().st_size > _MAX_WAYPOINT_BYTES:
        raise ParameterError(f"waypoints file {str(p)!r} is larger than "
                             f"{_MAX_WAYPOINT_BYTES >> 20} MiB; must be at most that")
    import pandas as pd

    # no message below quotes the file: it may be any file the user can read (a typo'd
    # path to a password file must not print its first line)
    try:
        df = pd.read_csv(p, nrows=_MAX_WAYPOINTS + 2)
    except Exception as exc:  # noqa: BLE001 - any parse failure is the user's file
        raise ParameterError(f"waypoints file {str(p)!r} is not a readable CSV "
                             f"({type(exc).__name__})") from None
    cols = [str(c).strip().lower() for c in df.columns]
    if "x_mm" in cols and "y_mm" in cols:
        arr = df.iloc[:, [cols.index("x_mm"), cols.index("y_mm")]].to_numpy()
    else:
        try:
            head = np.array([[float(c) for c in df.columns[:2]]])
            if head.shape[1] != 2:
                raise ValueError
        except ValueError:
            raise ParameterError(f"waypoints file {str(p)!r} must have columns x_mm, y_mm "
                                 f"(a header row with those names, or two numeric columns; "
                                 f"its first row has {len(df.columns)} column(s) that are "
                                 f"neither)") from None
        arr = np.vstack((head, df.iloc[:, :2].to_numpy()))
    try:
        arr = _v.finite_array("waypoints (x_mm, y_mm)", arr)
    except (ParameterError, ValueError, TypeError):
        raise ParameterError(f"waypoints file {str(p)!r}: every x_mm, y_mm must be a finite "
                             f"number") from None
    if arr.shape[0] > _MAX_WAYPOINTS:
        raise ParameterError(f"waypoints file has more than {_MAX_WAYPOINTS} rows; must have "
                             f"<= {_MAX_WAYPOINTS}")
    return arr * 1e-3


@dataclass(frozen=True)
class WaypointDesign:
    """``points_m`` (n, 2) waypoints in m relative to C_t; ``speed_m_s`` cruise speed
    (≤ the limits' design speed; default that speed)."""

    points_m: np.ndarray = field(repr=False)
    speed_m_s: float | None = None
    name: str = "waypoints"

    family = "waypoints"

    def __post_init__(self) -> None:
        pts = _v.finite_array("points_m", self.points_m)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
            raise ParameterError(f"points_m must be an (n, 2) array with n >= 1 "
                                 f"(got shape {pts.shape})")
        pts = pts.copy()
        pts.setflags(write=False)
        object.__setattr__(self, "points_m", pts)
        if self.speed_m_s is not None:
            object.__setattr__(self, "speed_m_s", _v.positive("speed_m_s", self.speed_m_s))

    @classmethod
    def from_csv(cls, path: str | _FsPath, **kw) -> WaypointDesign:
        return cls(read_waypoints_csv(path), name=_FsPath(path).name, **kw)

    @staticmethod
    def space(scene: Scene) -> list[ParamSpec]:
        vmax = scene.limits.design_speed_m_s
        return [ParamSpec("speed_m_s", 0.2 * vmax, vmax)]

    def build(self, scene: Scene) -> TabulatedPath:
        x0, x1, y0, y1 = scene.uncertainty.bounds_m
        pts = self.points_m
        tol = 1e-12
        out = (pts[:, 0] < x0 - tol) | (pts[:, 0] > x1 + tol) | (pts[:, 1] < y0 - tol) \
            | (pts[:, 1] > y1 + tol)
        if out.any():
            i = int(np.argmax(out))
            raise ParameterError(
                f"waypoint {i} = ({pts[i, 0] * 1e3:.6g}, {pts[i, 1] * 1e3:.6g}) mm must lie in U "
                f"= [{x0 * 1e3:.6g}, {x1 * 1e3:.6g}] x [{y0 * 1e3:.6g}, {y1 * 1e3:.6g}] mm")
        v = scene.limits.cruise_speed(self.speed_m_s)
        if math.hypot(*pts[0]) > 1e-12:
            pts = np.vstack(([0.0, 0.0], pts))
        if len(pts) < 2:
            raise ParameterError("points_m must contain a waypoint away from C_t")
        params = {"name": self.name, "n_waypoints": int(len(self.points_m)),
                  "speed_mm_s": v * 1e3}
        return polyline_path("waypoints", params, pts, scene.limits, speed_m_s=v)
