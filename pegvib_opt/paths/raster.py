"""Raster (boustrophedon) search: parallel lines ``spacing_m`` apart at
``orientation_rad``, traversed back and forth, from the nominal position C_t.

Geometry. The lines fill the eroded box E (U shrunk by T/2 each side, the set of
path centres whose tolerance box stays inside U; along an axis where T ⊇ U it
collapses to the centre). Along the normal n = (−sin ψ, cos ψ) the lines sit at
n_min, n_min + d', …, n_max, the extreme values of n over E's corners, with the
actual spacing d' = (n_max − n_min)/(m − 1) ≤ ``spacing_m`` (m the smallest line
count that achieves it). Each line is the chord of E at its offset; successive
lines are joined by the straight move between their ends (for ψ = 0 that is the
step of length d' along y). The path starts at C_t and moves to the first line's
start.

Why a spacing wider than the footprint is refused: T has width
W(ψ) = Tx|sin ψ| + Ty|cos ψ| across a line along ψ, so lines further apart than W
leave an uncovered strip between them and no offset there is ever engaged.

Timing: every vertex is a stop and every move is ruckig's time-optimal,
jerk-limited rest-to-rest profile (:mod:`._segments`), so corners respect the
acceleration (and jerk) limit by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ._segments import polyline_path
from .base import ParamSpec, Scene, TabulatedPath

__all__ = ["RasterDesign", "raster_points"]


MAX_RASTER_LINES = 20_000
"""Most lines a raster may have (a spacing of ~T/40 over a U 100x T wide stays below)."""


def raster_points(scene: Scene, spacing_m: float, orientation_rad: float,
                  extend_m: float = 0.0, margin_m: float = 0.0) -> np.ndarray:
    """Vertices (n, 2) of the raster, starting at C_t = (0, 0); E is grown by
    ``margin_m`` (within U), each chord lengthened by ``extend_m`` at both ends
    (then clipped to U)."""
    ex0, ex1, ey0, ey1 = scene.eroded_bounds_m
    x0, x1, y0, y1 = scene.uncertainty.bounds_m
    ex0, ex1 = max(ex0 - margin_m, x0), min(ex1 + margin_m, x1)
    ey0, ey1 = max(ey0 - margin_m, y0), min(ey1 + margin_m, y1)
    c, s = math.cos(orientation_rad), math.sin(orientation_rad)
    u = np.array([c, s])
    nvec = np.array([-s, c])
    corners = np.array([[ex0, ey0], [ex1, ey0], [ex1, ey1], [ex0, ey1]])
    nc = corners @ nvec
    n_lo, n_hi = float(nc.min()), float(nc.max())
    span = n_hi - n_lo
    m = 1 if span <= 1e-12 else int(math.ceil(span / spacing_m - 1e-9)) + 1
    if m > MAX_RASTER_LINES:  # refused up front: building them would take minutes
        raise ParameterError(f"spacing_m = {spacing_m:g} gives {m} raster lines; the work "
                             f"budget is {MAX_RASTER_LINES} lines (a wider spacing)")
    offsets = np.array([0.5 * (n_lo + n_hi)]) if m == 1 else np.linspace(n_lo, n_hi, m)
    pts = [np.zeros(2)]
    forward = True
    for off in offsets:
        seg = _chord(off, u, nvec, (ex0, ex1, ey0, ey1))
        if seg is None:
            continue
        if extend_m > 0.0:
            seg = _extend(seg, u, extend_m, scene.uncertainty.bounds_m)
        a, b = seg if forward else seg[::-1]
        pts.extend([a, b])
        forward = not forward
    out = np.array(pts)
    keep = np.ones(len(out), bool)
    keep[1:] = np.hypot(*np.diff(out, axis=0).T) > 1e-12
    return out[keep]


def _extend(seg, u, ext, box):
    """Lengthen (a, b) by ``ext`` at both ends along u, staying inside ``box``."""
    a, b = seg
    mid = 0.5 * (a + b)
    full = _chord(float(mid @ np.array([-u[1], u[0]])), u, np.array([-u[1], u[0]]), box)
    if full is None:
        return seg
    lam = lambda p: float((p - mid) @ u)  # noqa: E731
    lo = max(lam(a) - ext, lam(full[0]))
    hi = min(lam(b) + ext, lam(full[1]))
    return (mid + lo * u, mid + hi * u)


def _chord(offset: float, u: np.ndarray, nvec: np.ndarray, box) -> tuple | None:
    """The segment {offset·n + λu} ∩ box as (start, end), ordered by λ; None if empty."""
    x0, x1, y0, y1 = box
    p = offset * nvec
    lo, hi = -math.inf, math.inf
    for k, (a, b) in enumerate(((x0, x1), (y0, y1))):
        if abs(u[k]) < 1e-12:
            if not (a - 1e-12 <= p[k] <= b + 1e-12):
                return None
            continue
        l1, l2 = (a - p[k]) / u[k], (b - p[k]) / u[k]
        lo, hi = max(lo, min(l1, l2)), min(hi, max(l1, l2))
    if not math.isfinite(lo):  # degenerate box (a point)
        lo = hi = 0.0
    if lo > hi + 1e-12:
        return None
    return (p + lo * u, p + hi * u)


@dataclass(frozen=True)
class RasterDesign:
    """Boustrophedon parameters: ``spacing_m`` line spacing (0 < d ≤ W(ψ)),
    ``orientation_rad`` line direction ψ, ``speed_m_s`` cruise speed (≤ the limits'
    design speed; default: that speed), ``extend_m`` how far each line runs past E
    at both ends (clipped to U; default max(Tx, Ty)/2·|sin 2ψ|: zero for axis-aligned
    lines, which reach U's corners from E, half a box for diagonal ones, which
    would otherwise leave E's corners to the box's corner alone); ``margin_m`` grows E
    (default 2 % of min(Tx, Ty)) so the outermost offsets are not reached only by
    the box's very edge (a tie the exact field resolves either way)."""

    spacing_m: float
    orientation_rad: float = 0.0
    speed_m_s: float | None = None
    extend_m: float | None = None
    margin_m: float | None = None

    family = "raster"

    def __post_init__(self) -> None:
        object.__setattr__(self, "spacing_m", _v.positive("spacing_m", self.spacing_m))
        object.__setattr__(self, "orientation_rad",
                           _v.in_range("orientation_rad", self.orientation_rad, -math.pi,
                                       math.pi, unit="rad"))
        if self.speed_m_s is not None:
            object.__setattr__(self, "speed_m_s", _v.positive("speed_m_s", self.speed_m_s))
        for name in ("extend_m", "margin_m"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _v.nonnegative(name, getattr(self, name)))

    @staticmethod
    def space(scene: Scene) -> list[ParamSpec]:
        t_min = min(scene.tolerance.tx_m, scene.tolerance.ty_m)
        # up to √2·T: the footprint W(ψ) reaches √2·T across diagonal lines (a spacing
        # wider than W at the trial's ψ is refused by build)
        return [ParamSpec("spacing_m", 0.3 * t_min, math.sqrt(2.0) * t_min),
                ParamSpec("orientation_rad", 0.0, math.pi / 2),
                ParamSpec("speed_m_s", 0.2 * scene.limits.design_speed_m_s,
                          scene.limits.design_speed_m_s),
                ParamSpec("extend_m", 0.0, 0.5 * max(scene.tolerance.tx_m, scene.tolerance.ty_m))]

    def build(self, scene: Scene) -> TabulatedPath:
        w = scene.footprint_width_m(self.orientation_rad)
        if self.spacing_m > w * (1 + 1e-9):
            raise ParameterError(f"spacing_m must be <= the footprint width {w:.6g} m across "
                                 f"lines at orientation {self.orientation_rad:g} rad "
                                 f"(got {self.spacing_m:g}); wider lines leave gaps")
        v = scene.limits.cruise_speed(self.speed_m_s)
        ext = self.extend_m
        if ext is None:
            ext = 0.5 * max(scene.tolerance.tx_m, scene.tolerance.ty_m) \
                * abs(math.sin(2.0 * self.orientation_rad))
        margin = self.margin_m
        if margin is None:
            margin = 0.02 * min(scene.tolerance.tx_m, scene.tolerance.ty_m)
        pts = raster_points(scene, self.spacing_m, self.orientation_rad, ext, margin)
        if len(pts) < 2:  # U inside T: nothing to search
            pts = np.array([[0.0, 0.0], [1e-9, 0.0]])
        params = {"spacing_mm": self.spacing_m * 1e3,
                  "orientation_deg": math.degrees(self.orientation_rad),
                  "speed_mm_s": v * 1e3, "extend_mm": ext * 1e3, "n_vertices": int(len(pts))}
        path = polyline_path("raster", params, pts, scene.limits, speed_m_s=v)
        return path

