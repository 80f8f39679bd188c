"""The co-design problem: chamfer, vibration and hole placement as one design (issue 11).

Decision variables (:class:`Design`, SI inside)
-----------------------------------------------
* chamfer angle α (rad, measured from the horizontal part face, as in Eq 3.8/3.9 and the
  impact frame of chapter 2) and chamfer width w (m); the height follows, h = w tan α;
* the search: x frequency ω (rad/s), frequency ratio k and phase θ (rad) of the
  Lissajous path of Eq 3.1;
* the hole's placement in the SCARA's workspace: position (x, y) of the hole in the base
  frame (m), elbow branch (+1/−1, through the inverse kinematics of
  :func:`~pegvib_opt.impact.placement.inverse_kinematics`) and joint-4 angle θ4.

What a design changes
---------------------
The chamfer sets T1 = 2(w + cR), hence the tolerance box T (its inscribed square), the
amplitudes A, B of Eq 3.3, the three ω limits of Eqs 3.7, 3.9 (sign of Eq 3.8 corrected)
and 3.10, and every engagement time; α and the placement set the impulse Pn and the
departure angle γ of chapter 2.

Objectives (all minimised)
--------------------------
1. the guaranteed upper bracket of an engagement-time statistic (``statistic``: P95 by
   default, or mean/median/worst) of a hole offset uniform over U, from the exact
   first-hit field of :func:`~pegvib_opt.search.coverage.first_hit_times` of the box
   shrunk by half a cell (cell side = Tx / ``resolution_div``, the chapter-3 study's
   choice); the estimate at the cell centres is reported beside it (:class:`SearchOutcome`);
2. the worst case of the normal impulse Pn (N s) over the contact location φ and the
   table's velocity at first contact (``moving_hole``; the impact model sees the
   relative velocity, :meth:`~pegvib_opt.impact.model.ImpactModel.relative_qd`);
3. the same worst case of the departure angle γ (deg).
φ runs over ``n_phi`` equally spaced values in [0, 2π); the velocities are the path's
velocity at the first-hit time of every offset of U (:class:`SearchOutcome`), paired with
φ as ``contact_spread_deg`` says (:func:`worst_case_impact`; default: every φ with every
velocity).

Constraints (``g ≤ 0``; a design is feasible when every ``g ≤ FEASIBILITY_TOL``)
-----------------------------------------------------------------------------
* ω ≤ min(Eq 3.7, Eq 3.9, Eq 3.10, robot maximum) and ω ≥ the robot minimum. The strict
  "<" of Eqs 3.9–3.10 is taken as "≤" (the supremum); give ``omega_fraction < 1`` for a
  margin. Eq 3.10 applies by default: ω_n = √(k/m) of the mount (``mount_stiffness_n_m``,
  ``mount_mass_kg``; not in the paper) unless ``natural_frequency_rad_s`` is given;
* part limits: α and w within their ranges, h = w tan α ≤ ``chamfer_height_max_m``;
* the peg must not leave the chamfer: worst-case γ ≤ ``gamma_escape_rad``. Criterion
  (derived here): Eq 3.8 asks that the peg's velocity along the chamfer surface point
  down the slope (v_t ≥ 0); applied to the post-impact velocity, whose angle with the
  surface is γ = atan2(−v_n', v_t') (Eq 2.22), it reads v_t' ≥ 0, i.e. γ ≤ 90°. Above 90°
  the peg rebounds up the slope, towards the chamfer's outer edge. With the hole moving
  γ is the angle of the velocity relative to the chamfer, the same relative velocity as
  the impact; it is stricter than Eq 3.9 (pre-impact v_t ≥ 0), since friction during
  the impact takes along-slope velocity away, and is the test that binds;
* enough offsets engaged within ``t_max_s`` for the statistic to be finite;
* placement: reachable with |θ2| in [θ2_min, 180° − θ2_min], inside the table rectangle;
  every impact over φ valid (no singularity, the contact approaches the chamfer).

Bad *input* (α ∉ (0°, 90°), non-positive widths, an unreachable hole position, an empty ω
range where the design asks for the largest feasible ω) raises
:class:`~pegvib_opt.errors.ParameterError`; a design that merely violates a constraint
is evaluated and reported infeasible, with the violated constraints named.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import PegHole, Uncertainty
from ..impact.placement import ImpactConditions, inverse_kinematics
from ..impact.scara import scara_impact_model
from ..impact.validity import ENERGY_RTOL
from ..paths.trajectories import LissajousPath
from ..search.coverage import (
    EngagementTimeStats,
    _check_inputs,
    _corner_times,
    _first_hit,
    _grid,
    _quantile_time,
    summarise_engagement_times,
)
from ..search.vibration import amplitudes, frequency_limits
from ..units import DEG, MM

__all__ = [
    "CONSTRAINT_NAMES",
    "FEASIBILITY_TOL",
    "FRICTION_LAW",
    "STATISTICS",
    "CoDesignProblem",
    "Design",
    "DesignResult",
    "OmegaLimits",
    "ImpactWorstCase",
    "ImpactResponse",
    "SearchOutcome",
    "evaluate_design",
    "impact_over_velocities",
    "search_outcome",
    "omega_limits",
    "worst_case_impact",
    "search_statistics",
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


@dataclass(frozen=True)
class OmegaLimits:
    """Upper limits on ω (rad/s) for one (α, w, k): Eq 3.7 (stop delay), Eq 3.9
    (chamfer escape), Eq 3.10 (resonance, ``inf`` without ω_n), the robot's maximum, their
    minimum ``upper_rad_s`` and its name ``binding``; ``lower_rad_s`` the robot's minimum."""

    delay_rad_s: float
    chamfer_rad_s: float
    resonance_rad_s: float
    robot_rad_s: float
    upper_rad_s: float
    lower_rad_s: float
    binding: str

    @property
    def empty(self) -> bool:
        return self.upper_rad_s < self.lower_rad_s


