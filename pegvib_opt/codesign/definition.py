"""The co-design problem's terms: its settings (:class:`CoDesignProblem`), one design
(:class:`Design`), the paper's design and the shared constants. The problem itself is
described in :mod:`.problem`, which re-exports every name here."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import PegHole, Uncertainty
from ..impact.placement import ImpactConditions
from ..units import DEG, MM

__all__ = [
    "CONSTRAINT_NAMES",
    "FEASIBILITY_TOL",
    "FRICTION_LAW",
    "STATISTICS",
    "CoDesignProblem",
    "Design",
    "paper_design",
]

FRICTION_LAW = {
    False: "paper's Eqs 2.12-2.13; impacts that add kinetic energy are invalid",
    True: "paper's Eqs 2.12-2.13 as printed; impacts that add kinetic energy are kept",
}
"""The ``friction_law`` column of :meth:`DesignResult.to_row`, by ``allow_energy_gain``."""

FEASIBILITY_TOL = 1e-9
"""A constraint ``g`` counts as satisfied when ``g ≤ FEASIBILITY_TOL`` (rounding)."""

CONSTRAINT_NAMES = (
    "omega_over_limit_rel", "omega_below_robot_min_rel", "alpha_outside_range_deg",
    "chamfer_width_outside_range_mm", "chamfer_height_over_max_mm", "gamma_over_escape_deg",
    "offsets_not_engaged_fraction", "theta2_margin_cos", "hole_outside_table_m",
    "impact_invalid_phi_samples",
)
"""Names of the constraints ``g ≤ 0`` of :meth:`DesignResult.constraints`, in order."""

STATISTICS = {"p95": 0.95, "median": 0.5, "mean": 1.0, "worst": 1.0}
"""Engagement-time statistics and the share of U that must be engaged for each to be finite."""


def _range(name: str, r, lo=-math.inf, hi=math.inf, *, open_ends=False) -> tuple[float, float]:
    if not isinstance(r, (tuple, list)) or len(r) != 2:
        raise ParameterError(f"{name} must be (low, high) (got {r!r})")
    a, b = (_v.finite(f"{name}[{i}]", x) for i, x in enumerate(r))
    ok = (lo < a if open_ends else lo <= a) and a < b and (b < hi if open_ends else b <= hi)
    if not ok:
        lb, rb = ("(", ")") if open_ends else ("[", "]")
        raise ParameterError(f"{name} must satisfy {lo:g} {'<' if open_ends else '<='} low < high "
                             f"{'<' if open_ends else '<='} {hi:g}, i.e. lie in {lb}{lo:g}, {hi:g}{rb} "
                             f"(got {tuple(r)})")
    return a, b


@dataclass(frozen=True)
class CoDesignProblem:
    """Everything but the decision variables (SI; angles in rad). Defaults: Table 3.1
    parts, Example 1's U (±5.59 mm), the bench of chapter 4 (t_d = 0.19 s, v_i = 50 mm/s)
    and Table 2.2's robot (through ``cond``; its ``alpha_rad`` is ignored, α is a
    decision variable). Part limits and the robot's ω range are choices of the study file.
    """

    hole_radius_m: float = 12.7 * MM
    peg_radius_m: float = 12.65 * MM
    alpha_range_rad: tuple[float, float] = (15 * DEG, 75 * DEG)
    chamfer_width_range_m: tuple[float, float] = (0.5 * MM, 4.0 * MM)
    chamfer_height_max_m: float = 4.0 * MM
    uncertainty: Uncertainty = field(default_factory=lambda: Uncertainty.symmetric_mm(5.59))
    k_range: tuple[float, float] = (0.5, 1.5)
    theta_range_rad: tuple[float, float] = (0.0, math.pi)
    omega_range_rad_s: tuple[float, float] = (0.5, 20.0)
    omega_fraction: float = 1.0
    delay_s: float = 0.19
    natural_frequency_rad_s: float | None = None
    mount_stiffness_n_m: float = 40_000.0
    mount_mass_kg: float = 5.0
    moving_hole: bool = True
    contact_spread_deg: float = 180.0
    t_max_s: float = 60.0
    resolution_div: int = 40
    safety_factor: float = 1.0
    statistic: str = "p95"
    cond: ImpactConditions = field(default_factory=ImpactConditions)
    d3_m: float = 0.2
    phi_nominal_rad: float = 45 * DEG
    n_phi: int = 72
    gamma_escape_rad: float = 90 * DEG
    x_range_m: tuple[float, float] = (0.2, 0.85)
    y_range_m: tuple[float, float] = (-0.6, 0.6)
    theta2_min_deg: float = 15.0

    def __post_init__(self) -> None:
        pos = ("hole_radius_m", "peg_radius_m", "chamfer_height_max_m", "delay_s", "t_max_s")
        for name in pos:
            object.__setattr__(self, name, _v.positive(name, getattr(self, name)))
        if self.peg_radius_m >= self.hole_radius_m:
            raise ParameterError(f"peg_radius_m must be < hole_radius_m = {self.hole_radius_m:g} m "
                                 f"(got {self.peg_radius_m:g})")
        object.__setattr__(self, "alpha_range_rad",
                           _range("alpha_range_rad", self.alpha_range_rad, 0.0, math.pi / 2,
                                  open_ends=True))
        object.__setattr__(self, "chamfer_width_range_m",
                           _range("chamfer_width_range_m", self.chamfer_width_range_m, 0.0,
                                  open_ends=True))
        object.__setattr__(self, "k_range", _range("k_range", self.k_range, 0.0, open_ends=True))
        object.__setattr__(self, "theta_range_rad", _range("theta_range_rad", self.theta_range_rad))
        object.__setattr__(self, "omega_range_rad_s",
                           _range("omega_range_rad_s", self.omega_range_rad_s, 0.0, open_ends=True))
        _v.in_range("omega_fraction", self.omega_fraction, 0.0, 1.0, lo_open=True)
        if self.natural_frequency_rad_s is not None:
            _v.positive("natural_frequency_rad_s", self.natural_frequency_rad_s)
        _v.positive("mount_stiffness_n_m", self.mount_stiffness_n_m)
        _v.positive("mount_mass_kg", self.mount_mass_kg)
        _v.in_range("contact_spread_deg", self.contact_spread_deg, 0.0, 180.0)
        if not isinstance(self.moving_hole, (bool, np.bool_)):
            raise ParameterError(f"moving_hole must be True or False (got {self.moving_hole!r})")
        _v.positive_int("resolution_div", self.resolution_div)
        _v.in_range("safety_factor", self.safety_factor, 1.0, 10.0)
        if self.statistic not in STATISTICS:
            raise ParameterError(f"statistic must be one of {sorted(STATISTICS)} (got {self.statistic!r})")
        if not isinstance(self.uncertainty, Uncertainty):
            raise ParameterError("uncertainty must be an Uncertainty")
        if not isinstance(self.cond, ImpactConditions):
            raise ParameterError("cond must be an ImpactConditions")
        _v.finite("d3_m", self.d3_m)
        _v.finite("phi_nominal_rad", self.phi_nominal_rad)
        n = _v.positive_int("n_phi", self.n_phi)
        if n < 4:
            raise ParameterError(f"n_phi must be >= 4 (got {n})")
        _v.in_range("gamma_escape_rad", self.gamma_escape_rad, 0.0, math.pi, lo_open=True)
        object.__setattr__(self, "x_range_m", _range("x_range_m", self.x_range_m))
        object.__setattr__(self, "y_range_m", _range("y_range_m", self.y_range_m))
        _v.in_range("theta2_min_deg", self.theta2_min_deg, 0.0, 90.0, lo_open=True, hi_open=True)

    @property
    def objective_columns(self) -> tuple[str, str, str]:
        """Column names of the three objectives in :meth:`DesignResult.to_row`: the
        guaranteed upper bracket of the engagement-time statistic, worst Pn, worst γ."""
        return (f"{self.statistic}_engagement_time_upper_s", "worst_Pn_Ns", "worst_gamma_deg")

    @property
    def omega_n_rad_s(self) -> float:
        """First natural frequency of Eq 3.10 (rad/s): ``natural_frequency_rad_s`` when
        given, else √(k/m) of the mount (``mount_stiffness_n_m``, ``mount_mass_kg``)."""
        if self.natural_frequency_rad_s is not None:
            return float(self.natural_frequency_rad_s)
        return math.sqrt(self.mount_stiffness_n_m / self.mount_mass_kg)

    @property
    def phis(self) -> np.ndarray:
        """The φ samples of the worst case (rad), the same as PlacementProblem.phis."""
        return np.arange(self.n_phi) * 2 * math.pi / self.n_phi

    def peg_hole(self, alpha_rad: float, chamfer_width_m: float) -> PegHole:
        """The parts of a design: h = w tan α."""
        return PegHole(self.hole_radius_m, self.peg_radius_m, chamfer_width_m,
                       chamfer_width_m * math.tan(alpha_rad))

    def replace(self, **kw) -> CoDesignProblem:
        return replace(self, **kw)


@dataclass(frozen=True)
class Design:
    """One design (SI, radians). ``omega_rad_s=None`` means "the largest feasible ω"
    (resolved by :func:`evaluate_design`); ``elbow`` is the IK branch (+1 or −1)."""

    alpha_rad: float
    chamfer_width_m: float
    omega_rad_s: float | None
    k: float
    theta_rad: float
    hole_x_m: float
    hole_y_m: float
    elbow: int = 1
    theta4_rad: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha_rad", _v.in_range(
            "alpha_rad (chamfer angle)", self.alpha_rad, 0.0, math.pi / 2, lo_open=True,
            hi_open=True, unit="rad"))
        object.__setattr__(self, "chamfer_width_m", _v.positive("chamfer_width_m",
                                                                self.chamfer_width_m))
        if self.omega_rad_s is not None:
            object.__setattr__(self, "omega_rad_s", _v.positive("omega_rad_s", self.omega_rad_s))
        object.__setattr__(self, "k", _v.positive("k", self.k))
        for name in ("theta_rad", "hole_x_m", "hole_y_m", "theta4_rad"):
            object.__setattr__(self, name, _v.finite(name, getattr(self, name)))
        if self.elbow not in (1, -1) or isinstance(self.elbow, bool):
            raise ParameterError(f"elbow must be +1 or -1 (got {self.elbow!r})")
        object.__setattr__(self, "elbow", int(self.elbow))

    @classmethod
    def from_units(cls, *, alpha_deg: float, chamfer_width_mm: float, omega_rad_s: float | None,
                   k: float, theta_deg: float, hole_x_m: float, hole_y_m: float, elbow: int = 1,
                   theta4_deg: float = 0.0) -> Design:
        """The paper's units (deg, mm) at the edge; α checked in degrees."""
        a = _v.in_range("alpha_deg (chamfer angle)", alpha_deg, 0.0, 90.0, lo_open=True,
                        hi_open=True, unit="deg")
        w = _v.positive("chamfer_width_mm", chamfer_width_mm)
        return cls(a * DEG, w * MM, omega_rad_s, k, _v.finite("theta_deg", theta_deg) * DEG,
                   hole_x_m, hole_y_m, elbow, _v.finite("theta4_deg", theta4_deg) * DEG)


def paper_design(omega_rad_s: float = 4.0) -> Design:
    """The paper's design: α = 45°, w = h = 2.2 mm (Table 3.1), ω = 4 rad/s, k = 1.1, θ = 0
    (chapters 3–4), the hole at the nominal configuration of chapter 2 (θ1 = 0, θ2 = 90°,
    θ4 = 0 of Table 2.2: (x, y) = (a1, a2) = (0.5, 0.4) m, elbow +1)."""
    return Design(45 * DEG, 2.2 * MM, omega_rad_s, 1.1, 0.0, 0.5, 0.4, 1, 0.0)
