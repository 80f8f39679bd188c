"""Peg, hole, tolerance and uncertainty sets (paper 3.2–3.3, Table 3.1).

All lengths are metres; ``from_mm`` constructors exist because the paper quotes
chapter-3/4 dimensions in millimetres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import _validate as _v
from .errors import ParameterError
from .units import MM as _MM

__all__ = ["Chamfer", "PegHole", "ToleranceBox", "Uncertainty"]


@dataclass(frozen=True)
class Chamfer:
    """A hole's conical chamfer, the one type every chapter takes (SI).

    ``width_m`` w is its radial width, ``height_m`` h its depth along the hole axis.
    The stored angle is :attr:`angle_from_face_rad` α = atan(h/w), measured from the
    part's top face (the plane normal to the hole axis): this is the α of Eq 2.9
    (the contact normal makes α with the hole axis), of Eq 3.8/3.9
    (v_t = v_i sin α − v_l cos α, so the lateral speed limit is v_i tan α) and of the
    co-design (h = w tan α). The angle from the hole axis, π/2 − α = atan(w/h), is only
    a named derived property (:attr:`angle_from_axis_rad`); no bare angle float
    crosses a module boundary.
    """

    width_m: float
    height_m: float
    angle_from_face_rad: float = field(init=False)

    def __post_init__(self) -> None:
        w = _v.positive("chamfer width_m", self.width_m)
        h = _v.positive("chamfer height_m", self.height_m)
        object.__setattr__(self, "width_m", w)
        object.__setattr__(self, "height_m", h)
        object.__setattr__(self, "angle_from_face_rad", math.atan2(h, w))

    @classmethod
    def from_mm(cls, width_mm: float, height_mm: float) -> Chamfer:
        return cls(_v.positive("chamfer width_mm", width_mm) * _MM,
                   _v.positive("chamfer height_mm", height_mm) * _MM)

    @classmethod
    def from_angle(cls, angle_from_face_rad: float, width_m: float = 2.2 * _MM) -> Chamfer:
        """The chamfer of width ``width_m`` whose surface makes ``angle_from_face_rad``
        (0 < α < π/2) with the part face: h = w tan α."""
        a = _v.in_range("chamfer angle_from_face_rad", angle_from_face_rad, 0.0, math.pi / 2,
                        lo_open=True, hi_open=True, unit="rad")
        w = _v.positive("chamfer width_m", width_m)
        return cls(w, w * math.tan(a))

    @property
    def angle_from_axis_rad(self) -> float:
        """π/2 − α = atan(w/h): the same surface's angle from the hole axis (derived)."""
        return math.atan2(self.width_m, self.height_m)

    @property
    def angle_from_face_deg(self) -> float:
        return math.degrees(self.angle_from_face_rad)

    def escape_speed_limit_m_s(self, insertion_speed_m_s: float) -> float:
        """Eq 3.9 for a path's lateral speed: v_l ≤ v_i tan α (α from the face)."""
        return _v.positive("insertion_speed_m_s", insertion_speed_m_s) \
            * math.tan(self.angle_from_face_rad)

    def to_dict(self) -> dict[str, float]:
        return {"chamfer_width_mm": self.width_m / _MM, "chamfer_height_mm": self.height_m / _MM,
                "chamfer_angle_from_face_deg": self.angle_from_face_deg}


@dataclass(frozen=True)
class ToleranceBox:
    """The applicable tolerance set T2: an axis-aligned box ``tx_m`` × ``ty_m`` (m),
    centred on the tolerance centre C_t."""

    tx_m: float
    ty_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "tx_m", _v.positive("tx_m", self.tx_m))
        object.__setattr__(self, "ty_m", _v.positive("ty_m", self.ty_m))

    @classmethod
    def from_mm(cls, tx_mm: float, ty_mm: float | None = None) -> ToleranceBox:
        tx = _v.positive("tx_mm", tx_mm)
        ty = tx if ty_mm is None else _v.positive("ty_mm", ty_mm)
        return cls(tx * _MM, ty * _MM)