def omega_limits(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                 k: float) -> OmegaLimits:
    """Eqs 3.7, 3.9, 3.10 (through :func:`~pegvib_opt.search.vibration.frequency_limits`)
    and the robot's ω range for a chamfer (α, w) and ratio k."""
    ph = problem.peg_hole(alpha_rad, chamfer_width_m)
    amp = amplitudes(problem.uncertainty, ph.tolerance_box(), safety_factor=problem.safety_factor)
    lim = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=k, delay_s=problem.delay_s,
                           insertion_speed_m_s=problem.cond.insertion_speed_m_s,
                           chamfer=ph.chamfer, peg_hole=ph,
                           natural_frequency_rad_s=problem.omega_n_rad_s)
    lo, hi = problem.omega_range_rad_s
    upper, binding = (lim.omega_rad_s, lim.binding) if lim.omega_rad_s < hi else (hi, "robot maximum")
    return OmegaLimits(lim.delay_rad_s, lim.chamfer_rad_s, lim.resonance_rad_s, hi, upper, lo,
                       binding)


def search_statistics(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                      omega_rad_s: float, k: float, theta_rad: float) -> EngagementTimeStats:
    """Engagement-time statistics of a hole offset uniform over U for one chamfer and
    path, from the exact first-hit field (cell side Tx / ``resolution_div``)."""
    return search_outcome(problem, alpha_rad, chamfer_width_m, omega_rad_s, k, theta_rad).stats


@dataclass(frozen=True)
class SearchOutcome:
    """The search of one design. ``stats``: the statistics at the cell centres (the
    estimate, with the worst-case bracket); ``upper_s``: the guaranteed upper bracket of
    the problem's statistic over the continuous U — the same statistic of the field of
    the box shrunk by half a cell, which is hit at a cell centre only once every point of
    that cell is engaged, so for every offset x of a cell F(x) ≤ F_up(cell) and the
    ceil(qN)-th smallest F_up bounds the q-quantile of F over U from above;
    ``fraction_engaged_upper`` the share of cells with F_up ≤ t_max.

    The velocity distribution of the impact (see :func:`worst_case_impact`): every cell
    engaged by t_max (offsets uniform over U) contributes one first contact, at its
    first-hit time t_c. The peg's offset from the hole's axis is then d = P(t_c) − o_c (P
    the path, o_c the cell; the box is centred on o_c) and moves with P'(t_c); the peg is
    held laterally, so the hole (the table) moves at v_h = −P'(t_c) (m/s, base-frame x, y;
    the table's axes are taken parallel to the robot base's; 0 for the offsets engaged at
    t = 0, where the search has not started the table yet). The peg's rim meets the
    chamfer on the side d points to (direction ``contact_dirs_rad`` = atan2(d_y, d_x)),
    where the chamfer recedes (v_h · d ≥ 0: the box catches the peg). The distribution is
    reduced exactly for the worst case: the cells are grouped by contact direction in
    ``n_phi`` bins and only the vertices of each bin's convex hull of velocities are kept
    (Pn, v_n, the energy test are affine in v_h and γ quasi-linear, so their maxima over
    a bin are at those vertices). ``hole_speed_max_m_s`` the largest speed, ``n_contacts``
    the number of engaged cells. With ``moving_hole = False`` one velocity, zero, and no
    directions (the impact at rest, as before issue 23)."""

    stats: EngagementTimeStats
    upper_s: float
    fraction_engaged_upper: float
    hole_velocities_m_s: np.ndarray = field(repr=False)
    hole_speed_max_m_s: float
    n_contacts: int
    contact_dirs_rad: np.ndarray | None = field(default=None, repr=False)


