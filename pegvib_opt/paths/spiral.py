"""Archimedean spiral search from the nominal position outwards: r = b φ with
b = pitch/(2π), rotated by ``start_angle_rad``, counter-clockwise.

Geometry. Arc length s(φ) = (b/2)(φ√(1+φ²) + asinh φ); curvature
κ(φ) = (2 + φ²) / (b (1 + φ²)^{3/2}) (2/b at the centre, ≈ 1/r far out). The
spiral ends at the radius of the farthest corner of the eroded box E (U shrunk by
T/2) plus ``overshoot`` pitches, so U's corners are reached.

Why a pitch wider than the footprint is refused: neighbouring turns are one pitch
apart radially, and T (an axis-aligned Tx × Ty box) is only min(Tx, Ty) wide across
a turn running along an axis, so a wider pitch leaves an uncovered ring there.

Timing (two modes, both from rest to rest). The speed cap along s is
v_cap(s) = min(v_target(s), √(a_c / κ(s))) with a_c = 0.8 a_max for the centripetal
part; v_target = ``speed_m_s`` for ``mode="linear"`` (constant linear speed) or
v·√(1+φ²)/√(1+φ_end²) for ``mode="angular"`` (constant angular speed
Ω = v / (b√(1+φ_end²)), reaching ``speed_m_s`` at the end). The speed profile is
the time-optimal one for this scalar problem (the classical forward/backward
pass of time-optimal path parameterisation): v_{j+1}² ≤ v_j² + 2 a_t Δs forward
from rest, the same backward to rest, a_t = 0.6 a_max, so the total acceleration
√(a_t² + (v²κ)²) ≤ a_max. Between nodes the tangential acceleration is constant,
so Δt = 2Δs/(v_j + v_{j+1}) is exact. (ruckig and toppra bound each axis, not
the planar magnitude, so they do not fit this path.) Jerk is not limited here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from .._jit import njit
from ..errors import ParameterError
from .base import ParamSpec, Scene, TabulatedPath, check_budget

__all__ = ["SpiralDesign", "spiral_arc_length", "spiral_curvature"]


def spiral_arc_length(phi: np.ndarray, b: float) -> np.ndarray:
    """s(φ) of r = bφ (m)."""
    phi = np.asarray(phi, float)
    return 0.5 * b * (phi * np.sqrt(1.0 + phi * phi) + np.arcsinh(phi))


def spiral_curvature(phi: np.ndarray, b: float) -> np.ndarray:
    """κ(φ) of r = bφ (1/m)."""
    phi = np.asarray(phi, float)
    return (2.0 + phi * phi) / (b * (1.0 + phi * phi) ** 1.5)


@dataclass(frozen=True)
class SpiralDesign:
    """Spiral parameters: ``pitch_m`` (0 < p ≤ min(Tx, Ty)), ``speed_m_s`` (≤ the
    limits' design speed; default that speed), ``mode`` "linear" or "angular",
    ``overshoot`` extra end radius in pitches, ``start_angle_rad`` rotation."""

    pitch_m: float
    speed_m_s: float | None = None
    mode: str = "linear"
    overshoot: float = 1.0
    start_angle_rad: float = 0.0

    family = "spiral"

    def __post_init__(self) -> None:
        object.__setattr__(self, "pitch_m", _v.positive("pitch_m", self.pitch_m))
        if self.speed_m_s is not None:
            object.__setattr__(self, "speed_m_s", _v.positive("speed_m_s", self.speed_m_s))
        if self.mode not in ("linear", "angular"):
            raise ParameterError(f"mode must be 'linear' or 'angular' (got {self.mode!r})")
        object.__setattr__(self, "overshoot", _v.in_range("overshoot", self.overshoot, 0.0, 5.0))
        object.__setattr__(self, "start_angle_rad",
                           _v.finite("start_angle_rad", self.start_angle_rad))

    @staticmethod
    def space(scene: Scene) -> list[ParamSpec]:
        t_min = min(scene.tolerance.tx_m, scene.tolerance.ty_m)
        vmax = scene.limits.design_speed_m_s
        return [ParamSpec("pitch_m", 0.3 * t_min, t_min),
                ParamSpec("speed_m_s", 0.2 * vmax, vmax),
                ParamSpec("mode", choices=("linear", "angular")),
                ParamSpec("overshoot", 0.0, 1.5),
                ParamSpec("start_angle_rad", 0.0, 2.0 * math.pi)]

    def end_radius_m(self, scene: Scene) -> float:
        ex0, ex1, ey0, ey1 = scene.eroded_bounds_m
        r = max(math.hypot(x, y) for x in (ex0, ex1) for y in (ey0, ey1))
        return r + self.overshoot * self.pitch_m

    def build(self, scene: Scene, *, ds_m: float | None = None) -> TabulatedPath:
        t_min = min(scene.tolerance.tx_m, scene.tolerance.ty_m)
        if self.pitch_m > t_min * (1 + 1e-9):
            raise ParameterError(f"pitch_m must be <= the footprint width min(Tx, Ty) = "
                                 f"{t_min:.6g} m (got {self.pitch_m:g}); a wider pitch leaves "
                                 "an uncovered ring")
        lim = scene.limits
        v = lim.cruise_speed(self.speed_m_s)
        b = self.pitch_m / (2.0 * math.pi)
        r_end = max(self.end_radius_m(scene), 1e-6)
        phi_end = r_end / b
        length = float(spiral_arc_length(phi_end, b))
        ds = ds_m if ds_m is not None else min(v * 1e-3, self.pitch_m / 60.0)
        n = check_budget(int(math.ceil(length / ds)) + 1, "the spiral's node table")
        n = max(n, 50)
        # ≈ uniform in s far out, and at most 0.02 rad apart near the tight centre
        phi = np.union1d(phi_end * np.sqrt(np.linspace(0.0, 1.0, n)),
                         np.linspace(0.0, phi_end, int(math.ceil(phi_end / 0.02)) + 1))
        n = check_budget(phi.size, "the spiral's node table")
        s = spiral_arc_length(phi, b)
        kappa = spiral_curvature(phi, b)
        a_c, a_t = 0.8 * lim.max_accel_m_s2, 0.6 * lim.max_accel_m_s2
        if self.mode == "linear":
            target = np.full(n, v)
        else:
            target = v * np.sqrt(1.0 + phi * phi) / math.sqrt(1.0 + phi_end * phi_end)
        cap = np.minimum(target, np.sqrt(a_c / kappa))
        vel = _two_pass(cap, np.diff(s), a_t)
        dt = 2.0 * np.diff(s) / (vel[1:] + vel[:-1])
        t = np.concatenate(([0.0], np.cumsum(dt)))
        at_int = (vel[1:] ** 2 - vel[:-1] ** 2) / (2.0 * np.diff(s))
        at = np.concatenate((at_int, [at_int[-1]]))
        rot = self.start_angle_rad
        ang = phi + rot
        r = b * phi
        x, y = r * np.cos(ang), r * np.sin(ang)
        norm = np.sqrt(1.0 + phi * phi)
        tx = (np.cos(ang) - phi * np.sin(ang)) / norm
        ty = (np.sin(ang) + phi * np.cos(ang)) / norm
        nx, ny = -ty, tx  # left normal: towards the centre of curvature (counter-clockwise)
        an = vel * vel * kappa
        params = {"pitch_mm": self.pitch_m * 1e3, "speed_mm_s": v * 1e3, "mode": self.mode,
                  "overshoot": self.overshoot, "start_angle_deg": math.degrees(rot),
                  "end_radius_mm": r_end * 1e3}
        return TabulatedPath("spiral", params, t, x, y, vel * tx, vel * ty,
                             at * tx + an * nx, at * ty + an * ny,
                             accel_bound_m_s2=lim.max_accel_m_s2)


def _two_pass(cap: np.ndarray, ds: np.ndarray, a_t: float) -> np.ndarray:
    """Largest speeds ≤ ``cap`` at the nodes with |d(v²)/ds| ≤ 2 a_t, at rest at both ends."""
    v = _passes(np.ascontiguousarray(cap, dtype=np.float64),
                np.ascontiguousarray(ds, dtype=np.float64), float(a_t))
    # interior nodes must move (rest only at the ends)
    v[1:-1] = np.maximum(v[1:-1], 1e-12)
    return v


@njit(cache=True)
def _passes(cap, ds, a_t):
    v = cap.copy()
    v[0] = 0.0
    v[-1] = 0.0
    for j in range(ds.size):
        v[j + 1] = min(v[j + 1], math.sqrt(v[j] * v[j] + 2.0 * a_t * ds[j]))
    for j in range(ds.size - 1, -1, -1):
        v[j] = min(v[j], math.sqrt(v[j + 1] * v[j + 1] + 2.0 * a_t * ds[j]))
    return v