@dataclass(frozen=True)
class Uncertainty:
    """The uncertainty set U as a box given by its distances (m) from the tolerance
    centre C_t to its boundary: ``ux1_m`` (−x side), ``ux2_m`` (+x), ``uy1_m`` (−y),
    ``uy2_m`` (+y) — the U¹ₓ, U²ₓ, U¹ᵧ, U²ᵧ of Fig 3.4."""

    ux1_m: float
    ux2_m: float
    uy1_m: float
    uy2_m: float

    def __post_init__(self) -> None:
        for name in ("ux1_m", "ux2_m", "uy1_m", "uy2_m"):
            object.__setattr__(self, name, _v.positive(name, getattr(self, name)))

    @classmethod
    def symmetric(cls, half_x_m: float, half_y_m: float | None = None) -> Uncertainty:
        hx = _v.positive("half_x_m", half_x_m)
        hy = hx if half_y_m is None else _v.positive("half_y_m", half_y_m)
        return cls(hx, hx, hy, hy)

    @classmethod
    def symmetric_mm(cls, half_x_mm: float, half_y_mm: float | None = None) -> Uncertainty:
        hx = _v.positive("half_x_mm", half_x_mm)
        hy = hx if half_y_mm is None else _v.positive("half_y_mm", half_y_mm)
        return cls.symmetric(hx * _MM, hy * _MM)

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) relative to C_t."""
        return (-self.ux1_m, self.ux2_m, -self.uy1_m, self.uy2_m)

    @property
    def width_m(self) -> float:
        return self.ux1_m + self.ux2_m

    @property
    def height_m(self) -> float:
        return self.uy1_m + self.uy2_m


@dataclass(frozen=True)
class PegHole:
    """A round peg and a chamfered round hole (Table 3.1). Lengths in metres.

    ``chamfer_width_m`` is the radial width w of the chamfer, ``chamfer_height_m``
    its depth. The tolerance set T1 is the circle of diameter 2(w + R − r)
    (paper 3.6); T2 is the square inscribed in it.
    """

    hole_radius_m: float = 12.7 * _MM
    peg_radius_m: float = 12.65 * _MM
    chamfer_width_m: float = 2.2 * _MM
    chamfer_height_m: float = 2.2 * _MM

    def __post_init__(self) -> None:
        for name in ("hole_radius_m", "peg_radius_m", "chamfer_width_m", "chamfer_height_m"):
            object.__setattr__(self, name, _v.positive(name, getattr(self, name)))
        if self.peg_radius_m >= self.hole_radius_m:
            raise ParameterError(
                f"peg_radius_m must be < hole_radius_m = {self.hole_radius_m:g} m "
                f"(got {self.peg_radius_m:g} m)"
            )

    @classmethod
    def from_mm(
        cls,
        hole_radius_mm: float = 12.7,
        peg_radius_mm: float = 12.65,
        chamfer_width_mm: float = 2.2,
        chamfer_height_mm: float = 2.2,
    ) -> PegHole:
        vals = {
            "hole_radius_mm": hole_radius_mm,
            "peg_radius_mm": peg_radius_mm,
            "chamfer_width_mm": chamfer_width_mm,
            "chamfer_height_mm": chamfer_height_mm,
        }
        m = {k: _v.positive(k, x) * _MM for k, x in vals.items()}
        return cls(m["hole_radius_mm"], m["peg_radius_mm"], m["chamfer_width_mm"],
                   m["chamfer_height_mm"])

    @property
    def clearance_m(self) -> float:
        """Radial clearance R − r = cR (c is the paper's clearance ratio)."""
        return self.hole_radius_m - self.peg_radius_m

    @property
    def clearance_ratio(self) -> float:
        """c = (R − r)/R."""
        return self.clearance_m / self.hole_radius_m

    @property
    def chamfer(self) -> Chamfer:
        """The hole's :class:`Chamfer` (w, h; its angle from the part face atan(h/w),
        45° for Table 3.1)."""
        return Chamfer(self.chamfer_width_m, self.chamfer_height_m)

    @property
    def tolerance_circle_diameter_m(self) -> float:
        """Diameter of T1, 2(w + R − r)."""
        return 2.0 * (self.chamfer_width_m + self.clearance_m)

    def tolerance_box(self) -> ToleranceBox:
        """T2: the largest square inscribed in T1 (side = diameter/√2)."""
        side = self.tolerance_circle_diameter_m / math.sqrt(2.0)
        return ToleranceBox(side, side)