def _upper_statistic(fu: np.ndarray, statistic: str) -> float:
    flat = fu.ravel()
    if statistic == "mean":
        return float(flat.mean()) if np.isfinite(flat).all() else math.inf
    if statistic == "worst":
        return float(flat.max())
    return _quantile_time(flat, STATISTICS[statistic])


def _hull_vertices(V: np.ndarray) -> np.ndarray:  # noqa: N803
    """The vertices of the convex hull of the points ``V`` (N×2); for a degenerate set
    (fewer than 3 points, collinear) the points extreme in x, y, x ± y (which contain the
    extremes of any linear function on a segment)."""
    from scipy.spatial import ConvexHull, QhullError

    if len(V) == 0:
        return V
    if len(V) > 64:  # Akl-Toussaint: drop the points inside the octagon of 8 extremes
        x, y = V[:, 0], V[:, 1]
        c = math.sqrt(0.5)
        ext = V[np.unique([int(np.argmax(p)) for p in (x, -x, y, -y, c * (x + y), c * (x - y),
                                                       c * (y - x), -c * (x + y))])]
        if len(ext) >= 3:
            try:
                eq = ConvexHull(ext).equations  # a·x + b ≤ 0 inside
                tol = -1e-12 * (1.0 + float(np.abs(ext).max()))
                inside = np.ones(len(V), bool)
                for a0, a1, b0 in eq:  # elementwise, not BLAS (tiny inner dimension)
                    inside &= a0 * x + a1 * y + b0 < tol
                V = V[~inside]
            except QhullError:
                pass
    try:
        if len(V) >= 3:
            return V[ConvexHull(V).vertices]
    except QhullError:
        pass
    idx = {int(np.argmin(c)) for c in (V[:, 0], V[:, 1], V.sum(1), V[:, 0] - V[:, 1])}
    idx |= {int(np.argmax(c)) for c in (V[:, 0], V[:, 1], V.sum(1), V[:, 0] - V[:, 1])}
    return V[sorted(idx)]


def search_outcome(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                   omega_rad_s: float, k: float, theta_rad: float) -> SearchOutcome:
    """The search of one design (:class:`SearchOutcome`): the first-hit field, its
    statistics and guaranteed upper bracket, and the table's velocity at first contact."""
    ph = problem.peg_hole(alpha_rad, chamfer_width_m)
    tol = ph.tolerance_box()
    amp = amplitudes(problem.uncertainty, tol, safety_factor=problem.safety_factor)
    path = LissajousPath(amp.a_m, amp.b_m, omega_rad_s, k, theta_rad)
    t_max, res = _check_inputs(path, tol, problem.uncertainty, problem.t_max_s,
                               tol.tx_m / problem.resolution_div)
    grid = _grid(problem.uncertainty, res)
    f = _first_hit(path, tol, grid, t_max)
    fu = _first_hit(path, tol, grid, t_max, (-grid.hx / 2.0, -grid.hy / 2.0))
    stats = summarise_engagement_times(f, t_max_s=t_max, f_upper=fu,
                                       f_corners=_corner_times(path, tol, problem.uncertainty,
                                                               grid, t_max))
    fin = np.isfinite(f)
    t = f[fin]
    upper = _upper_statistic(fu, problem.statistic)
    frac = float(np.isfinite(fu).mean())
    if not problem.moving_hole:
        return SearchOutcome(stats, upper, frac, np.zeros((1, 2)), 0.0, int(t.size), None)
    vx, vy = path.velocity(t)
    V = -np.column_stack([vx, vy])
    V[t == 0.0] = 0.0  # engaged where the search starts: the table is still at rest
    if problem.contact_spread_deg >= 180.0:  # independent pairing: one hull
        V, beta = _hull_vertices(V), None
    else:
        ox, oy = np.meshgrid(grid.xs, grid.ys, indexing="ij")
        px, py = path.position(t)
        V, beta = _reduce_contacts(V, np.arctan2(py - oy[fin], px - ox[fin]), problem.n_phi)
    speed = float(np.hypot(V[:, 0], V[:, 1]).max()) if len(V) else 0.0
    return SearchOutcome(stats, upper, frac, V, speed, int(t.size), beta)


def _reduce_contacts(V: np.ndarray, beta: np.ndarray, n_bins: int):
    """Per contact-direction bin (``n_bins`` equal bins of [−π, π)), the vertices of the
    convex hull of its velocities; every kept point gets its bin's centre direction."""
    if len(V) == 0:
        return V, beta
    width = 2 * math.pi / n_bins
    b = np.floor((beta + math.pi) / width).astype(int) % n_bins
    order = np.argsort(b, kind="stable")
    b, V = b[order], V[order]
    cuts = np.flatnonzero(np.diff(b)) + 1
    outV, outB = [], []
    for part, bb in zip(np.split(V, cuts), np.split(b, cuts), strict=True):
        h = _hull_vertices(part)
        outV.append(h)
        outB.append(np.full(len(h), -math.pi + (bb[0] + 0.5) * width))
    return np.concatenate(outV), np.concatenate(outB)


@dataclass(frozen=True)
class ImpactWorstCase:
    """Worst case over the φ samples and the hole velocities (N s, rad) and the values at
    the nominal φ (worst over the velocities); ``n_invalid`` φ samples where the impact
    model is not valid at some hole velocity (their values excluded; a design with any
    is infeasible); ``n_energy_gain`` of the φ samples whose impact adds kinetic energy
    at some velocity (invalid, hence also in ``n_invalid``, unless the problem's
    ``cond.allow_energy_gain``); ``allow_energy_gain`` records which friction law was
    used; ``hole_velocity_at_worst_Pn_m_s`` the (x, y) hole velocity of the worst Pn;
    ``worst_Pn_at_rest_Ns``, ``worst_gamma_at_rest_rad`` the same worst case with the
    hole at rest (as before issue 23), for comparison."""

    worst_Pn_Ns: float
    worst_gamma_rad: float
    phi_at_worst_Pn_rad: float
    phi_at_worst_gamma_rad: float
    Pn_nominal_Ns: float
    gamma_nominal_rad: float
    n_invalid: int
    n_energy_gain: int = 0
    allow_energy_gain: bool = False
    hole_velocity_at_worst_Pn_m_s: tuple[float, float] = (0.0, 0.0)
    worst_Pn_at_rest_Ns: float = math.nan
    worst_gamma_at_rest_rad: float = math.nan
    impact_law: str = "paper"


STRONGE_LAW = "Stronge's energetic law with Coulomb stick-slip (never adds kinetic energy)"
"""The ``friction_law`` column under ``impact_law = "stronge"``."""


_RESPONSE_OUTPUTS = ("Pn", "vn_pre", "vt_pre", "vtp_pre", "vt_post")
_PROBE_SPEED_M_S = 1e-3


@dataclass(frozen=True)
class ImpactResponse:
    """The impact at one configuration for every φ sample (the problem's ``n_phi`` and
    the nominal φ last) as an exact affine function of the hole's horizontal velocity
    v = (vx, vy) (m/s): with the hole moving the model sees the relative contact
    velocity, a linear function of v (:meth:`~pegvib_opt.impact.model.ImpactModel.relative_qd`),
    and Pn, the pre-impact n-t-t' velocities and v_t' are linear in it, so
    ``X(v) = base[X] + slope[X] @ v`` exactly (probed at v = 0 and two velocities of
    1 mm/s through ``evaluate_batch(hole_velocity_m_s=...)``). The kinetic-energy change
    is ΔK = −Pn (v_n + μ v_t + μ' v_t') + ½ S Pn² with S = WᵀM⁻¹W per φ (from the probe
    at rest); ``static_ok`` the φ samples valid at rest apart from the velocity-dependent
    tests (approach, energy)."""

    base: dict
    slope: dict
    S: np.ndarray
    K_rest_J: np.ndarray
    static_ok: np.ndarray


@lru_cache(maxsize=4096)
def _impact_response(problem: CoDesignProblem, alpha_rad: float, q: tuple) -> ImpactResponse:
    m = scara_impact_model()
    c = problem.cond
    phis = np.append(problem.phis, problem.phi_nominal_rad)
    n = phis.size
    s = _PROBE_SPEED_M_S
    vh = np.zeros((3 * n, 3))
    vh[n:2 * n, 0] = s
    vh[2 * n:, 1] = s
    out = m.evaluate_batch(np.asarray(q, float), c.qd, alpha_rad=alpha_rad,
                           phi_rad=np.tile(phis, 3), e=c.e, mu=c.mu, mu_prime=c.mup,
                           dx_m=c.dx_m, dy_m=c.dy_m,
                           params=dict(zip(m.param_names, c.params.vector(), strict=True)),
                           on_invalid="mask", allow_energy_gain=True, hole_velocity_m_s=vh)
    st = out["status"].reshape(3, n)
    # statuses that do not depend on v: 1 singular kinematics, 3 system, 4 numbers
    static_ok = ~np.isin(st[0], (1, 3, 4))
    base, slope = {}, {}
    for k in _RESPONSE_OUTPUTS:
        x = out[k].reshape(3, n)
        base[k] = x[0]
        slope[k] = np.column_stack([(x[1] - x[0]) / s, (x[2] - x[0]) / s])
    mup = c.mu if c.mup is None else c.mup
    w0 = base["vn_pre"] + c.mu * base["vt_pre"] + mup * base["vtp_pre"]
    dK0 = (out["K_post"] - out["K_pre"]).reshape(3, n)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        S = 2.0 * (dK0 + base["Pn"] * w0) / base["Pn"] ** 2
    static_ok &= np.all([np.isfinite(base[k]) & np.isfinite(slope[k]).all(axis=1)
                         for k in _RESPONSE_OUTPUTS], axis=0) & np.isfinite(S)
    return ImpactResponse(base, slope, S, out["K_pre"].reshape(3, n)[0], static_ok)


def impact_over_velocities(problem: CoDesignProblem, alpha_rad: float, q,
                           velocities_m_s) -> dict:
    """Pn, γ (rad), validity and energy gain at every (φ sample, hole velocity) pair:
    arrays (n_phi + 1) × H (the nominal φ last) from :class:`ImpactResponse`; ``valid``
    applies the model's own tests (static ones at rest, approach v_n > 0 and — unless
    ``cond.allow_energy_gain`` — no kinetic-energy gain beyond ``ENERGY_RTOL`` of the
    kinetic energy at rest)."""
    qa = tuple(float(x) for x in _v.finite_array("q", q).reshape(-1))
    if len(qa) != 4:
        raise ParameterError(f"q must have 4 entries (got {len(qa)})")
    r = _impact_response(problem, float(alpha_rad), qa)
    V = np.asarray(velocities_m_s, float).reshape(-1, 2)
    # ∂v_t/∂v_h = −t: its horizontal part points from the hole's axis to the contact
    side = np.arctan2(r.slope["vt_pre"][:, 1], r.slope["vt_pre"][:, 0])
    if problem.cond.impact_law != "paper":
        return _impact_direct(problem, float(alpha_rad), qa, V, side)
    X = {k: r.base[k][:, None] + r.slope[k] @ V.T for k in _RESPONSE_OUTPUTS}
    c = problem.cond
    mup = c.mu if c.mup is None else c.mup
    w = X["vn_pre"] + c.mu * X["vt_pre"] + mup * X["vtp_pre"]
    with np.errstate(invalid="ignore"):
        dK = -X["Pn"] * w + 0.5 * r.S[:, None] * X["Pn"] ** 2
        gain = dK > ENERGY_RTOL * r.K_rest_J[:, None]
        gamma = np.arctan2(c.e * X["vn_pre"], X["vt_post"])
        valid = r.static_ok[:, None] & (X["vn_pre"] > 0) & (X["Pn"] > 0)
    if not c.allow_energy_gain:
        valid &= ~gain
    energy_gain = gain & r.static_ok[:, None] & (X["vn_pre"] > 0)
    return {"Pn": X["Pn"], "gamma": gamma, "valid": valid, "energy_gain": energy_gain,
            "vn_pre": X["vn_pre"], "vt_post": X["vt_post"], "contact_side_rad": side}


def _impact_direct(problem: CoDesignProblem, alpha_rad: float, qa: tuple, V: np.ndarray,
                   side: np.ndarray) -> dict:
    """:func:`impact_over_velocities` under a law that is not affine in the hole's
    velocity (Stronge's: the stick-slip regime depends on it): every (φ sample, velocity)
    pair evaluated by the model itself, φ-major. ``side`` (the contact side of each φ) is
    geometry, the same under every law."""
    m = scara_impact_model()
    c = problem.cond
    phis = np.append(problem.phis, problem.phi_nominal_rad)
    n1, H = phis.size, V.shape[0]
    vh = np.zeros((n1 * H, 3))
    vh[:, :2] = np.tile(V, (n1, 1))
    out = m.evaluate_batch(np.asarray(qa, float), c.qd, alpha_rad=alpha_rad,
                           phi_rad=np.repeat(phis, H), e=c.e, mu=c.mu, mu_prime=c.mup,
                           dx_m=c.dx_m, dy_m=c.dy_m,
                           params=dict(zip(m.param_names, c.params.vector(), strict=True)),
                           on_invalid="mask", allow_energy_gain=True, hole_velocity_m_s=vh,
                           impact_law=c.impact_law)
    st = out["status"].reshape(n1, H)
    X = {k: np.asarray(out[k], float).reshape(n1, H) for k in ("Pn", "gamma", "vn_pre", "vt_post")}
    gain = np.asarray(out["energy_gain"], bool).reshape(n1, H)
    with np.errstate(invalid="ignore"):
        valid = (st == 0) & (X["Pn"] > 0)
    if not c.allow_energy_gain:
        valid &= ~gain
    return {"Pn": X["Pn"], "gamma": X["gamma"], "valid": valid, "energy_gain": gain & (st == 0),
            "vn_pre": X["vn_pre"], "vt_post": X["vt_post"], "contact_side_rad": side}


def worst_case_impact(problem: CoDesignProblem, alpha_rad: float, q,
                      velocities_m_s=None, contact_dirs_rad=None) -> ImpactWorstCase:
    """Pn and γ of the SCARA impact at joint configuration ``q`` (4 values), worst case
    over the φ samples of ``problem`` and the hole velocities ``velocities_m_s`` (H×2,
    m/s, base-frame x and y; None = at rest), and over the velocities at the nominal φ.

    Pairing of φ and velocity: with ``contact_dirs_rad`` (H, the side of the hole's axis
    each first contact happens on, see :class:`SearchOutcome`) a velocity is paired with
    the φ samples whose contact side (the horizontal direction from the hole's axis to
    the contact point, read off the model) lies within ``problem.contact_spread_deg``
    (plus half a bin, conservatively) of its direction — the peg meets the chamfer where
    it overlaps it, not anywhere; φ samples no first contact reaches do not count. With
    ``contact_dirs_rad`` None (or ``contact_spread_deg`` = 180) every φ with every
    velocity: the independent, most conservative pairing."""
    V = np.zeros((1, 2)) if velocities_m_s is None else np.asarray(velocities_m_s, float)
    if V.size == 0:
        V = np.zeros((1, 2))
    V = V.reshape(-1, 2)
    o = impact_over_velocities(problem, alpha_rad, q, V)
    rest = impact_over_velocities(problem, alpha_rad, q, np.zeros((1, 2)))
    n = problem.n_phi
    pair = np.ones(o["valid"].shape, bool)
    if contact_dirs_rad is not None and problem.contact_spread_deg < 180.0:
        d = np.asarray(contact_dirs_rad, float).reshape(1, -1) - o["contact_side_rad"][:, None]
        d = np.abs((d + math.pi) % (2 * math.pi) - math.pi)
        pair = d <= problem.contact_spread_deg * DEG + math.pi / problem.n_phi + 1e-12
    reached = pair[:n].any(axis=1)
    ok = np.where(pair, o["valid"], True)[:n] & reached[:, None]
    o = {**o, "valid": o["valid"] & pair, "energy_gain": o["energy_gain"] & pair}
    bad_phi = reached & ~ok.all(axis=1)
    ok = ok & pair[:n]
    gain_phi = o["energy_gain"][:n].any(axis=1)
    law = {"n_energy_gain": int(gain_phi.sum()), "allow_energy_gain": problem.cond.allow_energy_gain,
           "impact_law": problem.cond.impact_law}
    phis = problem.phis
    rok = rest["valid"][:n, 0]
    at_rest = {"worst_Pn_at_rest_Ns": float(rest["Pn"][:n, 0][rok].max()) if rok.any() else math.nan,
               "worst_gamma_at_rest_rad": float(rest["gamma"][:n, 0][rok].max()) if rok.any()
               else math.nan}
    if not ok.any():
        return ImpactWorstCase(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
                               n, **law, **at_rest)
    Ps = np.where(ok, o["Pn"][:n], -np.inf)
    gs = np.where(ok, o["gamma"][:n], -np.inf)
    i = np.unravel_index(int(np.argmax(Ps)), Ps.shape)
    j = np.unravel_index(int(np.argmax(gs)), gs.shape)
    nok = o["valid"][n]
    full = nok.any() and (nok == pair[n]).all()
    Pn_nom = float(o["Pn"][n][nok].max()) if full else math.nan
    g_nom = float(o["gamma"][n][nok].max()) if full else math.nan
    return ImpactWorstCase(float(Ps[i]), float(gs[j]), float(phis[i[0]]), float(phis[j[0]]),
                           Pn_nom, g_nom, int(bad_phi.sum()), **law,
                           hole_velocity_at_worst_Pn_m_s=(float(V[i[1], 0]), float(V[i[1], 1])),
                           **at_rest)


@dataclass(frozen=True)
class DesignResult:
    """Every objective and constraint of one design. ``design`` has ω resolved.
    ``constraints`` maps a name (unit in the name) to ``g`` (feasible when ``g ≤
    FEASIBILITY_TOL``); ``violations`` names the violated ones."""

    design: Design
    statistic: str
    chamfer_height_m: float
    tolerance_side_m: float
    a_m: float
    b_m: float
    limits: OmegaLimits
    theta1_rad: float
    theta2_rad: float
    search: EngagementTimeStats
    impact: ImpactWorstCase
    constraints: tuple[tuple[str, float], ...]
    feasible: bool
    violations: tuple[str, ...]
    time_upper_s: float = math.nan
    fraction_engaged_upper: float = math.nan
    hole_speed_max_m_s: float = 0.0
    n_hole_velocities: int = 1

    @property
    def time_estimate_s(self) -> float:
        """The statistic over the cell centres (the estimate, not guaranteed)."""
        s = self.search
        return {"p95": s.p95_s, "median": s.median_s, "mean": s.mean_s, "worst": s.worst_s}[
            self.statistic]

    @property
    def time_objective_s(self) -> float:
        """The guaranteed upper bracket of the statistic over U (the objective)."""
        return self.time_upper_s

    @property
    def objectives(self) -> tuple[float, float, float]:
        """(upper bracket of the engagement-time statistic s, worst Pn N s, worst γ deg)
        — all minimised."""
        return (self.time_objective_s, self.impact.worst_Pn_Ns,
                self.impact.worst_gamma_rad / DEG)

    def to_row(self) -> dict:
        """A flat record with units in the names (mm and deg at this edge)."""
        d, s, im, lim = self.design, self.search, self.impact, self.limits
        row = {
            "alpha_deg": d.alpha_rad / DEG, "chamfer_width_mm": d.chamfer_width_m / MM,
            "chamfer_height_mm": self.chamfer_height_m / MM, "omega_rad_s": d.omega_rad_s,
            "k": d.k, "theta_deg": d.theta_rad / DEG, "hole_x_m": d.hole_x_m,
            "hole_y_m": d.hole_y_m, "elbow": d.elbow, "theta4_deg": d.theta4_rad / DEG,
            "theta1_deg": self.theta1_rad / DEG, "theta2_deg": self.theta2_rad / DEG,
            "tolerance_side_mm": self.tolerance_side_m / MM, "a_mm": self.a_m / MM,
            "b_mm": self.b_m / MM,
            "omega_limit_delay_eq3_7_rad_s": lim.delay_rad_s,
            "omega_limit_chamfer_eq3_9_rad_s": lim.chamfer_rad_s,
            "omega_limit_resonance_eq3_10_rad_s": lim.resonance_rad_s,
            "omega_limit_robot_rad_s": lim.robot_rad_s, "omega_upper_rad_s": lim.upper_rad_s,
            "omega_binding": lim.binding,
            "engagement_statistic": self.statistic,
            f"{self.statistic}_engagement_time_upper_s": self.time_upper_s,
            "fraction_engaged_upper": self.fraction_engaged_upper,
            "p95_engagement_time_s": s.p95_s, "mean_engagement_time_s": s.mean_s,
            "median_engagement_time_s": s.median_s,
            # the guaranteed bracket of the worst case over U (inf above: not bounded)
            "worst_engagement_time_s": s.worst_upper_s,
            "worst_engagement_time_lower_s": s.worst_lower_s,
            "fraction_engaged": s.fraction_engaged, "n_offsets": s.n_points,
            "worst_Pn_Ns": im.worst_Pn_Ns, "worst_gamma_deg": im.worst_gamma_rad / DEG,
            "phi_at_worst_Pn_deg": im.phi_at_worst_Pn_rad / DEG,
            "phi_at_worst_gamma_deg": im.phi_at_worst_gamma_rad / DEG,
            "Pn_at_phi_nominal_Ns": im.Pn_nominal_Ns,
            "gamma_at_phi_nominal_deg": im.gamma_nominal_rad / DEG,
            "n_phi_invalid": im.n_invalid, "n_phi_energy_gain": im.n_energy_gain,
            "hole_speed_max_mm_s": self.hole_speed_max_m_s / MM,
            "n_hole_velocities": self.n_hole_velocities,
            "hole_vx_at_worst_Pn_mm_s": im.hole_velocity_at_worst_Pn_m_s[0] / MM,
            "hole_vy_at_worst_Pn_mm_s": im.hole_velocity_at_worst_Pn_m_s[1] / MM,
            "worst_Pn_at_rest_Ns": im.worst_Pn_at_rest_Ns,
            "worst_gamma_at_rest_deg": im.worst_gamma_at_rest_rad / DEG,
            "omega_n_eq3_10_rad_s": lim.resonance_rad_s * 2.0,
            "friction_law": (FRICTION_LAW[im.allow_energy_gain] if im.impact_law == "paper"
                             else STRONGE_LAW),
        }
        row.update({f"g_{k}": v for k, v in self.constraints})
        row["feasible"] = self.feasible
        row["violations"] = "; ".join(self.violations)
        return row


def _constraints(problem, d, h, lim, frac_engaged, im, theta2, stat_q):
    a_lo, a_hi = problem.alpha_range_rad
    w_lo, w_hi = problem.chamfer_width_range_m
    x_lo, x_hi = problem.x_range_m
    y_lo, y_hi = problem.y_range_m
    cmax = math.cos(problem.theta2_min_deg * DEG)
    gam = im.worst_gamma_rad if math.isfinite(im.worst_gamma_rad) else math.pi
    return (
        ("omega_over_limit_rel", d.omega_rad_s / lim.upper_rad_s - 1.0),
        ("omega_below_robot_min_rel", 1.0 - d.omega_rad_s / lim.lower_rad_s),
        ("alpha_outside_range_deg", max(a_lo - d.alpha_rad, d.alpha_rad - a_hi) / DEG),
        ("chamfer_width_outside_range_mm",
         max(w_lo - d.chamfer_width_m, d.chamfer_width_m - w_hi) / MM),
        ("chamfer_height_over_max_mm", (h - problem.chamfer_height_max_m) / MM),
        ("gamma_over_escape_deg", (gam - problem.gamma_escape_rad) / DEG),
        ("offsets_not_engaged_fraction", (1.0 - frac_engaged) - (1.0 - stat_q)
         if stat_q < 1.0 else 1.0 - frac_engaged),
        ("theta2_margin_cos", abs(math.cos(theta2)) - cmax),
        ("hole_outside_table_m", max(x_lo - d.hole_x_m, d.hole_x_m - x_hi,
                                     y_lo - d.hole_y_m, d.hole_y_m - y_hi)),
        ("impact_invalid_phi_samples", float(im.n_invalid)),
    )


def evaluate_design(problem: CoDesignProblem, design: Design) -> DesignResult:
    """Evaluate one design: chapter-3 limits and engagement times, chapter-2 worst case
    over φ, every constraint. ``design.omega_rad_s = None`` takes the largest feasible ω
    (``omega_fraction`` × the upper limit); when the ω range is empty that is a
    :class:`ParameterError` naming the limits."""
    if not isinstance(problem, CoDesignProblem):
        raise ParameterError(f"problem must be a CoDesignProblem (got {type(problem).__name__})")
    if not isinstance(design, Design):
        raise ParameterError(f"design must be a Design (got {type(design).__name__})")
    lim = omega_limits(problem, design.alpha_rad, design.chamfer_width_m, design.k)
    if design.omega_rad_s is None:
        if lim.empty:
            raise ParameterError(
                f"infeasible omega range for alpha = {design.alpha_rad / DEG:g} deg, "
                f"w = {design.chamfer_width_m / MM:g} mm, k = {design.k:g}: the upper limit "
                f"{lim.upper_rad_s:.4g} rad/s ({lim.binding}) must be >= the robot minimum "
                f"{lim.lower_rad_s:g} rad/s")
        design = replace(design, omega_rad_s=problem.omega_fraction * lim.upper_rad_s)
    prm = problem.cond.params
    t1, t2 = inverse_kinematics(design.hole_x_m, design.hole_y_m, prm, branch=design.elbow)
    t1, t2 = float(t1), float(t2)
    ph = problem.peg_hole(design.alpha_rad, design.chamfer_width_m)
    tol = ph.tolerance_box()
    amp = amplitudes(problem.uncertainty, tol, safety_factor=problem.safety_factor)
    so = search_outcome(problem, design.alpha_rad, design.chamfer_width_m, design.omega_rad_s,
                        design.k, design.theta_rad)
    im = worst_case_impact(problem, design.alpha_rad, [t1, t2, problem.d3_m, design.theta4_rad],
                           so.hole_velocities_m_s, so.contact_dirs_rad)
    cons = _constraints(problem, design, ph.chamfer_height_m, lim, so.fraction_engaged_upper,
                        im, t2, STATISTICS[problem.statistic])
    viol = tuple(f"{k} = {v:.4g}" for k, v in cons if not v <= FEASIBILITY_TOL)
    return DesignResult(design, problem.statistic, ph.chamfer_height_m, tol.tx_m, amp.a_m,
                        amp.b_m, lim, t1, t2, so.stats, im, cons, not viol, viol, so.upper_s,
                        so.fraction_engaged_upper, so.hole_speed_max_m_s,
                        len(so.hole_velocities_m_s))
